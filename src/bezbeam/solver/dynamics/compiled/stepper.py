"""The compiled engine: generalized-alpha steps of one problem on :func:`.kernels.ga_run`."""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ....errors import SolverError
from ....isogeo import sets
from ....vocabulary import CONSTRAINT_TOL
from ...loads import Constant, constant
from ...problem import Problem
from ..alpha import AlphaParameters, Newton, StepState
from ..system import drive_inertia
from . import kernels
from .kernels import (
    Csr,
    ElementMap,
    Expansion,
    Factors,
    Mass,
    Moments,
    Pressure,
    Quadratic,
    Springs,
    csr,
    plain,
    work,
)
from .layout import (
    Plan,
    element_map,
    mass_band,
    plan,
    rows_of,
    spring_rows,
    torque_directors,
    transposed_product,
)
from .model import CompiledModel

RUN_STEPS = 64
"""The most steps :meth:`CompiledEngine.run` is asked for at once (the integrator's runs):
at 8 elements a step costs about 13 µs in the kernel and a call about 8 µs more."""
RUN_VALUES = 2**18
"""The most floats of a run's states (2 MB; fewer steps a run on large meshes)."""


class CompiledEngine:
    """Generalized-alpha steps of ``problem`` on the compiled kernels.

    The engine interface of :class:`bezbeam.solver.dynamics.Engine`; ``step`` has the
    contract of :meth:`bezbeam.solver.dynamics.numpy_step.NumpyEngine.step` on free
    coordinates. Everything the problem fixes (element vectors, banded numbering,
    element map, mass band, the compiled model) is computed here once; the matrix
    factors live here too (``invalidate`` drops them). ``found`` is the problem's
    :func:`.layout.plan` when the caller has it; ``ValueError`` if the engine cannot run
    the problem.
    """

    name = "compiled"
    note: str | None = None

    def __init__(self, problem: Problem, alpha: AlphaParameters, found: Plan | None = None) -> None:
        if found is None:
            checked = plan(problem)
            if isinstance(checked, str):
                raise ValueError(checked)
            found = checked
        self.problem = problem
        self.alpha = AlphaParameters(*(float(x) for x in alpha))  # floats: one kernel signature
        self.compiled = CompiledModel(problem.mesh, problem.model, (found.nodes, found.G))
        self.model, dofs = self.compiled.model, self.compiled.dofs
        mesh, elim = problem.mesh, problem.elimination
        n = mesh.n_elements
        self.n_free, self.ndof = elim.n_free, problem.ndof
        layout = found.layout
        perm, pos, width = layout.perm, layout.pos, layout.width
        identity = not bool(np.any(perm != np.arange(perm.size)))
        self.map = ElementMap(
            *element_map(layout, elim.q_p[dofs.ravel()], sets.member(dofs.ravel(), problem.drive.dofs))
        )
        fixed = self.map.fixed
        Z = elim.Z if elim.Z.format == "csr" else elim.Z.tocsr()
        self.expansion = Expansion(pos.astype(np.int64), not identity, csr(Z), elim.q_p.copy())
        self._full: tuple[np.ndarray, np.ndarray] | None = None
        M, band = mass_band(problem.M_free, perm, width, identity)
        self.mass = Mass(Csr(*M), band)
        self._mass_factors: np.ndarray | None = None  # L D L^T of the band (solve_mass)
        nets = (problem.newton_map @ Z).tocsr()
        self.nets = csr(nets if identity else nets[:, perm].tocsr())
        self.work = work(n)
        Zt = transposed_product(Z)
        self.loads = [(Zt(vec), time) for vec, time in problem.loads.applied]
        # a pressure p P q on q = q_p + Z u: p Z^T P q_p (a configuration-independent load) + p Z^T P Z u
        self.loads += [(pressure * Zt(P @ elim.q_p), time) for P, pressure, time in problem.loads.pressures]
        self.pressure = pressure_matrices(problem, perm, width)
        # the point moments, then the torques on bodies (a moment on the body's (c, s))
        self._moments = list(problem.loads.moments) + [
            (L, torque, time)
            for L, (_, torque, time) in zip(torque_directors(problem), problem.loads.torques)
        ]
        self._clock = LoadClock(
            [time for _, time in self.loads],
            [time for _, _, time in self._moments],
            [time for _, _, time in problem.loads.pressures],
        )
        self._load_matrix = (
            np.stack([vec for vec, _ in self.loads], axis=1) if self.loads else np.zeros((self.n_free, 0))
        )
        self._constant: np.ndarray | None = None
        if all(time is constant for _, time in self.loads):
            self._constant = self.external(0.0)
        self.moments = moment_directors(problem, pos, self._moments)
        self.springs, self._spring_rows, self._spring_off = spring_arrays(problem, pos)
        # steps a call of run() may take: up to RUN_STEPS, their states within RUN_VALUES floats
        self.run_steps = max(1, min(RUN_STEPS, RUN_VALUES // (4 * self.n_free + 3 * problem.ndof)))
        if problem.quadratic.count:
            packed = kernels.pack_quadratic(quadratic_arrays(problem, pos, self.run_steps))
        else:  # no rows: the arrays depend on the sizes only
            packed = empty_quadratic(self.n_free, self.run_steps)
        state = np.zeros(2 + packed.size)
        state[2:].view(np.int64)[:] = packed
        self.factors = Factors(np.zeros_like(band), state)
        self.quad = kernels._unpack_quadratic(state[2:].view(np.int64))  # views: the kernel writes there
        # drives: h(t) into the element map, the expansion and the moments' directors each
        # step; the force -Z^T M h'' with the external one (see bezbeam.solver.drives)
        # (small dense blocks of P: a drive moves a few coordinates; their rows of Z^T M P)
        self.drive = problem.drive
        moved_dofs = self.drive.dofs
        self._moved = moved_dofs
        self._emap_moved = np.nonzero(sets.member(dofs.ravel(), moved_dofs))[0]
        if moved_dofs.size:
            P = self.drive.P.tocsr()
            self._P_moved = P[moved_dofs].toarray()
            self._P_emap = P[dofs.ravel()[self._emap_moved]].toarray()
        else:  # nothing moves (the rows of P: none)
            self._P_moved = np.zeros((0, self.drive.P.shape[1]), dtype=self.drive.P.dtype)
            self._P_emap = self._P_moved.copy()
        self._fixed0 = fixed[self._emap_moved].copy()
        self._q_moved = self.drive.q_p[moved_dofs].copy()
        self._inertia_rows, self._inertia = np.zeros(0, dtype=np.int64), np.zeros((0, self.drive.P.shape[1]))
        if self.drive.active:  # (read with drives only)
            ZtMP = drive_inertia(problem).tocsr()
            self._inertia_rows = sets.unique(ZtMP.nonzero()[0])
            self._inertia = ZtMP[self._inertia_rows].toarray()
        self._moment_rows = sp.vstack([L for L, _, _ in self._moments]).tocsr() if self._moments else None
        self._rates: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._torques = np.array([moment for _, moment, _ in self._moments], dtype=float)
        self._pressure_values = np.array(
            [pressure for _, pressure, _ in problem.loads.pressures], dtype=float
        )
        self.bandwidth = width
        # _values' arrays by their rows when neither a load nor a drive varies in time
        steady = self._constant is not None and self._clock.fixed and not self.drive.active
        self._steady: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = {} if steady else None
        # ga_run's arguments that do not change, as plain tuples (see kernels.plain)
        self._fixed = plain(
            (
                self.alpha,
                self.model,
                self.moments,
                self.pressure,
                self.springs,
                self.map,
                self.mass,
                self.nets,
                self.factors,
                self.work,
            )
        )
        self._expansion = plain(self.expansion)
        self._newton: tuple[Newton | None, tuple[float, int, bool]] = (None, (0.0, 0, False))
        # steps a call of run() may take: up to RUN_STEPS, their states within RUN_VALUES floats
        self.run_steps = max(1, min(RUN_STEPS, RUN_VALUES // (4 * self.n_free + 3 * self.ndof)))

    def invalidate(self) -> None:
        """Drop the factors (the next step refactorises)."""
        self.factors.state[0] = 0.0

    def solve_mass(self, b: np.ndarray) -> np.ndarray:
        """``M_free^-1 b`` in the free coordinates' order (the consistent initial
        acceleration: :func:`..system.initial_acceleration`) by the banded ``L D L^T`` of
        the mass band (:func:`.kernels.ldl_band`, once; symmetric positive definite, no
        pivoting needed) and :func:`.kernels.ldl_solve`, the steps' kernels: no SuperLU,
        hence no scipy.linalg in the run. ``SolverError`` for a zero or non-finite pivot."""
        if self._mass_factors is None:
            factors = self.mass.band.copy()
            if not kernels.ldl_band(factors):
                raise SolverError("the mass matrix of the free coordinates is singular (a zero pivot)")
            self._mass_factors = factors
        pos = self.expansion.pos
        r, x = np.empty(self.n_free), np.empty(self.n_free)
        r[pos] = b  # into the banded numbering (free coordinate i is row pos[i])
        kernels.ldl_solve(self._mass_factors, r, x)
        return x[pos]

    @property
    def multipliers(self) -> np.ndarray:
        """The multipliers of the quadratic rows after the last step (a copy; the next
        step's Newton starts from them); set by the integrator's consistent start."""
        return self.quad.lam.copy()

    @multipliers.setter
    def multipliers(self, lam: np.ndarray) -> None:
        self.quad.lam[:] = lam

    def strain_energy(self, q: np.ndarray) -> float:
        """Strain energy at the full coordinates ``q`` (the beams' on the kernel), the
        springs' included."""
        energy = self.compiled.energy(q)
        if self._spring_rows is not None:
            energy += float(self.problem._spring_forces(q, None, tangent=False)[0])
        return energy

    def strain_energies(self, qs: np.ndarray) -> list[float]:
        """:meth:`strain_energy` of each row of ``qs`` (the kernel's function looked up
        once: :meth:`.model.CompiledModel.energies`)."""
        energies = self.compiled.energies(qs)
        if self._spring_rows is not None:
            springs = self.problem._spring_forces
            energies = [e + float(springs(q, None, tangent=False)[0]) for e, q in zip(energies, qs)]
        return energies

    def external(self, t: float) -> np.ndarray:
        """Reduced external force at ``t`` (computed once when no load varies in time)."""
        if self._constant is not None:
            return self._constant
        return self._load_matrix @ self._clock.loads(t)

    def set_drive(self, t: float) -> None:
        """Move the prescribed coordinates to ``h(t)`` in the kernels' arrays (in place)."""
        db, bd, bdd = self.drive.rhs(t)
        moved = self._moved
        m = self._P_moved @ np.stack((db, bd, bdd), axis=1)  # h - q_p, h', h'' where they move
        self.map.fixed[self._emap_moved] = self._fixed0 + self._P_emap @ db
        self.map.fixed_rate[self._emap_moved] = self._P_emap @ bd
        self.expansion.q_p[moved] = self._q_moved + m[:, 0]
        if self._moment_rows is not None:
            self.moments.off[:] = self._moment_rows @ self.expansion.q_p
        if self._spring_rows is not None:
            self.springs.off[:] = self._spring_rows @ self.expansion.q_p + self._spring_off
            self.springs.rate[:] = self._spring_rows[:, moved] @ m[:, 1]
        self._rates = (m[:, 1], m[:, 2], bdd)

    def torques(self, t: float) -> np.ndarray:
        """The point moments at ``t`` (on the directors of ``self.moments``)."""
        return self._torques * self._clock.moments(t)

    def pressures(self, t: float) -> np.ndarray:
        """The follower pressures at ``t`` (on the matrices of ``self.pressure``)."""
        return self._pressure_values * self._clock.pressures(t)

    def internal(self, u: np.ndarray) -> tuple[float, np.ndarray]:
        """Strain energy and reduced ``-Z^T Q(u)`` (for tests and diagnostics)."""
        ev, fe, Ke, evd = self.work
        pos = self.expansion.pos
        up = np.empty_like(u)
        up[pos] = u
        kernels.gather(up, self.map, ev)
        evd[:] = 0.0
        energy = kernels.structural_forces(ev, evd, self.model, False, 1.0, fe, Ke)
        g = np.zeros(self.n_free)
        kernels.scatter_force(fe, self.map, g)
        return float(energy), g[pos]

    def step(
        self, state: StepState, h: float, newton: Newton, guess: np.ndarray | None
    ) -> tuple[StepState, int] | None:
        """One step from ``state`` (time ``t``) to ``t + h``: ``(state, iterations)`` or ``None``."""
        done = self.run(state, np.array([float(h)]), [state.t + h], newton, guess)
        if done.accepted == 0:
            return None
        u1, v1, a1, qdd1 = done.out[0]
        self._full = (u1, done.full[0])
        return StepState(u1, v1, a1, qdd1, state.t + h), int(done.its[0])

    def run(
        self, state: StepState, hs: np.ndarray, ts: list[float], newton: Newton, guess: np.ndarray | None
    ) -> Run:
        """Steps of sizes ``hs`` from ``state`` in one kernel call (:func:`.kernels.ga_run`),
        step ``j`` ending at ``ts[j]`` (``ts[j] = ts[j - 1] + hs[j]``, computed by the
        caller as the states' times), Newton starting the first from ``guess`` (``None``:
        ``state.qdd``) and the others as the integrator would: the :class:`Run`, whose
        first ``accepted`` steps converged. With drives, one call a step (``h(t)`` is set
        between them)."""
        if newton is not self._newton[0]:  # the settings as the kernel's types: one signature
            self._newton = (newton, (float(newton.tol), int(newton.max_iter), bool(newton.modified)))
        f_ext, torques, pressures = self._values(ts)
        m = len(f_ext)  # fewer than asked if a time function raises at a later time
        hs = hs[:m]
        out = np.empty((m, 4, self.n_free))
        full = np.empty((m, 3, self.ndof))
        its = np.zeros(m, dtype=np.int64)
        start = (state.u, state.v, state.a, state.qdd, float(state.t))
        first = state.qdd if guess is None else guess
        if not self.drive.active:
            accepted = self._kernel(start, first, hs, f_ext, torques, pressures, out, full, its)
            return Run(accepted, out, full, its, self.quad.history[:accepted, : self.quad.lam.size].copy())
        accepted = 0
        lams = np.empty((m, self.quad.lam.size))
        for j in range(m):
            self.set_drive(ts[j])
            assert self._rates is not None
            f_ext[j, self._inertia_rows] -= self._inertia @ self._rates[2]
            done = self._kernel(
                start,
                first,
                hs[j : j + 1],
                f_ext[j : j + 1],
                torques[j : j + 1],
                pressures[j : j + 1],
                out[j : j + 1],
                full[j : j + 1],
                its[j : j + 1],
            )
            if done == 0:
                break
            lams[j] = self.quad.history[0, : self.quad.lam.size]
            full[j, 1, self._moved] += self._rates[0]
            full[j, 2, self._moved] += self._rates[1]
            accepted += 1
            u, v, a, qdd = out[j]
            first = 2 * qdd - state.qdd if j + 1 < m and hs[j + 1] == hs[j] else qdd
            state = StepState(u, v, a, qdd, ts[j])
            start = (u, v, a, qdd, float(ts[j]))
        return Run(accepted, out, full, its, lams[:accepted])

    def _kernel(self, start, guess, hs, f_ext, torques, pressures, out, full, its) -> int:  # type: ignore[no-untyped-def]
        """:func:`.kernels.ga_run` on the engine's arrays."""
        alpha, model, moments, pressure, springs, emap, mass, nets, factors, work = self._fixed
        run = kernels.ga_run_bodies if self.quad.lam.size else kernels.ga_run
        return int(
            run(
                start,
                guess,
                hs,
                alpha,
                self._newton[1],
                f_ext,
                torques,
                pressures,
                model,
                moments,
                pressure,
                springs,
                emap,
                mass,
                nets,
                factors,
                work,
                self._expansion,
                out,
                full,
                its,
            )
        )

    def _values(self, ts: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The external forces, moments and pressures at the times ``ts``: ``(m, n)``
        arrays, ``m`` the rows of :meth:`LoadClock.table`. When nothing varies in time
        and no drive moves (then ``run`` writes into the forces) the arrays of ``m`` rows
        are computed once: the kernel only reads them."""
        if self._steady is None:
            return self._tabulate(ts)
        found = self._steady.get(len(ts))
        if found is None:
            found = self._steady[len(ts)] = self._tabulate(ts)
        return found

    def _tabulate(self, ts: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_values`, computed."""
        loads, moments, pressures = self._clock.table(ts)
        if self._constant is not None:
            f_ext = np.empty((len(loads), self.n_free))
            f_ext[:] = self._constant
        else:
            f_ext = loads @ self._load_matrix.T  # (a sparse matrix gives Fortran order)
        # C order: one signature of the kernel (the ahead-of-time kernels have the warm-up's)
        c = np.ascontiguousarray
        return c(f_ext), c(moments * self._torques), c(pressures * self._pressure_values)

    def full(
        self, u: np.ndarray, v: np.ndarray, qdd: np.ndarray, t: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full ``q, v, qdd`` of a free state at ``t`` (computed by the step that produced it)."""
        if self._full is not None and self._full[0] is u:
            f = self._full[1]
            return f[0], f[1], f[2]
        Z = self.problem.elimination.Z.tocsr()
        h, hd, hdd = self.drive.rates(t)
        return h + Z @ u, Z @ v + hd, Z @ qdd + hdd


class Run(NamedTuple):
    """Steps of :meth:`CompiledEngine.run`: ``len(its)`` steps taken (those asked for, or
    fewer: up to a time at which a load's time function raises), the first ``accepted``
    converged; step ``j`` has ``out[j]`` (free ``u, v, a, qdd``), ``full[j]`` (full ``q,
    v, qdd``) and ``its[j]`` Newton iterations; ``multipliers[j]`` those of the
    quadratic rows (``(accepted, 0)`` without rigid bodies)."""

    accepted: int
    out: np.ndarray
    full: np.ndarray
    its: np.ndarray
    multipliers: np.ndarray


class LoadClock:
    """The time functions of the loads, the point moments and the pressures, each
    distinct one evaluated once per time (a table shared by a force and a moment is read
    once a step): ``loads(t)``, ``moments(t)``, ``pressures(t)`` are their values in the
    order given."""

    def __init__(self, *groups: list) -> None:
        self._functions: list = []
        index: dict[int, int] = {}
        self._groups: list[np.ndarray] = []
        for group in groups:
            rows = []
            for time in group:
                if id(time) not in index:
                    index[id(time)] = len(self._functions)
                    self._functions.append(time)
                rows.append(index[id(time)])
            self._groups.append(np.array(rows, dtype=np.int64))
        self._t: float | None = None
        self._values = np.zeros(len(self._functions))
        # all constant (gravity, fixed loads): their values, the same at every time
        self._fixed: list[float] | None = None
        if all(type(time) is Constant for time in self._functions):
            self._fixed = [float(time(0.0)) for time in self._functions]

    @property
    def fixed(self) -> bool:
        """Whether every time function is a constant (their values the same at every time)."""
        return self._fixed is not None

    def _at(self, t: float, group: int) -> np.ndarray:
        if t != self._t:
            self._values = np.array([time(t) for time in self._functions], dtype=float)
            self._t = t
        return self._values[self._groups[group]]

    def loads(self, t: float) -> np.ndarray:
        return self._at(t, 0)

    def table(self, ts: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The three groups' values at the times ``ts``: ``(rows, group size)``, a row a
        time up to the first time at which a function raises (a formula undefined there):
        at the first time the error is raised, at a later one the table stops before it
        (the step that needs that time raises it when it comes first)."""
        rows: list[list[float]] = []
        if self._fixed is not None:  # no function to call
            rows = [self._fixed] * len(ts)
        else:
            for i, t in enumerate(ts):
                try:
                    rows.append([float(time(t)) for time in self._functions])
                except Exception:
                    if i == 0:
                        raise
                    break
        values = np.array(rows, dtype=float).reshape(len(rows), len(self._functions))
        return values[:, self._groups[0]], values[:, self._groups[1]], values[:, self._groups[2]]

    def moments(self, t: float) -> np.ndarray:
        return self._at(t, 1)

    def pressures(self, t: float) -> np.ndarray:
        return self._at(t, 2)


def moment_directors(problem: Problem, pos: np.ndarray, moments: list | None = None) -> Moments:
    """:class:`.kernels.Moments` of the point moments ``moments`` (default the problem's:
    ``(L, moment, time)``): the rows of ``L Z`` (``L`` the map from DOFs to the director at
    the moment's node, or to a body's ``(c, s)``) in the banded numbering (``pos``: free
    coordinate -> row) and ``L q_p``."""
    elim = problem.elimination
    Z = elim.Z.tocsr()
    rows = [L for L, _, _ in (problem.loads.moments if moments is None else moments)]
    if not rows:
        return Moments(np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
    L = sp.vstack(rows).tocsr()
    LZ = (L @ Z).tocsr()
    LZ.eliminate_zeros()
    return Moments(
        LZ.indptr.astype(np.int64), pos[LZ.indices].astype(np.int64), LZ.data.astype(float), L @ elim.q_p
    )


def pressure_matrices(problem: Problem, perm: np.ndarray, width: int) -> Pressure:
    """:class:`.kernels.Pressure` of the problem's follower pressures: ``Z^T P Z`` in the
    banded numbering (``perm``: row -> free coordinate), stacked, and the lower bands of
    their symmetric parts (half-bandwidth ``width``: ``P`` couples only coordinates an
    element couples)."""
    elim = problem.elimination
    if not problem.loads.pressures:
        empty = Csr(np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0))  # (0, n_free)
        return Pressure(empty, np.zeros((0, elim.n_free, width + 1)))
    Z = elim.Z.tocsr()
    blocks, bands = [], []
    for P, _, _ in problem.loads.pressures:
        Pz = (Z.T @ P @ Z).tocsr()[perm][:, perm].tocsr()
        blocks.append(Pz)
        sym = (0.5 * (Pz + Pz.T)).tocoo()
        band = np.zeros((elim.n_free, width + 1))
        low = sym.row >= sym.col
        np.add.at(band, (sym.col[low], sym.row[low] - sym.col[low]), sym.data[low])
        bands.append(band)
    return Pressure(csr(sp.vstack(blocks).tocsr()), np.stack(bands))


def quadratic_arrays(problem: Problem, pos: np.ndarray, steps: int) -> Quadratic:
    """:class:`.kernels.Quadratic` of the problem's quadratic rows (rigid bodies) on the
    free coordinates in the banded numbering (``pos``: free coordinate -> row), with a
    history of ``steps`` rows; empty arrays without rows."""
    quad, elim = problem.quadratic, problem.elimination
    m, nf = quad.count, elim.n_free
    Z = elim.Z if elim.Z.format == "csr" else elim.Z.tocsr()
    rows = quad.rows
    touched = sets.unique(
        np.concatenate(
            [np.zeros(0, dtype=np.int64)]
            + [
                np.concatenate([sp.coo_matrix(r.H).row, sp.coo_matrix(r.H).col, np.nonzero(r.a)[0]])
                for r in rows
            ]
        ).astype(np.int64)
    )
    local = {int(d): k for k, d in enumerate(touched)}
    Zt = rows_of(Z, touched)
    hptr, hr, hc, hv = [0], [], [], []
    uptr, ui, uj, uv = [0], [], [], []
    a = np.zeros((m, touched.size))
    for i, r in enumerate(rows):
        H = sp.coo_matrix(r.H)
        keep = H.data != 0
        hr += [local[int(x)] for x in H.row[keep]]
        hc += [local[int(x)] for x in H.col[keep]]
        hv += list(H.data[keep])
        hptr.append(len(hv))
        a[i] = np.asarray(r.a, float)[touched]
        Hu = sp.coo_matrix(quad.Hu[i])
        row, col = pos[Hu.row], pos[Hu.col]
        low = (row >= col) & (Hu.data != 0)
        ui += list(row[low])
        uj += list(col[low])
        uv += list(Hu.data[low])
        uptr.append(len(uv))

    def ints(x: list) -> np.ndarray:
        return np.array(x, dtype=np.int64)

    return Quadratic(
        Zt.indptr.astype(np.int64),
        pos[Zt.indices].astype(np.int64),
        Zt.data.astype(float),
        touched,
        ints(hptr),
        ints(hr),
        ints(hc),
        np.array(hv, dtype=float),
        a,
        quad.b.astype(float).copy(),
        quad.scale.astype(float).copy(),
        ints(uptr),
        ints(ui),
        ints(uj),
        np.array(uv, dtype=float),
        np.zeros(m),
        np.zeros((m, touched.size)),
        np.zeros((m, nf)),
        np.zeros((m, m)),
        np.zeros(m, dtype=np.int64),
        np.zeros(touched.size),
        np.zeros((m, touched.size)),
        np.zeros(m),
        np.zeros(m),
        np.zeros(nf),
        np.array([CONSTRAINT_TOL], dtype=float),
        np.zeros((steps, max(m, 1))),
    )


@lru_cache(maxsize=8)
def empty_quadratic(n_free: int, steps: int) -> np.ndarray:
    """:func:`.kernels.pack_quadratic` of :func:`quadratic_arrays` without quadratic rows
    (``n_free`` free coordinates, a history of ``steps`` rows), read-only: the engine
    copies it into its factors' state."""
    empty = np.zeros(0, dtype=np.int64)
    none = np.zeros(0)
    start = np.zeros(1, dtype=np.int64)
    packed = kernels.pack_quadratic(
        Quadratic(
            start,
            empty,
            none,
            empty,
            start,
            empty,
            empty,
            none,
            np.zeros((0, 0)),
            none,
            none,
            start,
            empty,
            empty,
            none,
            none,
            np.zeros((0, 0)),
            np.zeros((0, n_free)),
            np.zeros((0, 0)),
            empty,
            none,
            np.zeros((0, 0)),
            none,
            none,
            np.zeros(n_free),
            np.array([CONSTRAINT_TOL], dtype=float),
            np.zeros((steps, 1)),
        )
    )
    packed.flags.writeable = False
    return packed


def spring_arrays(problem: Problem, pos: np.ndarray) -> tuple[Springs, sp.csr_matrix | None, np.ndarray]:
    """:class:`.kernels.Springs` of the problem's spring-dampers (the operators of its
    :class:`bezbeam.solver.springs.SpringForces`: the rows ``S = [R; W]`` times ``Z`` in
    the banded numbering, ``pos``: free coordinate -> row), with ``S`` and its offsets
    ``[r0; w0]`` (for the drives: ``off = S q_p + [r0; w0]``, ``rate = S h'``); empty
    arrays and ``None`` without springs."""
    found = spring_rows(problem)
    if found is None:
        none = np.zeros(0)
        return (
            Springs(
                np.zeros(1, dtype=np.int64),
                np.zeros(0, dtype=np.int64),
                none,
                none,
                none,
                np.zeros((0, 3)),
                np.zeros(2, dtype=np.int64),
            ),
            None,
            none,
        )
    forces, S, s0 = found
    elim = problem.elimination
    SZ = (S @ elim.Z.tocsr()).tocsr()
    SZ.eliminate_zeros()
    par = np.zeros((len(forces.k) + len(forces.kr), 3))
    par[: len(forces.k), 0], par[: len(forces.k), 1], par[: len(forces.k), 2] = forces.k, forces.c, forces.l0
    par[len(forces.k) :, 0], par[len(forces.k) :, 1] = forces.kr, forces.cr
    damped = int(bool(np.any(forces.c != 0.0) or np.any(forces.cr != 0.0)))
    springs = Springs(
        SZ.indptr.astype(np.int64),
        pos[SZ.indices].astype(np.int64),
        SZ.data.astype(float),
        S @ elim.q_p + s0,
        np.zeros(S.shape[0]),
        par,
        np.array([len(forces.k), damped], dtype=np.int64),
    )
    return springs, S, s0
