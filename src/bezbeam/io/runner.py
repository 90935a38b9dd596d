"""Run a scenario into an output folder: the main job behind ``bezbeam run``."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import InputError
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


def execute(scenario: Scenario, out: str | Path, quiet: bool = True) -> Result:
    """Build the problem, solve, and write ``sensors.csv`` / ``modes.csv`` and ``summary.json``.

    Input errors are raised before anything is written.
    """
    from ..solver.problem import SolverError

    out = Path(out)
    problem = scenario.problem()  # raises InputError before the folder exists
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
            _static(scenario, problem, out, summary, quiet)
        elif scenario.analysis == "modes":
            _modes(scenario, problem, out, summary)
        else:
            raise InputError(str(scenario.path), "analysis.type", "dynamic analysis is not available yet")
    except SolverError as exc:
        status, message = "failed", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user"
    summary["wall_time_s"] = time.perf_counter() - started
    summary["status"], summary["message"] = status, message
    write_json(out / "summary.json", summary)
    if status != "ok":
        print(f"bezbeam: {status}: {message}", file=sys.stderr)
    return Result(status, message, out, summary)


def _static(scenario: Scenario, problem, out: Path, summary: dict, quiet: bool) -> None:
    from ..solver.static import solve_static

    sensors = problem.sensors
    reference = problem.positions(problem.q0, sensors)
    with SensorLog(out / "sensors.csv", [s.name for s in sensors]) as log:
        log.write(0.0, reference, reference)
        q = problem.q0
        try:
            for state in solve_static(problem, steps=scenario.steps):
                q = state.q
                log.write(state.factor, problem.positions(q, sensors), reference)
                summary["steps"] += 1
                summary["newton_iterations"] += state.iterations
                if not quiet:
                    print(f"load {state.factor:6.3f}: {state.iterations} Newton iterations,"
                          f" residual {state.residual:.2e}", file=sys.stderr)
        finally:
            summary["energies"] = problem.energies(q)


def _modes(scenario: Scenario, problem, out: Path, summary: dict) -> None:
    from ..solver.modes import solve_modes

    modes = solve_modes(problem, count=scenario.count)
    write_modes(out / "modes.csv", modes.frequency_hz)
    summary["frequencies_hz"] = [float(f) for f in modes.frequency_hz]
