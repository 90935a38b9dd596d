"""Solve a scenario into arrays: :func:`simulate` returns a :class:`Solution` and writes nothing.

The solve loop is shared with :func:`bezbeam.study.run.run`, which adds the writers:
every accepted state (a load step or a time step) goes to each *sink* as it comes
(``sink.record(step, t, q, v, positions, energies)``), so files are written while the
solver runs and a failed or interrupted run keeps every converged step. A dynamic run
takes the states in the blocks the integrator gives (an engine call's steps:
:func:`~bezbeam.solver.dynamics.generalized_alpha_blocks`) and computes a block's sensor
positions and energies at once (the numbers of one state at a time, bit for bit).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import TYPE_CHECKING, Any, Protocol, cast

import numpy as np

from .. import vocabulary as V
from ..errors import InputError, OutputError, SolverError
from ..io.scenario import Scenario
from ..solver.problem import Problem
from ..viz.progress import Progress
from .ahead import ahead
from .ahead import enabled as ahead_enabled
from .build import build_problem, check_initial_motion, check_static, initial_velocity
from .interrupts import critical, decided, raise_pending

if TYPE_CHECKING:  # the dynamics by dynamic runs, .mechanism by the runs with rigid bodies
    from ..solver.dynamics import Engine, StateBlock
    from .mechanism import AngleTracker, BodyShapes

ENERGY_NAMES = ("kinetic", "gravitational", "strain", "total")


class Sink(Protocol):
    """Receives every accepted state of a static or dynamic solve, in order.

    A sink may also have ``flush()`` and ``discard()``: it then holds what ``record``
    is given until ``flush`` writes it (in one call), and sees a segment of states
    before the other sinks do (:class:`_Feed`). ``record_segment(segment)``, if a sink
    has it, takes a :class:`Segment` of states in one call instead of ``record``."""

    def record(
        self,
        step: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray | None,
        positions: np.ndarray,
        energies: dict[str, float] | None,
    ) -> None: ...


@dataclass(frozen=True, eq=False)
class Setup:
    """A scenario ready to solve: its problem and the engine that will run it."""

    scenario: Scenario
    problem: Problem
    engine: str | None = None
    """``"compiled"`` or ``"numpy"`` for generalized-alpha runs, else ``None``."""
    engine_note: str | None = None
    """Why ``auto`` chose the NumPy engine."""
    stepper: Engine | None = None
    """The engine itself (built once here, with everything it computes for the problem)."""
    v0: np.ndarray | None = None
    """Dynamic runs: the initial velocities of ``[initial]`` (``None``: at rest)."""


def prepare(scenario: Scenario) -> Setup:
    """Build the problem and the engine; every input error is raised here."""
    problem = build_problem(scenario)
    _check_count(scenario, problem)
    if scenario.analysis == "static":
        check_static(scenario, problem)
    driven = [i for i, s in enumerate(scenario.supports) if s.motion]
    refused = {"buckling": "a buckling analysis", "arc-length": "an arc-length path"}
    kind = "arc-length" if scenario.analysis == "static" else scenario.analysis
    if driven and kind in refused and (kind != "arc-length" or scenario.path_following == "arc-length"):
        raise InputError(
            str(scenario.path),
            f"support[{driven[0]}].motion",
            f"{refused[kind]} takes supports without motion (the motion would not scale with the load)",
        )
    _check_bodies(scenario, problem)
    if scenario.analysis != "dynamic":
        return Setup(scenario, problem)
    check_initial_motion(scenario, problem)
    v0 = initial_velocity(scenario, problem)
    if scenario.integrator != "generalized-alpha":
        return Setup(scenario, problem, v0=v0)
    from ..solver.dynamics import AlphaParameters, make_engine

    try:
        stepper = make_engine(problem, scenario.engine, AlphaParameters.from_rho(scenario.rho_inf))
    except ValueError as exc:
        raise InputError(str(scenario.path), "analysis.engine", str(exc)) from None
    return Setup(scenario, problem, stepper.name, stepper.note, stepper, v0)


def _check_bodies(scenario: Scenario, problem: Problem) -> None:
    """What does not hold rigid bodies' constraints (multipliers) yet is refused up front."""
    if not problem.quadratic.count:
        return
    refused = {
        "analysis.type": scenario.analysis == "buckling",
        "analysis.path": scenario.analysis == "static" and scenario.path_following == "arc-length",
        "analysis.integrator": scenario.analysis == "dynamic" and scenario.integrator != "generalized-alpha",
    }
    for key, bad in refused.items():
        if bad:
            value = {"analysis.type": "buckling", "analysis.path": "arc-length"}.get(key, scenario.integrator)
            raise InputError(
                str(scenario.path),
                key,
                f"{value} does not hold the rigid bodies' joints yet (their Lagrange multipliers):"
                " use a dynamic run with generalized-alpha, load steps or modes",
            )


