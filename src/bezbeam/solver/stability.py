"""Stability of equilibria: inertia of the reduced tangent, its eigenvalues, linearised buckling.

An equilibrium is stable when the reduced tangent ``K = d r/d u`` is positive definite.
:func:`negative_eigenvalues` counts its negative eigenvalues (Sylvester's law of inertia on
a symmetric ``L D L^T``), :func:`eigenvalue` returns one eigenvalue of ``K phi = mu W phi``
by its rank, with ``W`` the metric of the control nets (so the values do not depend on the
element's basis), and :func:`solve_buckling` solves the linearised buckling problem
``(K_T + Lambda K_1) phi = 0`` about a state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .problem import Problem
from .static import STATIC_TIME

DENSE_LIMIT = 1500
"""Up to this many free coordinates the eigenproblems are solved dense."""
DENSE_FALLBACK = 5000
"""Up to this many free coordinates a failed inertia count falls back to dense eigenvalues."""


def negative_eigenvalues(K: sp.spmatrix) -> int:
    """The number of negative eigenvalues of the symmetric matrix ``K``.

    SuperLU in symmetric mode without pivoting gives ``P^T K P = L D L^T`` (``U = D L^T``);
    by Sylvester's law of inertia the negative pivots are the negative eigenvalues. Where
    that factorisation breaks down (a zero pivot, a non-symmetric permutation, large pivot
    growth: ``K`` is singular or nearly so) the eigenvalues are counted densely, up to
    ``DENSE_FALLBACK`` coordinates; beyond, the factorisation is retried with ``K``
    shifted by 1e-12 of its largest diagonal entry.
    """
    A = sp.csc_matrix(K)
    scale = float(np.abs(A.diagonal()).max(initial=0.0))
    count = _pivot_count(A, scale)
    if count is not None:
        return count
    if A.shape[0] <= DENSE_FALLBACK:
        return int(np.count_nonzero(np.linalg.eigvalsh(A.toarray()) < 0.0))
    count = _pivot_count(sp.csc_matrix(A + 1e-12 * scale * sp.eye(A.shape[0])), scale)
    if count is None:
        raise SolverError("cannot count the negative eigenvalues of the tangent (no L D L^T)")
    return count


def _pivot_count(A: sp.csc_matrix, scale: float) -> int | None:
    """Negative pivots of a symmetric ``L D L^T`` without pivoting, or ``None``."""
    try:
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:  # exactly singular without pivoting
        return None
    d = lu.U.diagonal()
    if (
        np.array_equal(lu.perm_r, lu.perm_c)
        and np.all(np.isfinite(d))
        and np.all(d != 0.0)
        and np.abs(d).max(initial=0.0) <= 1e8 * scale
    ):
        return int(np.count_nonzero(d < 0.0))
    return None


def eigenvalue(K: sp.spmatrix, W: sp.spmatrix, index: int, negatives: int) -> float:
    """The eigenvalue of rank ``index`` (0-based, ascending) of ``K phi = mu W phi``.

    ``negatives`` is the number of negative eigenvalues (from :func:`negative_eigenvalues`);
    large problems get the eigenvalues nearest zero by shift-invert and pick the rank
    among them.
    """
    n = K.shape[0]
    if n <= DENSE_LIMIT:
        return float(
            scipy.linalg.eigh(K.toarray(), W.toarray(), eigvals_only=True, subset_by_index=[index, index])[0]
        )
    k = min(n - 1, 2 * abs(index - negatives) + 6)
    near = np.sort(
        spla.eigsh(sp.csc_matrix(K), k=k, M=sp.csc_matrix(W), sigma=0.0, return_eigenvectors=False)
    )
    below = int(np.count_nonzero(near < 0.0))
    rank = index - (negatives - below)  # rank among the eigenvalues found
    return float(near[min(max(rank, 0), len(near) - 1)])


@dataclass(frozen=True)
class Buckling:
    """Critical load factors (ascending, positive) and their mode shapes.

    ``shapes`` is ``(ndof, count)`` in full coordinates, each scaled so that its largest
    control-point displacement is 1 and that displacement is positive.
    """

    load_factor: np.ndarray
    shapes: np.ndarray


def path_derivative(problem: Problem, u: np.ndarray, factor: float, tangent: np.ndarray) -> sp.csc_matrix:
    """``K_1 = d K_T / d lambda`` along the path ``(u + lambda t, factor + lambda)``.

    The central difference of the analytic tangent over a step that moves no control
    point by more than 1e-3 of the shortest element: the geometric stiffness of the
    prebuckling stresses with the linear part of the initial-displacement stiffness and
    the load stiffness (Brendel & Ramm's linear prebuckling). The critical factors do
    not change in their tenth digit between steps of 1e-5 and 1e-2 of the element.
    """
    to_nets = problem.newton_map @ problem.elimination.Z
    largest = float(np.abs(to_nets @ tangent).max(initial=0.0))
    if largest == 0.0:
        h = 1.0
    else:
        h = 1e-3 * float(problem.mesh.lengths.min()) / largest
    _, plus, _ = problem.static_residual(u + h * tangent, factor + h, STATIC_TIME)
    _, minus, _ = problem.static_residual(u - h * tangent, factor - h, STATIC_TIME)
    assert plus is not None and minus is not None
    K1 = (plus - minus) / (2.0 * h)
    return sp.csc_matrix(0.5 * (K1 + K1.T))


def solve_buckling(
    problem: Problem, count: int = 6, q: np.ndarray | None = None, factor: float = 0.0
) -> Buckling:
    """The ``count`` lowest positive critical load factors about the state ``q`` at ``factor``.

    The tangent is linearised along the path, ``K_T(lambda) = K_T + (lambda - factor) K_1``
    with ``K_1`` from :func:`path_derivative` and the path tangent ``K_T t = f``; the
    critical factors solve ``(K_T + (Lambda - factor) K_1) phi = 0``. About the stress-free
    reference (the default) this is the classical linearised buckling analysis: for a
    column, Euler's load (Haringx's with shear). Load factors scale all loads.
    """
    if problem.quadratic.count:
        raise ValueError("buckling does not hold the rigid bodies' constraints yet")
    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    elim = problem.elimination
    u = elim.reduce(problem.q0 if q is None else q)
    r, K, _ = problem.static_residual(u, factor, STATIC_TIME)
    assert K is not None
    f, _ = problem.loads.force(elim.expand(u), STATIC_TIME, 1.0, tangent=False)
    f_free = elim.Z.T @ f
    if not np.any(f_free):
        raise SolverError("no buckling: the loads vanish")
    try:
        lu = spla.splu(sp.csc_matrix(K))
    except RuntimeError:
        raise SolverError(
            f"singular tangent at load factor {factor:g} (a mechanism: add supports?)"
        ) from None
    tangent = lu.solve(f_free)
    K1 = path_derivative(problem, u, factor, tangent)
    n = K.shape[0]
    count = min(count, n - 1)
    mu, phi = _pencil(K, K1, count, n)
    keep = np.isfinite(mu) & (mu > 1e-12 * np.abs(mu).max(initial=0.0))
    if not np.any(keep):
        raise SolverError("no buckling: no positive critical load factor under these loads")
    mu, phi = mu[keep], phi[:, keep]
    order = np.argsort(-mu)[:count]
    load = factor + 1.0 / mu[order]
    shapes = elim.Z @ phi[:, order]
    to_nets = problem.newton_map
    for j in range(shapes.shape[1]):
        nets = to_nets @ shapes[:, j]
        k = int(np.argmax(np.abs(nets)))
        shapes[:, j] /= nets[k]
    return Buckling(load_factor=load, shapes=shapes)


def _pencil(K: sp.spmatrix, K1: sp.spmatrix, count: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs ``-K1 phi = mu K phi`` (``mu = 1/(Lambda - factor)``), largest ``mu`` first
    where ``K`` is positive definite; else all real pairs of the general problem."""
    if n <= DENSE_LIMIT:
        Kd, K1d = K.toarray(), K1.toarray()
        try:
            scipy.linalg.cholesky(Kd)
        except np.linalg.LinAlgError:
            w, v = scipy.linalg.eig(-K1d, Kd)
            real = np.isfinite(w) & (np.abs(w.imag) <= 1e-9 * np.abs(w).max(initial=1.0))
            return w.real[real], v.real[:, real]
        mu, phi = scipy.linalg.eigh(-K1d, Kd, subset_by_index=[n - count, n - 1])
        return mu, phi
    mu, phi = spla.eigsh(sp.csc_matrix(-K1), k=count, M=sp.csc_matrix(K), which="LA")
    return mu, phi
