"""Run a scenario into an output folder: the main job behind ``bezbeam run``."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError
from .progress import Progress
from .results import SensorLog, write_json, write_modes
from .scenario import Scenario

EXIT_OK, EXIT_INPUT, EXIT_SOLVER, EXIT_INTERRUPTED = 0, 2, 3, 130


@dataclass
class Result:
    """What a run produced: status ``ok|failed|interrupted`` and the summary written."""

    status: str
    message: str
    output: Path
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def exit_status(self) -> int:
        return {"ok": EXIT_OK, "failed": EXIT_SOLVER, "interrupted": EXIT_INTERRUPTED}[self.status]


def _prepare(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "", "output path exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)


def execute(
    scenario: Scenario,
    out: str | Path,
    quiet: bool = True,
    *,
    render: bool | None = None,
    samples: int = 8,
    xdmf: bool = False,
) -> Result:
    """Build the problem, solve, and write ``sensors.csv`` / ``modes.csv`` and ``summary.json``.

    Static and dynamic runs also write the VTK series ``beam.pvd`` / ``control.pvd``
    (unless ``scenario.vtk`` is false; ``samples`` stations per element, XDMF too with
    ``xdmf``) and, with ``render`` (``None``: ``scenario.render``), the frames and
    ``animation.mp4`` of :func:`bezbeam.io.render.render_series` after the run.
    Input errors (and a missing OpenGL context when rendering) are raised before
    anything is written.
    """
    from ..solver.problem import SolverError

    out = Path(out)
    problem = scenario.problem()  # raises InputError before the folder exists
    render = scenario.render if render is None else render
    render = render and scenario.analysis != "modes"
    if render and not scenario.vtk:
        raise InputError(
            str(scenario.path), "output.render", "rendering needs the VTK series (output.vtk = true)"
        )
    if samples < 1:
        raise InputError(str(scenario.path), "samples", f"must be at least 1, got {samples}")
    engine: tuple[str, str | None] = ("numpy", None)
    if scenario.analysis == "dynamic" and scenario.integrator == "generalized-alpha":
        from ..solver.dynamics import select_engine

        try:
            engine = select_engine(problem, scenario.engine)
        except ValueError as exc:
            raise InputError(str(scenario.path), "analysis.engine", str(exc)) from None
    if render:
        from .render import require_gl

        require_gl()  # fail before a long run, not after it
    output = {"samples": samples, "xdmf": xdmf} if scenario.vtk else None
    _prepare(out)
    summary: dict[str, Any] = {
        "title": scenario.title,
        "analysis": scenario.analysis,
        "element": scenario.element,
        "elements": problem.mesh.n_elements,
        "continuity": scenario.continuity,
        "model": scenario.elastic,
        "dofs": problem.ndof,
        "free_dofs": problem.elimination.n_free,
        "steps": 0,
        "newton_iterations": 0,
    }
    started = time.perf_counter()
    status, message = "ok", ""
    try:
        if scenario.analysis == "static":
            _static(scenario, problem, out, summary, quiet, output)
        elif scenario.analysis == "modes":
            _modes(scenario, problem, out, summary)
        else:
            _dynamic(scenario, problem, out, summary, quiet, output, engine)
    except SolverError as exc:
        status, message = "failed", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    summary["wall_time_s"] = time.perf_counter() - started
    summary["status"], summary["message"] = status, message
    write_json(out / "summary.json", summary)
    if (out / "sensors.csv").exists():
        from .plots import plot_sensors
        from .results import read_sensors

        plot_sensors(
            read_sensors(out / "sensors.csv"),
            out / "sensors.png",
            static=scenario.analysis == "static",
            title=scenario.title,
        )
    if status != "ok":
        print(f"bezbeam: {status}: {message}", file=sys.stderr)
    if render and status != "interrupted" and (out / "beam.pvd").exists():
        from .render import render_series

        label = "load factor {:.3f}" if scenario.analysis == "static" else "t = {:.3f} s"
        render_series(out / "beam.pvd", out, progress=not quiet, label=label)
    return Result(status, message, out, summary)


def _vtk_output(scenario: Scenario, problem, out: Path, output: dict | None):
    """The VTK series writer of a run (a do-nothing context when VTK is off)."""
    from contextlib import nullcontext

    from .vtk import RunOutput

    if output is None:
        return nullcontext(None)
    return RunOutput(problem, out, every=scenario.every, samples=output["samples"], xdmf=output["xdmf"])


def _static(
    scenario: Scenario, problem, out: Path, summary: dict, quiet: bool, output: dict | None = None
) -> None:
    from ..solver.static import solve_static

    sensors = problem.sensors
    reference = problem.positions(problem.q0, sensors)
    with (
        SensorLog(out / "sensors.csv", [s.name for s in sensors]) as log,
        _vtk_output(scenario, problem, out, output) as vtk,
    ):
        log.write(0.0, reference, reference)
        q = problem.q0
        if vtk:
            vtk.offer(0, 0.0, q)
        try:
            for step, state in enumerate(solve_static(problem, steps=scenario.steps), start=1):
                q = state.q
                log.write(state.factor, problem.positions(q, sensors), reference)
                if vtk:
                    vtk.offer(step, state.factor, q)
                summary["steps"] += 1
                summary["newton_iterations"] += state.iterations
                if not quiet:
                    print(
                        f"load {state.factor:6.3f}: {state.iterations} Newton iterations,"
                        f" residual {state.residual:.2e}",
                        file=sys.stderr,
                    )
        finally:
            summary["energies"] = problem.energies(q)


ENERGY_COLUMNS = ("kinetic", "gravitational", "strain", "total")


def _dynamic(
    scenario: Scenario,
    problem,
    out: Path,
    summary: dict,
    quiet: bool,
    output: dict | None = None,
    engine: tuple[str, str | None] = ("numpy", None),
) -> None:
    from ..solver.dynamics import generalized_alpha, solve_ivp_states

    if scenario.integrator == "generalized-alpha":
        summary["engine"] = engine[0]
        if engine[1]:
            summary["engine_note"] = engine[1]
        states = generalized_alpha(problem, scenario.t_end, scenario.dt, scenario.rho_inf, engine=engine[0])
    else:
        method = {"radau": "Radau", "bdf": "BDF"}[scenario.integrator]
        states = solve_ivp_states(problem, scenario.t_end, scenario.dt, method)
    strain = None
    if engine[0] == "compiled":
        from ..solver.compiled import compiled_model

        strain = compiled_model(problem).energy
    sensors = problem.sensors
    reference = problem.positions(problem.q0, sensors)
    extra = ENERGY_COLUMNS if scenario.energies else ()
    progress = Progress(scenario.t_end, quiet)
    energies = problem.energies(problem.q0, strain=strain)
    initial_energy = None
    try:
        with (
            SensorLog(out / "sensors.csv", [s.name for s in sensors], extra) as log,
            _vtk_output(scenario, problem, out, output) as vtk,
        ):
            for state in states:
                if scenario.energies or state.step % scenario.every == 0:
                    energies = problem.energies(state.q, state.v, strain)
                    initial_energy = energies if initial_energy is None else initial_energy
                log.write(state.t, problem.positions(state.q, sensors), reference, energies)
                if vtk:
                    vtk.offer(state.step, state.t, state.q, state.v)
                summary["steps"] = state.step
                summary["newton_iterations"] += state.iterations
                summary["t"] = state.t
                progress.update(state.t, f"t = {state.t:.4g} s")
                last = state
            energies = problem.energies(last.q, last.v, strain)
    finally:
        progress.close()
        summary["energies"] = energies
        if initial_energy is not None:
            summary["energies_initial"] = initial_energy


def _modes(scenario: Scenario, problem, out: Path, summary: dict) -> None:
    from ..solver.modes import solve_modes

    modes = solve_modes(problem, count=scenario.count)
    write_modes(out / "modes.csv", modes.frequency_hz)
    summary["frequencies_hz"] = [float(f) for f in modes.frequency_hz]