def _check_count(scenario: Scenario, problem: Problem) -> None:
    """A modes or buckling run asks for fewer modes than the problem's free coordinates."""
    most = problem.elimination.n_free - 1
    if scenario.analysis in ("modes", "buckling") and scenario.count > most:
        raise InputError(
            str(scenario.path),
            "analysis.count",
            f"{scenario.count} modes asked, and this mesh has {most + 1} free coordinates:"
            f" at most {most} (or more elements)",
        )


@dataclass(frozen=True, eq=False)
class CriticalPoints:
    """Limit or bifurcation points of a static path: their ``row`` in ``Solution.t`` (the
    state at the point is recorded there), ``load_factor`` and the ``(k, 2)``
    ``displacements[name]`` of every sensor."""

    row: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    load_factor: np.ndarray = field(default_factory=lambda: np.zeros(0))
    displacements: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.row)

    def summary(self) -> list[dict[str, Any]]:
        """The points as ``summary.json`` lists them."""
        return [
            {
                "row": int(r),
                "load_factor": float(f),
                "displacements": {name: [float(v) for v in d[i]] for name, d in self.displacements.items()},
            }
            for i, (r, f) in enumerate(zip(self.row, self.load_factor))
        ]


@dataclass(eq=False)  # == by identity: the generated one raised on two solutions' arrays
class Solution:
    """What a solve produced, as arrays.

    ``t`` is the time (dynamic) or the load factor (static) of each recorded state,
    the first being the initial one; modal runs record none. ``sensors[name]`` is
    ``(len(t), 2)`` positions, ``reference[name]`` the reference position;
    ``energies[name]`` (kinetic, gravitational, strain, total) the energies at the
    times ``energy_t``: every step with ``output.energies``, else every
    ``output.every``-th.
    """

    scenario: Scenario
    problem: Problem
    status: str = "ok"
    """``ok``, ``failed`` (the solver gave up: ``message`` says why), ``interrupted`` or
    ``write-failed`` (an output file could not be written: the message names it)."""
    message: str = ""
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sensors: dict[str, np.ndarray] = field(default_factory=dict)
    reference: dict[str, np.ndarray] = field(default_factory=dict)
    energy_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    energies: dict[str, np.ndarray] = field(default_factory=dict)
    final_energies: dict[str, float] = field(default_factory=dict)
    """Energies of the last state (for a static run: strain and gravitational)."""
    q: np.ndarray | None = None
    """Full coordinates of the last state."""
    v: np.ndarray | None = None
    """Velocities of the last state (dynamic)."""
    steps: int = 0
    newton_iterations: int = 0
    engine: str | None = None
    engine_note: str | None = None
    wall_time_s: float = 0.0
    frequencies_hz: np.ndarray | None = None
    """Modal runs: the frequencies, ascending."""
    mode_shapes: np.ndarray | None = None
    """Modal runs: ``(count, ndof)`` full-coordinate shapes."""
    stability: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    """Static runs: the number of negative eigenvalues of the reduced tangent at each
    recorded state (0: stable); empty with rigid bodies (not computed)."""
    limit_points: CriticalPoints = field(default_factory=CriticalPoints)
    """Static runs: where the load factor turned (arc-length path)."""
    bifurcation_points: CriticalPoints = field(default_factory=CriticalPoints)
    """Static runs: where the tangent lost (or regained) definiteness while the load went on."""
    buckling_factors: np.ndarray | None = None
    """Buckling runs: the critical load factors, ascending."""
    buckling_shapes: np.ndarray | None = None
    """Buckling runs: ``(count, ndof)`` mode shapes (largest control-point displacement 1)."""
    states: list[tuple[float, np.ndarray, np.ndarray | None]] | None = None
    """With ``keep_states``: ``(t, q, v)`` of every recorded state."""
    bodies: dict[str, np.ndarray] = field(default_factory=dict)
    """Rigid bodies: ``(len(t), 3)`` centre of mass ``x, y`` and the angle (unwrapped) of
    each body by name."""
    warnings: list[str] = field(default_factory=list)
    """What the run noticed about its own results (see :class:`_BendWatch`)."""
    constraint_drift: float | None = None
    """Dynamic runs with rigid bodies: the largest constraint error of any state (the
    integrator's ``constraint_error``; at round-off for the index-3 form)."""

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def load_factor(self) -> np.ndarray:
        """The load factors of a static run (its ``t``)."""
        return self.t

    def displacements(self, name: str) -> np.ndarray:
        """``(len(t), 2)`` displacements of sensor ``name`` from its reference position."""
        return self.sensors[name] - self.reference[name]

    def summary(self) -> dict[str, Any]:
        """The contents of ``summary.json``."""
        sc, pr = self.scenario, self.problem
        out: dict[str, Any] = {
            "title": sc.title,
            "analysis": sc.analysis,
            "element": sc.element,
            "elements": pr.mesh.n_elements,
            "continuity": sc.continuity,
            "model": sc.elastic,
            "dofs": pr.ndof,
            "free_dofs": pr.elimination.n_free,
            "steps": self.steps,
            "newton_iterations": self.newton_iterations,
        }
        if self.engine is not None:
            out["engine"] = self.engine
            if self.engine_note:
                out["engine_note"] = self.engine_note
        if sc.analysis == "dynamic" and len(self.t):
            out["t"] = float(self.t[-1])
        if sc.analysis == "static":
            out["path"] = sc.path_following
            if len(self.t):
                out["load_factor"] = float(self.t[-1])
            out["limit_points"] = self.limit_points.summary()
            out["bifurcation_points"] = self.bifurcation_points.summary()
        if self.buckling_factors is not None:
            out["buckling_load_factors"] = [float(f) for f in self.buckling_factors]
        if self.frequencies_hz is not None:
            out["frequencies_hz"] = [float(f) for f in self.frequencies_hz]
        if self.final_energies:
            out["energies"] = self.final_energies
        if sc.analysis == "dynamic" and len(self.energy_t):
            out["energies_initial"] = {k: float(v[0]) for k, v in self.energies.items()}
        if self.constraint_drift is not None:
            out["constraint_drift"] = self.constraint_drift
        if self.bodies and len(self.t):
            out["bodies"] = {
                name: {"x": float(b[-1, 0]), "y": float(b[-1, 1]), "angle": float(b[-1, 2])}
                for name, b in self.bodies.items()
            }
        if self.warnings:
            out["warnings"] = list(self.warnings)
        out["wall_time_s"] = self.wall_time_s
        out["status"], out["message"] = self.status, self.message
        return out


