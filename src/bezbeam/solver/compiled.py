"""Compiled engine: the generalized-alpha step of :mod:`bezbeam.solver.dynamics` in numba.

The NumPy engine spends nearly all of a small problem's step in Python overhead (tens
of array operations and a SuperLU call per Newton iteration) and, on large ones, in
assembling and factorising a general sparse matrix. This engine runs the whole Newton
iteration of a step in one compiled call (:func:`bezbeam.solver._kernels.ga_step`):
element forces and tangents point by point, a direct scatter into a banded matrix
(a beam numbered node by node has half-bandwidth 11), and a banded ``L D L^T``
factorisation without pivoting (``M/c + K_T`` is symmetric and dominated by the mass
term at the step sizes the integrator uses; a zero or non-finite pivot fails the step,
which the integrator then halves like a failed Newton iteration).

It covers what the NumPy engine does for the structural model with its default
bending (``curvature = "mean"``, no ``axial_stabilization``), supports (the
elimination keeps a subset of the coordinates), and gravity and point forces with any
time function; point moments (configuration-dependent), joints (which couple
coordinates) and the continuum model run on the NumPy engine:
:func:`unsupported` says why. Both engines take the same Newton path; the tests hold
their states equal to round-off.

numba compiles the kernels on first use (``cache=True``) into ``NUMBA_CACHE_DIR``,
set here to ``$BEZBEAM_CACHE_DIR`` or ``~/.cache/bezbeam/numba`` when the user has
not chosen one, so an installed package never writes beside its sources.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from .dynamics import Newton, State
from .elastic import StructuralModel
from .loads import constant
from .mesh import BeamMesh
from .problem import Problem


def cache_dir() -> Path:
    """Where numba keeps the compiled kernels."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("BEZBEAM_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "bezbeam")
    return Path(base) / "numba"


def _kernels() -> Any:
    """The numba kernel module, imported with the cache directory set."""
    if "numba" not in sys.modules:
        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
    try:
        from . import _kernels as k
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        raise RuntimeError(f"the compiled engine needs numba: {exc}") from None
    return k


def model_unsupported(mesh: BeamMesh, model: object) -> str | None:
    """Why the elastic ``model`` of ``mesh`` has no compiled kernel (``None`` if it has)."""
    if not isinstance(model, StructuralModel):
        return "the continuum model runs on the NumPy engine"
    if model.curvature != "mean":
        return 'curvature = "gauss" runs on the NumPy engine'
    if len(model.line_sets) != 1:
        return "axial_stabilization runs on the NumPy engine"
    try:
        _element_vectors(mesh.E)
    except ValueError as exc:
        return str(exc)
    return None


def unsupported(problem: Problem) -> str | None:
    """Why ``problem`` cannot run on the compiled engine (``None`` if it can)."""
    reason = model_unsupported(problem.mesh, problem.model)
    if reason:
        return reason
    if problem.loads.follower:
        return "point moments (configuration-dependent loads) run on the NumPy engine"
    Z = problem.elimination.Z.tocsc()
    if not (Z.nnz == Z.shape[1] and np.all(Z.data == 1.0) and np.all(np.diff(Z.indptr) == 1)):
        return "joints and general linear constraints run on the NumPy engine"
    return None


