"""Run a scenario into an output folder: :func:`simulate` plus the writers (``bezbeam run``).

Files of a run: ``sensors.csv`` (or ``modes.csv``, ``buckling.csv``; with body joints
``reactions.csv``), ``summary.json``,
``sensors.png`` (static runs also ``load_path.png``), the VTK series ``beam.pvd`` /
``control.pvd`` (and XDMF; buckling runs ``buckling.pvd``), and with rendering the
frames and ``animation.mp4``. The writers are sinks of the shared solve loop
(:func:`bezbeam.study.simulate.solve`), so they stream as the solver runs.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import vocabulary as V
from ..errors import InputError, OutputError
from ..io.files import FolderLock, writing
from ..io.results import SensorLog, write_buckling, write_json, write_modes
from ..io.scenario import Scenario
from ..solver.problem import Problem
from .interrupts import critical, decided, interrupts, mark_finished
from .simulate import ENERGY_NAMES, Segment, Setup, Solution, angle_tracker, prepare, shapes_of, solve

if TYPE_CHECKING:
    from .mechanism import AngleTracker


@dataclass
class Result:
    """What a run produced: status ``ok|failed|interrupted``, the summary written and
    the :class:`~bezbeam.study.simulate.Solution` (arrays)."""

    status: str
    message: str
    output: Path
    summary: dict[str, Any] = field(default_factory=dict)
    solution: Solution | None = None

    @property
    def exit_status(self) -> int:
        return V.STATUS_EXIT[self.status]


class _SensorRows:
    """The ``sensors.csv`` sink (with the bodies' positions and unwrapped angles, and the
    energies when asked): its rows are held until the solve loop calls :meth:`flush`
    (written in one call) or :meth:`discard`."""

    def __init__(self, log: SensorLog, reference: np.ndarray, tracker: AngleTracker | None = None) -> None:
        self.log, self.reference, self.tracker = log, reference, tracker
        self._formatted: Segment | None = None  # the block whose rows _rows holds
        self._rows: list[str] = []

    def record(self, step, t, q, v, positions, energies) -> None:
        extra = energies if self.log.extra else None
        if self.tracker is not None:
            extra = {**(extra or {}), **self.tracker.columns(q)}
        self.log.add(t, positions, self.reference, extra)

    def record_segment(self, segment: Segment) -> None:
        """:meth:`record` of the segment's states: the rows of its whole block are
        formatted at once (:meth:`~bezbeam.io.results.SensorLog.format_rows`, the same
        text), the segment's held."""
        whole = segment.whole or segment
        if whole is not self._formatted:
            self._rows, self._formatted = self._format(whole), whole
        self.log.hold(self._rows[segment.start : segment.start + len(segment)])

    def _format(self, whole: Segment) -> list[str]:
        names = self.log.extra
        rows: list = whole.energies if names else [None] * len(whole)
        if self.tracker is not None:  # each state once, in order (the angles unwrap)
            rows = [
                {**(e or {}), **self.tracker.columns(whole.record_args(j)[2])} for j, e in enumerate(rows)
            ]
        extra = {k: [(row or {})[k] for row in rows] for k in names} if names else None
        return self.log.format_rows(whole.t, whole.positions, self.reference, extra)

    def flush(self) -> None:
        self.log.flush()

    def discard(self) -> None:
        self.log.discard()


class _ReactionRows:
    """``reactions.csv`` of a dynamic run with body joints: ``t`` and, per joint,
    ``<name>_Fx``, ``<name>_Fy`` (the force side B receives from side A, N) and, for the
    joints that carry one, ``<name>_M`` (the moment about B's point, N m), from the
    state's accelerations and multipliers
    (:func:`bezbeam.solver.reactions.joint_reactions`)."""

    def __init__(self, problem: Problem, path: Path) -> None:
        self.problem, self.path = problem, path
        self.file: Any = None
        self.columns: list[tuple[str, int]] = []

    def record(
        self,
        step: int,
        t: float,
        q: np.ndarray,
        v: np.ndarray | None,
        positions: np.ndarray,
        energies: dict[str, float] | None,
    ) -> None:
        pass  # a row needs the state's accelerations: record_state

    def record_state(self, state: Any) -> None:
        from ..io.files import AppendFile
        from ..solver.reactions import joint_reactions

        forces = joint_reactions(self.problem, state.q, state.v, state.qdd, state.multipliers, state.t)
        if self.file is None:
            self.columns = [(name, len(f)) for name, f in forces.items()]
            names = [f"{n}_{c}" for n, k in self.columns for c in ("Fx", "Fy", "M")[:k]]
            self.file = AppendFile(self.path)
            self.file.write(",".join(["t", *names]) + "\r\n")
        values = [repr(float(state.t))]
        values += [repr(float(x)) for name, k in self.columns for x in forces[name][:k]]
        self.file.write(",".join(values) + "\r\n")

    def close(self) -> None:
        if self.file is not None:
            self.file.close()