def shapes_of(problem: Any) -> BodyShapes | None:
    """:func:`bezbeam.study.mechanism.body_shapes` of a problem with rigid bodies;
    ``None`` without them (and :mod:`.mechanism` not imported)."""
    if not getattr(problem, "bodies", None):
        return None
    from .mechanism import body_shapes

    return body_shapes(problem)


def angle_tracker(shapes: BodyShapes | None) -> AngleTracker | None:
    """The :class:`~bezbeam.study.mechanism.AngleTracker` of the bodies ``shapes``."""
    if shapes is None:
        return None
    from .mechanism import AngleTracker

    return AngleTracker(shapes)


@dataclass(frozen=True, eq=False, repr=False)
class Segment:
    """Consecutive accepted states: ``step``, ``t`` (lists), ``q``, ``v`` (``(m, ndof)``),
    sensor ``positions`` ``(m, len(sensors), 2)``, ``energies[j]`` (state ``j``'s dict or
    ``None``), Newton ``iterations`` and constraint errors (``drift``) of the integrator's
    states, made only if asked for (``states``, of the ``block``; ``None``, as ``v``, and
    the columns empty in a static run)."""

    step: list[int]
    t: list[float]
    q: np.ndarray
    v: np.ndarray | None
    positions: np.ndarray
    energies: list
    iterations: list[int] = field(default_factory=list)
    drift: list[float] = field(default_factory=list)
    block: StateBlock | None = None
    whole: Segment | None = None
    """The block whose states ``start`` on this segment holds (``None``: itself)."""
    start: int = 0

    def __len__(self) -> int:
        return len(self.t)

    def part(self, start: int, end: int) -> Segment:
        """States ``start`` to ``end - 1``."""
        cut = {name: None if (x := getattr(self, name)) is None else x[start:end] for name in _SLICED}
        return replace(self, **cast(dict[str, Any], cut), whole=self.whole or self, start=self.start + start)

    @property
    def states(self) -> list | None:
        """The integrator's states (:class:`~bezbeam.solver.dynamics.DynamicState`)."""
        return None if self.block is None else self.block.states[self.start : self.start + len(self)]

    def record_args(self, j: int) -> tuple:
        """State ``j`` as :meth:`Sink.record`'s arguments."""
        v = None if self.v is None else self.v[j]
        return (self.step[j], self.t[j], self.q[j], v, self.positions[j], self.energies[j])