def _element_vectors(E: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Node-vector index ``(n, 6)`` and gather ``G (n, 6, 6)`` with
    ``element point k = sum_j G[e, k, j] V[index[e, j]]``, ``V_j = q[2 j: 2 j + 2]``.

    Raises ``ValueError`` when ``E`` does not act on 2-vectors alike in x and y."""
    coo = sp.coo_matrix(E)
    keep = coo.data != 0
    row, col, val = coo.row[keep], coo.col[keep], coo.data[keep]
    n = E.shape[0] // 12
    element, point, comp = row // 12, (row % 12) // 2, row % 2
    if np.any(col % 2 != comp):
        raise ValueError("the element gather mixes x and y")
    pairs, slot_of = np.unique(element * E.shape[1] + col // 2, return_inverse=True)
    pair_element = pairs // E.shape[1]
    counts = np.bincount(pair_element, minlength=n)
    if counts.max(initial=0) > 6:
        raise ValueError("an element couples more than six node vectors")
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(pairs.size) - first[pair_element]
    index = np.zeros((n, 6), dtype=np.int64)
    index[:, :] = (pairs % E.shape[1])[first][:, None]  # unused slots: the first vector, weight 0
    index[pair_element, slot] = pairs % E.shape[1]
    G = np.zeros((2, n, 6, 6))
    G[comp, element, point, slot[slot_of]] = val
    if not np.array_equal(G[0], G[1]):
        raise ValueError("the element gather mixes x and y")
    return index, G[0]


class CompiledModel:
    """The structural model's element forces on the compiled kernel.

    ``model`` holds the arguments of :func:`bezbeam.solver._kernels.structural_forces`
    from ``Sx`` to ``correct``; ``dofs (n, 6, 2)`` the global DOF of every element DOF.
    """

    def __init__(self, mesh: BeamMesh, model: StructuralModel) -> None:
        reason = model_unsupported(mesh, model)
        if reason:
            raise ValueError(reason)
        self.k = _kernels()
        index, G = _element_vectors(mesh.E)
        ls = model.line_sets[0]
        xg = ls["x"]
        s = mesh.shapes(xg, 0.0 * xg)
        ends = mesh.shapes(np.array([0.0, 1.0]), np.zeros(2))
        elem = np.stack(
            [model.theta0, model.length0, model.dir2_0[:, 0], model.dir2_0[:, 1], *model.arc_p0], axis=1
        )
        n = mesh.n_elements
        self.model = (
            np.einsum("eqk,ekj->eqj", s.Sx, G),
            np.einsum("eqk,ekj->eqj", s.Sy, G),
            np.einsum("eqk,ekj->eqj", ends.Sy, G),
            np.ascontiguousarray(ls["ds"]),
            np.ascontiguousarray(ls["dv"]),
            np.broadcast_to(ls["gamma0"], (n, len(xg), 2)).copy(),
            np.ascontiguousarray(np.stack([ls["P2"], ls["P1"]])),
            np.ascontiguousarray(elem),
            np.array([model.D_line[0, 0], model.D_line[1, 1], model.EI, model.k_penalty]),
            bool(model.membrane_correction),
        )
        self.dofs = 2 * index[:, :, None] + np.arange(2)[None, None, :]
        self.n_elements = n
        self.work = (np.zeros((n, 6, 2)), np.zeros((n, 12)), np.zeros((n, 12, 12)))

    def forces(self, q: np.ndarray, tangent: bool = True) -> tuple[float, np.ndarray, np.ndarray]:
        """Energy, element forces ``(n, 12)`` and tangents ``(n, 12, 12)`` in the element
        vectors (fresh arrays; for tests and diagnostics)."""
        fe, Ke = np.zeros((self.n_elements, 12)), np.zeros((self.n_elements, 12, 12))
        energy = self.k.structural_forces(q[self.dofs], *self.model, tangent, fe, Ke)
        return float(energy), fe, Ke

    def energy(self, q: np.ndarray) -> float:
        """Strain energy at the global coordinates ``q``."""
        _, fe, Ke = self.work
        return float(self.k.structural_forces(q[self.dofs], *self.model, False, fe, Ke))


class CompiledStepper:
    """Generalized-alpha steps of ``problem`` on the compiled engine.

    ``step`` has the contract of :func:`bezbeam.solver.dynamics._NumpyStepper.step` on free
    coordinates; the matrix factors live in the stepper (``invalidate`` drops them).
    """

    def __init__(self, problem: Problem, alpha: tuple[float, float, float, float]) -> None:
        reason = unsupported(problem)
        if reason:
            raise ValueError(reason)
        model = problem.model
        assert isinstance(model, StructuralModel)
        compiled = CompiledModel(problem.mesh, model)
        self.k, self.model, dofs = compiled.k, compiled.model, compiled.dofs
        mesh, elim = problem.mesh, problem.elimination
        n = mesh.n_elements
        # element DOF -> free index (or -1 and a fixed value)
        free_of = np.full(mesh.ndof, -1, dtype=np.int64)
        free_of[elim.free] = np.arange(elim.n_free)
        self.vfree = free_of[dofs]
        self.q_fixed = elim.q_p[dofs]
        self.n_free, self.ndof = elim.n_free, mesh.ndof
        self.expansion = (elim.free.astype(np.int64), elim.q_p.copy())
        self._full: tuple[np.ndarray, np.ndarray] | None = None
        used = self.vfree.reshape(n, 12)
        width = 0
        for e in range(n):
            f = used[e][used[e] >= 0]
            if f.size:
                width = max(width, int(f.max() - f.min()))
        M = problem.M_free.tocsr()
        Mc = M.tocoo()
        width = max(width, int(np.abs(Mc.row - Mc.col).max(initial=0)))
        band = np.zeros((self.n_free, width + 1))
        low = Mc.row >= Mc.col
        np.add.at(band, (Mc.col[low], Mc.row[low] - Mc.col[low]), Mc.data[low])
        self.mass = (M.indptr.astype(np.int64), M.indices.astype(np.int64), M.data.copy(), band)
        nets = (mesh.nets_map @ elim.Z).tocsr()
        self.nets = (nets.indptr.astype(np.int64), nets.indices.astype(np.int64), nets.data.copy())
        self.band = np.zeros_like(band)
        self.factor = np.zeros(2)
        self.work = (np.zeros((n, 6, 2)), np.zeros((n, 12)), np.zeros((n, 12, 12)))
        self.alpha = np.array(alpha, dtype=float)
        Zt = elim.Z.T.tocsr()
        loads = problem.loads
        self.loads = [(Zt @ vec, time) for vec, time in loads.gravity + loads.forces]
        self._constant: np.ndarray | None = None
        if all(time is constant for _, time in self.loads):
            self._constant = self.external(0.0)
        self.bandwidth = width

    def invalidate(self) -> None:
        """Drop the factors (the next step refactorises)."""
        self.factor[0] = 0.0

    def external(self, t: float) -> np.ndarray:
        """Reduced external force at ``t`` (computed once when no load varies in time)."""
        if self._constant is not None:
            return self._constant
        f = np.zeros(self.n_free)
        for vec, time in self.loads:
            f += time(t) * vec
        return f

    def internal(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """Strain energy and reduced ``-Z^T Q(u)`` (for tests and diagnostics)."""
        ev, fe, Ke = self.work
        self.k.gather(u, self.q_fixed, self.vfree, ev)
        energy = self.k.structural_forces(ev, *self.model, False, fe, Ke)
        g = np.zeros(self.n_free)
        self.k.scatter_force(fe, self.vfree, g)
        return float(energy), g

    def step(
        self, state: State, h: float, newton: Newton, guess: np.ndarray | None
    ) -> tuple[State, int] | None:
        """One step from ``state`` (time ``t``) to ``t + h``: ``(state, iterations)`` or ``None``."""
        u, v, a, qdd, t = state
        qdd1 = (qdd if guess is None else guess).copy()
        out = np.empty((4, self.n_free))
        full = np.empty((3, self.ndof))
        its = self.k.ga_step(
            u,
            v,
            a,
            qdd,
            qdd1,
            float(h),
            self.alpha,
            float(newton.tol),
            int(newton.max_iter),
            bool(newton.modified),
            self.external(t + h),
            self.model,
            self.vfree,
            self.q_fixed,
            self.mass,
            self.nets,
            self.band,
            self.factor,
            self.work,
            out,
            self.expansion,
            full,
        )
        if its < 0:
            return None
        u1, v1, a1, qdd1 = out
        self._full = (u1, full)
        return (u1, v1, a1, qdd1, t + h), int(its)

    def full(
        self, u: np.ndarray, v: np.ndarray, qdd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full ``q, v, qdd`` of a free state (computed by the step that produced it)."""
        if self._full is not None and self._full[0] is u:
            f = self._full[1]
            return f[0], f[1], f[2]
        free, q_p = self.expansion
        out = np.zeros((3, self.ndof))
        out[0] = q_p
        out[0, free] += u
        out[1, free], out[2, free] = v, qdd
        return out[0], out[1], out[2]
