"""Generalized-alpha time integration of ``M q'' + Q(q) = f(q, t)`` on the free coordinates.

The method and its formulas are in :mod:`.alpha`; an :class:`.engines.Engine` does the
steps. Here is what is the same whatever the engine: the Newton iteration starts from
the linearly extrapolated acceleration; a step whose Newton iteration fails is halved
(repeatedly) and the next step tries the nominal size again.

An engine with a ``run`` method (the compiled one: ``run_steps`` at a time) is asked for
the nominal steps ahead in one call, Newton starting each as it would here; the states
it returns are yielded one by one, and at the first step that fails the halving goes on
from the last converged state as above. Same steps, same states, fewer calls.

The integrator is a generator of :class:`.system.DynamicState` so that writers and
progress bars consume states as they come; :func:`generalized_alpha_blocks` yields them
in the blocks they come in (a run's steps at once), for consumers that do a block's
work at once (the solve loop: sensor positions and energies).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from ...errors import SolverError
from ...vocabulary import ENGINE, MAX_HALVINGS, NEWTON_MAX_ITER, NEWTON_TOL, RHO_INF
from ..problem import Problem
from .alpha import AlphaParameters, Newton, StepState
from .engines import Engine, make_engine
from .system import DynamicState, consistent_start, initial_acceleration


def generalized_alpha(
    problem: Problem,
    t_end: float,
    dt: float,
    rho_inf: float = RHO_INF,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    tol: float = NEWTON_TOL,
    max_iter: int = NEWTON_MAX_ITER,
    max_halvings: int = MAX_HALVINGS,
    modified: bool = True,
    engine: str | Engine = ENGINE,
) -> Iterator[DynamicState]:
    """Yield the state after every accepted step from ``t = 0`` to ``t_end``: the states
    of :func:`generalized_alpha_blocks` one by one (its arguments and contract)."""
    for block in generalized_alpha_blocks(
        problem, t_end, dt, rho_inf, q0, v0, tol, max_iter, max_halvings, modified, engine
    ):
        yield from block


def generalized_alpha_blocks(
    problem: Problem,
    t_end: float,
    dt: float,
    rho_inf: float = RHO_INF,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    tol: float = NEWTON_TOL,
    max_iter: int = NEWTON_MAX_ITER,
    max_halvings: int = MAX_HALVINGS,
    modified: bool = True,
    engine: str | Engine = ENGINE,
    stop: Callable[[], bool] | None = None,
) -> Iterator[StateBlock]:
    """Yield the states after every accepted step from ``t = 0`` to ``t_end``, in blocks:
    the steps of one engine run at a time (:class:`StateBlock`; a single step's block
    holds one state).

    The first state yielded is the initial one (``step = 0``, a block of its own). Newton stops when the
    correction moves no control point by more than ``tol`` times the structure's size:
    measured on the Bézier nets whatever the element, so the test does not depend on
    the basis (ANCF gradients are not lengths) and both elements take the same
    iterations, Newton being affine invariant. On failure
    after ``max_halvings`` halvings ``SolverError`` is raised; the states already
    yielded are all converged. ``engine`` is an engine name
    (:func:`.engines.make_engine` builds it) or an :class:`.engines.Engine` made for
    ``problem`` and ``rho_inf``; both engines take the same Newton path.
    ``q0``, ``v0`` are the initial full coordinates and velocities (default: the
    reference, at rest but for the rigid bodies' initial velocities,
    :attr:`~bezbeam.solver.problem.Problem.v0`); their free parts are taken, the
    supports' coordinates and rates being those of the drives at ``t = 0``
    (:mod:`bezbeam.solver.drives`). With rigid bodies the quadratic constraints are held
    by multipliers (:class:`.numpy_step.ConstrainedEngine`): the velocities are projected
    onto them at the start, and every state carries ``constraint_error`` (the drift:
    its maximum over the run is what a run reports) and ``multipliers``. Once ``stop()``
    is true the generator ends before its next engine call (its consumer has gone:
    :func:`bezbeam.study.ahead.ahead`).
    """
    if not dt > 0 or not t_end > 0:
        raise ValueError("dt and t_end must be positive")
    elim = problem.elimination
    par = AlphaParameters.from_rho(rho_inf)
    if isinstance(engine, str):
        stepper = make_engine(problem, engine, par)
    else:
        stepper = engine
        if stepper.problem is not problem:
            raise ValueError("the engine was made for another problem")
        if stepper.alpha != par:
            raise ValueError(
                f"the engine was made for other generalized-alpha parameters than rho_inf = {rho_inf}"
            )
        stepper.invalidate()  # a run starts without factors, whoever ran before
    newton = Newton(tol * problem.size, max_iter, modified)
    u = elim.reduce(problem.q0 if q0 is None else q0)
    v = elim.reduce(problem.v0 if v0 is None else v0)
    quad = problem.quadratic
    lam: np.ndarray | None = None
    if quad.count:
        v, qdd, lam = consistent_start(problem, u, v, 0.0)
        stepper.multipliers = lam  # type: ignore[attr-defined]
    else:
        qdd = initial_acceleration(problem, u, 0.0, v, stepper.solve_mass)
    t, step = 0.0, 0
    state = StepState(u, v, qdd.copy(), qdd, t)

    def record(
        u: np.ndarray, v: np.ndarray, qdd: np.ndarray, t: float, its: int, step: int, h: float
    ) -> DynamicState:
        q, qd, qdd_full = stepper.full(u, v, qdd, t)
        if not problem.bodies:
            return DynamicState(t, q, qd, qdd_full, its, step, h)
        multipliers = getattr(stepper, "multipliers", None)
        return DynamicState(
            t,
            q,
            qd,
            qdd_full,
            its,
            step,
            h,
            problem.constraint_error(q, t),
            None if multipliers is None else multipliers.copy(),
        )

    yield StateBlock([record(u, v, qdd, t, 0, 0, dt)])
    n_steps = int(round(t_end / dt))
    if abs(n_steps * dt - t_end) > 1e-9 * t_end:
        n_steps = int(np.ceil(t_end / dt - 1e-9))
    qdd_prev: np.ndarray | None = None
    h_prev: float | None = None
    # an engine that takes several steps a call (with rigid bodies its runs carry the
    # multipliers; the states the constraint error, as single steps)
    runner = getattr(stepper, "run", None)
    run_steps = int(getattr(stepper, "run_steps", 1))
    k = 0  # steps done
    while k < n_steps:
        failed = False  # the whole step k + 1 already failed (in a run)
        if stop is not None and stop():
            return
        if runner is not None:
            hs, ts = schedule(t, k, min(run_steps, n_steps - k), dt, t_end, n_steps)
            guess = 2 * qdd - qdd_prev if qdd_prev is not None and h_prev == hs[0] else None
            done = runner(state, np.array(hs), ts, newton, guess)
            out, full, its = done.out, done.full, done.its
            counts, qs, vs, qdds = its.tolist(), full[:, 0], full[:, 1], full[:, 2]  # views of the rows
            m = done.accepted
            if m and not problem.bodies:  # the columns; the states made when asked for
                yield StateBlock.of_columns(
                    ts[:m], list(range(step + 1, step + m + 1)), counts[:m], hs[:m], qs[:m], vs[:m], qdds[:m]
                )
                step += m
            elif m:
                block = []
                for j in range(m):
                    step += 1
                    block.append(
                        DynamicState(
                            ts[j],
                            qs[j],
                            vs[j],
                            qdds[j],
                            counts[j],
                            step,
                            hs[j],
                            problem.constraint_error(qs[j], ts[j]),
                            done.multipliers[j].copy(),
                        )
                    )
                yield StateBlock(block, qs[:m], vs[:m])
            if done.accepted:
                last = done.accepted - 1
                qdd_prev, h_prev = (out[last - 1, 3] if last else qdd), hs[last]
                u, v, a, qdd = out[last]
                t = ts[last]
                state = StepState(u, v, a, qdd, t)
                k += done.accepted
            if 0 < done.accepted == len(its):  # all it took converged (it may take fewer than asked)
                continue
            failed = True
        k += 1
        t_target = min(k * dt, t_end) if k < n_steps else t_end
        h_nominal = t_target - t
        pieces, halvings = 1, 0
        while True:
            h = h_nominal / pieces
            if not failed:
                trial = state
                ok = True
                total_its = 0
                # Predict the acceleration by linear extrapolation when the step size repeats.
                guess = 2 * qdd - qdd_prev if pieces == 1 and qdd_prev is not None and h_prev == h else None
                for _ in range(pieces):
                    if stop is not None and stop():
                        return
                    result = stepper.step(trial, h, newton, guess)
                    guess = None
                    if result is None:
                        ok = False
                        break
                    trial, its_ = result
                    total_its += its_
                if ok:
                    break
            failed = False
            if halvings == max_halvings:
                raise SolverError(
                    f"Newton failed at t = {t:.6g} s even with the step cut to {h:.3g} s"
                    + strain_diagnosis(problem, problem.expand(u, t))
                )
            halvings += 1
            pieces *= 2
            stepper.invalidate()
        qdd_prev, h_prev = (qdd, h) if pieces == 1 else (None, None)
        state = trial
        u, v, _, qdd, t = state
        step += 1
        yield StateBlock([record(u, v, qdd, t, total_its, step, h_nominal)])


class StateBlock:
    """Accepted states in order: the columns ``t``, ``step``, ``iterations``, ``h``
    (lists of Python numbers) and the full coordinates, velocities and accelerations as
    ``(m, ndof)`` arrays ``q``, ``v``, ``qdd`` (row ``j`` is state ``j``'s: views of an
    engine run's array, or stacked from the states), and the
    :class:`~.system.DynamicState` objects ``states`` (iterating the block gives them).

    A block of an engine run without rigid bodies is made of the columns
    (:meth:`of_columns`) and makes its states only when they are asked for (the same
    objects, values and types as built one by one); a block made of states takes its
    columns from them."""

    __slots__ = ("_states", "_t", "_step", "_iterations", "_h", "_q", "_v", "_qdd")

    def __init__(
        self, states: list[DynamicState], q: np.ndarray | None = None, v: np.ndarray | None = None
    ) -> None:
        self._states: list[DynamicState] | None = states
        self._t: list[float] | None = None
        self._step: list[int] | None = None
        self._iterations: list[int] | None = None
        self._h: list[float] | None = None
        self._q, self._v = q, v
        self._qdd: np.ndarray | None = None

    @classmethod
    def of_columns(
        cls,
        t: list[float],
        step: list[int],
        iterations: list[int],
        h: list[float],
        q: np.ndarray,
        v: np.ndarray,
        qdd: np.ndarray,
    ) -> StateBlock:
        """The block of these columns (states without rigid bodies: no constraint error
        or multipliers)."""
        block = cls.__new__(cls)
        block._states = None
        block._t, block._step, block._iterations, block._h = t, step, iterations, h
        block._q, block._v, block._qdd = q, v, qdd
        return block

    @property
    def states(self) -> list[DynamicState]:
        if self._states is None:
            q, v, qdd = self._q, self._v, self._qdd
            assert self._t is not None and self._step is not None and self._iterations is not None
            assert self._h is not None and q is not None and v is not None and qdd is not None
            self._states = [
                DynamicState(t, q[j], v[j], qdd[j], its, step, h)
                for j, (t, its, step, h) in enumerate(zip(self._t, self._iterations, self._step, self._h))
            ]
        return self._states

    def __len__(self) -> int:
        return len(self._states) if self._states is not None else len(self._t or ())

    def __iter__(self) -> Iterator[DynamicState]:
        return iter(self.states)

    @property
    def t(self) -> list[float]:
        if self._t is None:
            self._t = [s.t for s in self.states]
        return self._t

    @property
    def step(self) -> list[int]:
        if self._step is None:
            self._step = [s.step for s in self.states]
        return self._step

    @property
    def iterations(self) -> list[int]:
        if self._iterations is None:
            self._iterations = [s.iterations for s in self.states]
        return self._iterations

    @property
    def h(self) -> list[float]:
        if self._h is None:
            self._h = [s.h for s in self.states]
        return self._h

    @property
    def q(self) -> np.ndarray:
        if self._q is None:
            self._q = np.stack([s.q for s in self.states])
        return self._q

    @property
    def v(self) -> np.ndarray:
        if self._v is None:
            self._v = np.stack([s.v for s in self.states])
        return self._v

    @property
    def qdd(self) -> np.ndarray:
        if self._qdd is None:
            self._qdd = np.stack([s.qdd for s in self.states])
        return self._qdd

    @property
    def constraint_error(self) -> list[float]:
        """The states' ``constraint_error`` (0.0 in a block of columns: no rigid bodies)."""
        if self._states is None:
            return [0.0] * len(self)
        return [s.constraint_error for s in self._states]


def schedule(
    t: float, k: int, m: int, dt: float, t_end: float, n_steps: int
) -> tuple[list[float], list[float]]:
    """The sizes and end times of steps ``k + 1 .. k + m`` from time ``t`` (``k`` steps
    done), each step ending at its multiple of ``dt`` (the last at ``t_end``), computed
    as the steps compute them: ``h = t_target - t``, then ``t + h``."""
    hs, ts = [], []
    for i in range(k + 1, k + m + 1):
        t_target = min(i * dt, t_end) if i < n_steps else t_end
        h = t_target - t
        t = t + h
        hs.append(h)
        ts.append(t)
    return hs, ts


ARC_SERIES_RANGE = 0.8
"""The bend angle per element (rad) up to which the structural model's arc-strain
correction is fitted (``StructuralModel.arc_strains``)."""


def strain_diagnosis(problem: Problem, q: np.ndarray) -> str:
    """Where the state ``q`` strains most: the element bent furthest (its bend angle, the
    mean curvature times its length) and the largest axial and shear strains, as the tail
    of a solver failure's message (empty for the continuum model)."""
    from ..elastic import StructuralModel

    model = problem.model
    if not isinstance(model, StructuralModel):
        return ""
    strains = model.strains_at(problem.mesh.element_dofs(q), np.linspace(0.0, 1.0, 5))
    bend = np.abs(strains["curvature"]).max(axis=1) * problem.mesh.lengths
    k = int(np.argmax(bend))
    axial, shear = np.abs(strains["axial_strain"]).max(), np.abs(strains["shear_strain"]).max()
    note = (
        f", beyond the {ARC_SERIES_RANGE} rad the arc-strain correction is fitted for: more elements"
        if bend[k] > ARC_SERIES_RANGE
        else ""
    )
    # The director is interpolated linearly between the element's ends: bent by nearly pi,
    # the element's mid director vanishes (the kinematic limit of the element).
    shrink = problem.mesh.director_shrink(q)[k]
    if shrink < 0.5:
        note += (
            f" (its director, linear between the ends, shrinks to {shrink:.2g} of their length"
            " mid-element: a bend near pi is the element's limit)"
        )
    return (
        f"; at the last converged state element {k} of {len(bend)} bends by {bend[k]:.3g} rad{note};"
        f" largest axial strain {axial:.3g}, shear strain {shear:.3g}"
    )