_SLICED = ("step", "t", "q", "v", "positions", "energies", "iterations", "drift")


class _Recorder:
    """The sink that fills a :class:`Solution`."""

    def __init__(self, solution: Solution, names: list[str], keep_states: bool) -> None:
        self.solution, self.names = solution, names
        self.tracker = angle_tracker(shapes_of(solution.problem))
        self.bodies: list[dict[str, float]] = []
        self.t: list[float] = []
        self._positions: list[np.ndarray] = []  # (m, k, 2) per segment
        self.energy_t: list[float] = []
        self.energies: list[dict[str, float]] = []
        self.states: list | None = [] if keep_states else None

    def record_segment(self, segment: Segment) -> None:
        self.t.extend(segment.t)
        self._positions.append(segment.positions)
        for j in range(len(segment)) if self.tracker is not None or self.states is not None else ():
            _, t, q, v, _, _ = segment.record_args(j)
            if self.tracker is not None:
                self.bodies.append(self.tracker.columns(q))
            if self.states is not None:
                self.states.append((t, q, v))
        # The solve loop hands the same dict on until it computes new energies.
        for t, energies in zip(segment.t, segment.energies):
            if energies is not None and (not self.energies or self.energies[-1] is not energies):
                self.energy_t.append(t)
                self.energies.append(energies)

    def positions(self) -> np.ndarray:
        """``(len(t), len(names), 2)``: the sensor positions of the states recorded."""
        return np.concatenate([np.zeros((0, len(self.names), 2)), *self._positions])

    def finish(self) -> None:
        s = self.solution
        s.t = np.array(self.t)
        table = self.positions().reshape(len(self.t), len(self.names), 2)
        s.sensors = {name: table[:, i] for i, name in enumerate(self.names)}
        s.energy_t = np.array(self.energy_t)
        s.energies = (
            {k: np.array([e[k] for e in self.energies]) for k in ENERGY_NAMES} if self.energies else {}
        )
        s.states = self.states
        if self.tracker is not None:
            s.bodies = {
                name: np.array(
                    [[row[f"{name}_{c}"] for c in ("x", "y", "angle")] for row in self.bodies]
                ).reshape(-1, 3)
                for name in self.tracker.shapes.names
            }


def solve(
    setup: Setup, sinks: Sequence[Sink] = (), *, keep_states: bool = False, progress: bool = False
) -> Solution:
    """Solve ``setup``, feeding every accepted state to ``sinks``; never raises for a
    solver failure or Ctrl-C (``Solution.status`` says so)."""
    sc, problem = setup.scenario, setup.problem
    solution = Solution(sc, problem, engine=setup.engine, engine_note=setup.engine_note)
    sensors = problem.sensors
    reference = problem.positions(problem.q0, sensors)
    solution.reference = {s.name: reference[i] for i, s in enumerate(sensors)}
    recorder = _Recorder(solution, [s.name for s in sensors], keep_states)
    feed = _Feed(problem, recorder, sinks)
    started = time.perf_counter()
    try:
        raise_pending()  # a signal held while the run's files were opened
        if sc.analysis == "static":
            _static(setup, solution, feed, progress)
        elif sc.analysis == "modes":
            _modes(setup, solution)
        elif sc.analysis == "buckling":
            _buckling(setup, solution)
        else:
            _dynamic(setup, solution, feed, progress)
    except SolverError as exc:
        solution.status, solution.message = "failed", str(exc)
    except KeyboardInterrupt:
        decided()  # a second Ctrl-C while the run winds up changes nothing
        solution.status, solution.message = "interrupted", "interrupted by the user"
    except OutputError as exc:  # a file sink could not write: the run stops there
        solution.status, solution.message = "write-failed", f"cannot write {exc}"
    finally:
        recorder.finish()
        solution.wall_time_s = time.perf_counter() - started
    return solution