class VtkSeries:
    """The ``beam`` and ``control`` VTK series of a run, fed with solver states.

    Writes every ``every``-th step, the first state and the last (at :meth:`close`);
    the beam body is sampled at ``samples`` stations per element. With ``by_step`` the
    series' time is the step number instead of the state's time (an arc-length path,
    whose load factor goes down and up again: ParaView orders a series by its time).
    """

    def __init__(
        self,
        problem,
        out: Path,
        every: int = V.EVERY,
        samples: int = V.SAMPLES,
        xdmf: bool = False,
        compression: str | None = "zlib",
        by_step: bool = False,
    ) -> None:
        from ..io.vtk import SeriesOutput
        from ..solver.fields import BodySampler, control_polygon

        sample_body = BodySampler(problem, samples)

        def sample(q: np.ndarray, v: np.ndarray | None):
            body = sample_body(q, v)
            nets, lines = control_polygon(problem, q)
            return (body.points, body.quads, body.point_data), (nets, lines)

        shapes = shapes_of(problem)
        self.output = SeriesOutput(
            out,
            sample,
            problem.mesh.nets(problem.q0).reshape(-1, 2),
            every,
            xdmf,
            compression,
            bodies=shapes.polygons if shapes is not None else None,
        )
        self.output.start(problem.q0)
        self.by_step = by_step

    def offer(self, step: int, t: float, q: np.ndarray, v: np.ndarray | None = None) -> bool:
        """Write the state if it is due (see :meth:`bezbeam.io.vtk.SeriesOutput.offer`)."""
        return self.output.offer(step, t, q, v)

    def record(self, step, t, q, v, positions, energies) -> None:
        with writing(self.output.out_dir):
            self.output.offer(step, float(step) if self.by_step else t, q, v)

    def close(self) -> None:
        self.output.close()

    def __enter__(self) -> VtkSeries:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_mode_series(
    problem: Problem, out: Path, shapes: np.ndarray, samples: int = V.SAMPLES, name: str = "buckling"
) -> None:
    """``OUT/<name>.pvd``: the beam body displaced by each mode shape (``(count, ndof)``,
    largest control-point displacement 1), drawn at ``BUCKLING_AMPLITUDE`` of the
    structure's size; the series' time is the mode number (from 1)."""
    from ..io.vtk import SeriesWriter
    from ..solver.fields import BodySampler

    writer = SeriesWriter(out, name)
    sample_body = BodySampler(problem, samples)
    amplitude = V.BUCKLING_AMPLITUDE * float(problem.mesh.lengths.sum())
    for mode, shape in enumerate(shapes, start=1):
        body = sample_body(problem.q0 + amplitude * shape)
        data = {k: v for k, v in body.point_data.items() if k != "velocity"}
        writer.write(mode, float(mode), body.points, [("quad", body.quads)], data)


OUTPUT_FILES = (
    "sensors.csv",
    "modes.csv",
    "buckling.csv",
    "summary.json",
    "sensors.png",
    "load_path.png",
    "animation.mp4",
    "animation.gif",
    *(f"{name}.{ext}" for name in ("beam", "control", "buckling") for ext in ("pvd", "xdmf", "h5")),
    "bodies.pvd",
    "reactions.csv",
)
"""The files a run writes into its folder (besides the series folders and frames/)."""
OUTPUT_FOLDERS = {
    "beam": "beam_*.vtu",
    "control": "control_*.vtu",
    "buckling": "buckling_*.vtu",
    "bodies": "bodies_*.vtu",
    "frames": "frame_*.png",
}
"""The folders of a run and the files it writes into them."""


def _prepare_folder(out: Path) -> None:
    """Create the output folder (an :class:`OutputError` if it cannot be)."""
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "", "output path exists and is not a folder")
    with writing(out):
        out.mkdir(parents=True, exist_ok=True)