class _Feed:
    """Hands accepted states, with their sensor positions, to every sink and then to the
    recorder: one at a time (:meth:`__call__`) or a block at once (:meth:`block`), a
    :class:`Segment` at a time.

    Sinks with a ``flush`` method hold what they write (``sensors.csv``'s rows): they
    see a segment of states first and write it in one call, then the other sinks (the
    VTK series, the joints' reactions) and the recorder see it. A holding sink that
    fails drops the segment, which no other sink has seen: the files, the arrays and
    the counts stay at the segment's start."""

    def __init__(self, problem: Problem, recorder: _Recorder, sinks: Sequence[Sink]) -> None:
        # the recorder last: a sink that fails to write leaves the arrays (and so the
        # summary) at the last state the files hold
        self.problem, self.recorder = problem, recorder
        self._holding = [sink for sink in sinks if hasattr(sink, "flush")]
        self._direct = [sink for sink in sinks if not hasattr(sink, "flush")]

    def __call__(self, step: int, t: float, q: np.ndarray) -> None:
        """One state of a static run (no velocities, energies or integrator state), at once."""
        positions = self.problem.positions(q, self.problem.sensors)
        self._segment(Segment([step], [t], q[None], None, positions[None], [None]), None)

    def block(self, block: StateBlock, energies: list, every: int, commit: Any) -> None:
        """The states of ``block`` (``energies[j]`` the dict of state ``j``), their sensor
        positions computed at once, in segments that end at an output step (``step %
        every == 0``) or at the block's end; ``commit(segment)`` after the recorder took it."""
        positions, steps = self.problem.positions_of(block.q, self.problem.sensors), block.step
        columns = (block.iterations, block.constraint_error, block)
        whole = Segment(steps, block.t, block.q, block.v, positions, energies, *columns)
        start, last = 0, len(steps) - 1
        for j, step in enumerate(steps):
            if j == last or step % every == 0:
                self._segment(whole if start == 0 and j == last else whole.part(start, j + 1), commit)
                start = j + 1

    def _segment(self, segment: Segment, commit: Any) -> None:
        try:
            self._give(self._holding, segment)
            for sink in self._holding:
                sink.flush()
        except BaseException:
            for sink in self._holding:
                getattr(sink, "discard", lambda: None)()
            raise
        # with direct sinks a state at a time (one that fails stops there), else at once
        for part in [segment.part(j, j + 1) for j in range(len(segment))] if self._direct else [segment]:
            self._give(self._direct, part)
            self.recorder.record_segment(part)
            if commit is not None:
                commit(part)

    @staticmethod
    def _give(sinks: list, segment: Segment) -> None:
        for sink in sinks:
            if hasattr(sink, "record_segment"):
                sink.record_segment(segment)
                continue
            states = segment.states if hasattr(sink, "record_state") else None  # e.g. the joints' reactions
            for j in range(len(segment)):
                sink.record(*segment.record_args(j))
                if states is not None:
                    sink.record_state(states[j])


def _static(setup: Setup, solution: Solution, feed: _Feed, progress: bool) -> None:
    from ..solver.continuation import PathState, arc_length, load_stability
    from ..solver.static import solve_static

    sc, problem = setup.scenario, setup.problem
    if sc.path_following == "arc-length":
        states = arc_length(problem, steps=sc.steps)
    elif problem.quadratic.count:  # rigid bodies: load steps as path states, their stability not computed
        loaded = solve_static(problem, steps=sc.steps)
        states = (PathState(s.factor, s.q, s.iterations, s.residual, 0.0, 0, "regular") for s in loaded)
    else:
        states = load_stability(problem, solve_static(problem, steps=sc.steps))
    q, factor, row = problem.q0, 0.0, 0
    watch = _BendWatch(problem, solution, "load factor")
    with critical():
        feed(0, 0.0, q)
    negative = [0]  # the stress-free reference of a supported structure
    points: dict[str, list[tuple[int, float]]] = {kind: [] for kind in V.CRITICAL_KINDS}
    try:
        for state in states:
            with critical():  # a state is recorded whole: arrays, files and counts agree
                row += 1
                q, factor = state.q, state.factor
                feed(row, factor, q)
                watch(factor, q)
                negative.append(state.negative)
                if state.kind in points:
                    points[state.kind].append((row, factor))
                else:
                    solution.steps += 1
                solution.newton_iterations += state.iterations
            if progress:
                note = f" {state.kind} point," if state.kind != "regular" else ""
                print(
                    f"load {factor:9.5f}:{note} {state.iterations} Newton iterations,"
                    f" residual {state.residual:.2e}, unstable directions {state.negative}",
                    file=sys.stderr,
                )
        if factor != 1.0:
            solution.message = (
                f"stopped after {solution.steps} continuation steps at load factor {factor:.6g},"
                " before the full load (raise analysis.steps)"
            )
    finally:
        solution.q = q
        solution.final_energies = problem.energies(q)
        solution.stability = np.array(negative if not problem.quadratic.count else [], dtype=int)
        solution.limit_points = _critical_points(problem, points["limit"], feed.recorder)
        solution.bifurcation_points = _critical_points(problem, points["bifurcation"], feed.recorder)


class _BendWatch:
    """Warns once, at the first state it is shown (every output step) where an element is
    bent near its kinematic limit: its director, linear between the element's ends,
    shrinks mid-element below :data:`~bezbeam.solver.mesh.DIRECTOR_SHRINK_LIMIT` of
    their length (the end directors bent apart by more than about 2.6 rad). The element
    cannot follow the motion there; results from that state on are not resolved by the
    mesh, whether or not the solver goes on."""

    def __init__(self, problem: Problem, solution: Solution, variable: str, unit: str = "") -> None:
        self.mesh = problem.mesh if problem.mesh.n_elements else None
        self.solution, self.variable, self.unit = solution, variable, unit

    def candidates(self, qs: np.ndarray, rows: list[int]) -> list[int]:
        """The ``rows`` (of the states ``qs``) to ask :meth:`__call__` of: the others' shrink
        of many states at once is above the limit by far more than round-off (the same decision)."""
        if self.mesh is None or not len(rows):
            return []
        from ..solver.mesh import DIRECTOR_SHRINK_LIMIT

        near = (self.mesh.director_shrink(qs) < DIRECTOR_SHRINK_LIMIT * (1.0 + 1e-6)).any(axis=1)
        return [rows[i] for i in np.flatnonzero(near).tolist()]

    def __call__(self, when: float, q: np.ndarray) -> None:
        if self.mesh is None:
            return
        from ..solver.mesh import DIRECTOR_SHRINK_LIMIT

        shrink = self.mesh.director_shrink(q)
        k = int(np.argmin(shrink))
        if shrink[k] < DIRECTOR_SHRINK_LIMIT:
            bend = 2.0 * np.arccos(min(float(shrink[k]), 1.0))
            self.solution.warnings.append(
                f"from {self.variable} = {when:.6g}{self.unit} element {k} of {len(shrink)} is bent near its"
                f" kinematic limit (its director shrinks to {shrink[k]:.2g} of its length mid-element,"
                f" a bend of about {bend:.2f} rad): the mesh does not resolve the results from there;"
                " use more elements"
            )
            self.mesh = None  # once


def _critical_points(
    problem: Problem, points: list[tuple[int, float]], recorder: _Recorder
) -> CriticalPoints:
    """The recorded rows of critical points as arrays (positions from the recorder)."""
    rows = np.array([r for r, _ in points], dtype=int)
    names = [s.name for s in problem.sensors]
    reference = problem.positions(problem.q0, problem.sensors)
    table = recorder.positions()
    displacements = {
        name: np.array([table[r][i] - reference[i] for r in rows]).reshape(len(rows), 2)
        for i, name in enumerate(names)
    }
    return CriticalPoints(rows, np.array([f for _, f in points]), displacements)