def clean_outputs(out: Path) -> list[str]:
    """Remove an earlier run's outputs from ``out`` (the files of :data:`OUTPUT_FILES`,
    the files of :data:`OUTPUT_FOLDERS` in their folders, the folders if then empty, and
    temporary files left by a killed run); other files stay. Returns what was removed."""
    removed = []
    with writing(out):
        for name in OUTPUT_FILES:
            path = out / name
            if path.is_file() or path.is_symlink():
                path.unlink()
                removed.append(name)
        for old in out.glob(".*.tmp*"):
            if old.is_file():
                old.unlink()
        for folder, pattern in OUTPUT_FOLDERS.items():
            path = out / folder
            if not path.is_dir() or path.is_symlink():
                continue
            for old in [*path.glob(pattern), *path.glob(".*.tmp")]:
                old.unlink()
                removed.append(f"{folder}/{old.name}")
            if not any(path.iterdir()):
                path.rmdir()
    return removed


def run(
    scenario: Scenario,
    out: str | os.PathLike[str],
    quiet: bool = True,
    *,
    render: bool | None = None,
    samples: int = V.SAMPLES,
    xdmf: bool = False,
) -> Result:
    """Solve ``scenario`` and write its files into the folder ``out``.

    Static and dynamic runs write the VTK series ``beam.pvd`` / ``control.pvd``
    (unless ``scenario.vtk`` is false; ``samples`` stations per element, XDMF too with
    ``xdmf``) and, with ``render`` (``None``: ``scenario.render``), the frames and
    ``animation.mp4`` of :func:`bezbeam.viz.render.render_series` after the run.
    Input errors (and a missing OpenGL context when rendering) are raised before
    anything is written; a solver failure or Ctrl-C comes back as ``Result.status``.
    """
    out = Path(out)
    if not quiet:
        _announce(scenario)
    with interrupts():  # a signal before the folder exists: KeyboardInterrupt, nothing written
        mark_finished(False)  # a new run (after another one's, e.g. in compare)
        setup = prepare(scenario)  # raises InputError before the folder exists
        render = scenario.render if render is None else render
        render = render and scenario.analysis not in ("modes", "buckling")
        if render and not scenario.vtk:
            raise InputError(
                str(scenario.path), "output.render", "rendering needs the VTK series (output.vtk = true)"
            )
        if samples < 1:
            raise InputError(str(scenario.path), "samples", f"must be at least 1, got {samples}")
        if render:
            from ..viz.render import require_gl

            require_gl()  # fail before a long run, not after it
        lock = FolderLock(out)
        # From the folder's creation to the solve loop a signal is held: the loop raises
        # it first thing and reports it, so an interrupted run always has its summary.
        with critical(deliver=False):
            _prepare_folder(out)
            lock.acquire()
        try:
            solution = _solve_into(setup, out, quiet, samples, xdmf)
            try:
                _write_summary(out, solution)
                if solution.status != "write-failed":
                    _pictures(scenario, solution, out, quiet, render)
            except KeyboardInterrupt:  # while the pictures were made: the run is not ok
                decided()
                solution.status, solution.message = "interrupted", "interrupted while writing the pictures"
            except OutputError as exc:
                solution.status, solution.message = "write-failed", f"cannot write {exc}"
            if solution.status in ("interrupted", "write-failed"):
                _write_summary(out, solution, deliver=False)  # final: a signal now is dropped
            mark_finished()  # the files are final: a late signal changes nothing
        finally:
            with critical(deliver=False):
                lock.release()
    return Result(solution.status, solution.message, out, solution.summary(), solution)


def _announce(scenario: Scenario) -> None:
    """One line on stderr before long work: the estimate of :mod:`bezbeam.study.estimate`."""
    from .estimate import announcement

    line = announcement(scenario)
    if line is not None:
        import sys

        print(line, file=sys.stderr, flush=True)


def _write_summary(out: Path, solution: Solution, deliver: bool = True) -> None:
    """``summary.json``, written whole (an interrupt waits for it, and is raised after it
    if ``deliver``); with a full disk the run's status says so and the summary is what
    could be written."""
    try:
        with critical(deliver):
            write_json(out / "summary.json", solution.summary())
    except OutputError as exc:
        if solution.status != "write-failed":
            solution.status, solution.message = "write-failed", f"cannot write {exc}"


def _pictures(scenario: Scenario, solution: Solution, out: Path, quiet: bool, render: bool) -> None:
    """``sensors.png`` (static: ``load_path.png``; unless ``output.plot`` is false) and,
    with ``render``, the frames."""
    with writing(out):
        if len(solution.t) and scenario.plot:
            _plots(scenario, solution, out)
        if render and solution.status != "interrupted" and (out / "beam.pvd").exists():
            from ..viz.render import render_series

            label = "load factor {:.3f}" if scenario.analysis == "static" else "t = {:.3f} s"
            if scenario.analysis == "static" and scenario.path_following == "arc-length":
                label = "path step {:.0f}"
            render_series(out / "beam.pvd", out, progress=not quiet, label=label)