def _dynamic(setup: Setup, solution: Solution, feed: _Feed, progress: bool) -> None:
    from ..solver.dynamics import StateBlock, generalized_alpha_blocks, solve_ivp_states

    sc, problem, stepper = setup.scenario, setup.problem, setup.stepper
    q0 = None
    if sc.initial.static:  # the equilibrium under the loads (and the drives) at t = 0
        from ..solver.static import solve_static

        *_, equilibrium = solve_static(problem, steps=sc.steps, t=0.0)
        q0 = equilibrium.q
    if sc.integrator == "generalized-alpha":
        assert stepper is not None
        pipelined = stepper.name == "compiled" and ahead_enabled()  # its blocks one ahead (.ahead)
        args = (problem, sc.t_end, sc.dt, sc.rho_inf)
        make: Any = partial(generalized_alpha_blocks, *args, q0=q0, v0=setup.v0, engine=stepper)
    else:
        method = {"radau": "Radau", "bdf": "BDF"}[sc.integrator]
        states = solve_ivp_states(problem, sc.t_end, sc.dt, method, q0=q0, v0=setup.v0)
        pipelined, make = False, lambda stop: (StateBlock([state]) for state in states)
    strain, strains = (None, None) if stepper is None else (stepper.strain_energy, stepper.strain_energies)
    bar = Progress(sc.t_end, not progress, compiles=True)  # says when numba compiles
    watch = _BendWatch(problem, solution, "t", " s")
    energies = problem.energies(problem.q0, strain=strain)
    last = None
    flagged: set[int] = set()  # the steps the bend watch looks at exactly (_BendWatch.candidates)

    def commit(part: Segment) -> None:  # a segment recorded: the counts follow
        nonlocal last
        assert part.v is not None
        for j in [j for j, step in enumerate(part.step) if step in flagged] if flagged else ():
            watch(part.t[j], part.q[j])
        solution.constraint_drift = max(solution.constraint_drift or 0.0, *map(float, part.drift))
        solution.newton_iterations += sum(part.iterations)
        last, solution.steps = (part.q[-1], part.v[-1]), part.step[-1]

    try:
        with ahead(make, pipelined) as blocks:
            for block in blocks:
                with critical():  # a block is recorded whole: arrays, files and counts agree
                    # the energies of the states that show them, at once (the same dict is
                    # handed on to the states between: see _Recorder)
                    due = [j for j, step in enumerate(block.step) if sc.energies or step % sc.every == 0]
                    if len(due) == len(block):
                        computed = problem.energies_of(block.q, block.v, strains)
                    elif due:
                        computed = problem.energies_of(block.q[due], block.v[due], strains)
                    else:
                        computed = []
                    shown, k = [], 0
                    for j in range(len(block)):
                        if k < len(due) and due[k] == j:
                            energies, k = computed[k], k + 1
                        shown.append(energies)
                    shows = [j for j, step in enumerate(block.step) if step % sc.every == 0]
                    flagged = {block.step[j] for j in watch.candidates(block.q[shows], shows)}
                    feed.block(block, shown, sc.every, commit)
                bar.update(block.t[-1], f"t = {block.t[-1]:.4g} s")
        assert last is not None  # (the worker has ended: the engine's arrays are free)
        energies = problem.energies(*last, strain)
    finally:
        bar.close()
        solution.final_energies = energies
        if last is not None:
            solution.q, solution.v = last


def _modes(setup: Setup, solution: Solution) -> None:
    from ..solver.modes import solve_modes

    modes = solve_modes(setup.problem, count=setup.scenario.count)
    solution.frequencies_hz = modes.frequency_hz
    solution.mode_shapes = modes.shapes.T


def _buckling(setup: Setup, solution: Solution) -> None:
    from ..solver.stability import solve_buckling

    buckling = solve_buckling(setup.problem, count=setup.scenario.count)
    solution.buckling_factors = buckling.load_factor
    solution.buckling_shapes = buckling.shapes.T


def simulate(scenario: Scenario, *, keep_states: bool = False, progress: bool = False) -> Solution:
    """Solve ``scenario`` and return its :class:`Solution`; writes nothing.

    Raises ``InputError`` for a scenario the solver cannot take; a solver failure or
    Ctrl-C comes back as ``Solution.status`` with the converged states recorded.
    ``keep_states`` keeps ``(t, q, v)`` of every state; ``progress`` prints a progress
    bar (or the load steps) on stderr.
    """
    return solve(prepare(scenario), keep_states=keep_states, progress=progress)


__all__ = ["ENERGY_NAMES", "CriticalPoints", "Setup", "Sink", "Solution", "prepare", "simulate", "solve"]