def _solve_into(setup: Setup, out: Path, quiet: bool, samples: int, xdmf: bool) -> Solution:
    """The solve loop with the run's file sinks; a signal while the files are opened is
    held, and raised (and reported) by the loop."""
    with critical(deliver=False):
        clean_outputs(out)
        sinks, closing = _open_sinks(setup, out, samples, xdmf)
    solution = solve(setup, sinks, progress=not quiet)
    if setup.scenario.analysis in ("modes", "buckling"):
        _write_modes(setup, out, solution, samples)
    for sink in reversed(closing):  # the VTK series writes its last state here
        try:
            with critical(), writing(out):
                sink.close()
        except KeyboardInterrupt:
            decided()
            solution.status, solution.message = "interrupted", "interrupted by the user"
        except OutputError as exc:
            solution.status, solution.message = "write-failed", f"cannot write {exc}"
    return solution


def _write_modes(setup: Setup, out: Path, solution: Solution, samples: int) -> None:
    """``modes.csv`` or ``buckling.csv`` (and ``buckling.pvd``), written whole."""
    try:
        with critical():
            if solution.frequencies_hz is not None:
                write_modes(out / "modes.csv", solution.frequencies_hz)
            if solution.buckling_factors is not None and solution.buckling_shapes is not None:
                write_buckling(out / "buckling.csv", solution.buckling_factors)
                if setup.scenario.vtk:
                    write_mode_series(setup.problem, out, solution.buckling_shapes, samples)
    except KeyboardInterrupt:
        decided()
        solution.status, solution.message = "interrupted", "interrupted by the user"


def _open_sinks(setup: Setup, out: Path, samples: int, xdmf: bool) -> tuple[list, list]:
    """The file sinks of a static or dynamic run (``sensors.csv``, the VTK series) and
    the ones to close at the end."""
    sc, problem = setup.scenario, setup.problem
    if sc.analysis in ("modes", "buckling"):
        return [], []
    reference = problem.positions(problem.q0, problem.sensors)
    extra = ENERGY_NAMES if sc.energies and sc.analysis == "dynamic" else ()
    shapes = shapes_of(problem)
    tracker = angle_tracker(shapes)
    if shapes is not None:
        from .mechanism import body_columns

        extra = (*body_columns(shapes.names), *extra)
    closing: list = []
    try:
        log = SensorLog(out / "sensors.csv", [s.name for s in problem.sensors], extra)
        closing.append(log)
        sinks: list = [_SensorRows(log, reference, tracker)]
        if sc.analysis == "dynamic" and problem.body_joints:
            reactions = _ReactionRows(problem, out / "reactions.csv")
            closing.append(reactions)
            sinks.append(reactions)
        if sc.vtk:
            by_step = sc.analysis == "static" and sc.path_following == "arc-length"
            with writing(out):
                vtk = VtkSeries(problem, out, sc.every, samples, xdmf, by_step=by_step)
            closing.append(vtk)
            sinks.append(vtk)
    except OutputError:
        for sink in closing:
            sink.close()
        raise
    return sinks, closing


def _columns(solution: Solution) -> dict[str, np.ndarray]:
    """The columns of ``sensors.csv`` (for the plot), from the solution's arrays."""
    columns = {"t": solution.t}
    for name, p in solution.sensors.items():
        d = solution.displacements(name)
        columns |= {f"{name}_x": p[:, 0], f"{name}_y": p[:, 1], f"{name}_ux": d[:, 0], f"{name}_uy": d[:, 1]}
    if solution.scenario.energies and len(solution.energy_t) == len(solution.t):
        columns |= solution.energies
    return columns


def _plots(scenario: Scenario, solution: Solution, out: Path) -> None:
    """The run's pictures (:mod:`bezbeam.viz.chart`, aggdraw), with Ctrl-C held until
    they are written: a signal inside the import of an image library's C extensions
    would leave it half-initialised (an ImportError, a crash at exit) instead of a
    clean interrupt."""
    with critical():
        from ..viz.plots import plot_sensors

        plot_sensors(
            _columns(solution),
            out / "sensors.png",
            static=scenario.analysis == "static",
            title=scenario.title,
        )
        if scenario.analysis == "static" and solution.sensors:
            from ..viz.plots import plot_load_path

            plot_load_path(
                solution.t,
                {name: solution.displacements(name) for name in solution.sensors},
                out / "load_path.png",
                stability=solution.stability,
                limit_rows=solution.limit_points.row,
                bifurcation_rows=solution.bifurcation_points.row,
                title=scenario.title,
            )
