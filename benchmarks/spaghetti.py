"""The flying spaghetti of Simo & Vu-Quoc (1986): bezbeam against Exudyn, side by side.

    .venv/bin/python benchmarks/spaghetti.py [--elements 8 16 32 64] [--dts 0.04 0.02 0.01 0.005]
                                             [--t-end 10] [--element bezier]
    .venv/bin/python benchmarks/spaghetti.py --per-step [--elements 8 16 32 64 128 256]
                                             [--dt 0.01] [--t-end 10] [--repeat 3]
                                             [--engine auto]

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 1.

The benchmark (samples/spaghetti.toml; Simo & Vu-Quoc, On the dynamics of flexible beams
under large overall motions - the plane case, J. Appl. Mech. 53, 1986): a free beam of
length 10 m, straight from its lower end (6, 0) to (0, 8) m, with the section resultants
EA = kGA = 1e4 N, EI = 500 N m^2, rhoA = 1 kg/m, rhoI = 10 kg m. At the lower end a dead
horizontal force F = (8, 0) N and a torque T = -80 N m (clockwise) act for 0 <= t <= 2.5 s
and are then removed; the beam flies off, tumbling. (This constant-then-zero history is
the one of the reproductions of the plane example: AeroBeams' flyingSpaghetti2D and
flyingFlexibleBeam2D, GXBeam's issue #75, and others. The hat function, peak at 2.5 s and
zero at 5 s, belongs to the three-dimensional flying spaghetti of Simo & Vu-Quoc 1988.)

Both codes: generalized-alpha with rho_inf = 0.8 and the fixed step dt, N equal elements.

- bezbeam: the structural shear beam (samples/spaghetti.toml with ``elements``, ``dt``,
  ``t_end`` overridden), the Bézier element by default, on the compiled engine (``auto``;
  ``--engine numpy`` for the other). Newton tolerance 1e-10 of the beam length on the control nets (the default). The
  cross-section penalty is scaled with the rotary inertia (200 EA here; docs/theory.md);
  with ``k = EA`` the director breathes at 6 Hz and the two codes stay 5e-2 m apart.
- Exudyn: ObjectBeamGeometricallyExact2D (Simo & Vu-Quoc's beam, linear elements,
  NodeRigidBody2D) with the same resultants (massPerLength, crossSectionInertia,
  axialStiffness, shearStiffness, bendingStiffness); the force through MarkerNodePosition
  + LoadForceVector and the torque through MarkerNodeRigid + LoadTorqueVector at the first
  node, both switched by a Python load user function ``1 if t <= 2.5 else 0``; Newton
  absoluteTolerance 1e-5 and the default relative one (Exudyn's default absolute 1e-10
  can stall on stiff beams; on this one, N = 16, it converges too and moves the ends by
  less than 1e-6 m, checked once).

Printed: the positions of both ends over time from both codes at the finest N and dt;
convergence in N (at ``--dt``) and in dt (at the finest N): for each code the largest
distance of either end from its position with the next finer setting over all output
times (every 0.2 s), the observed order, and the largest distance between the two codes at
that setting; the wall time of each run.

``--per-step``: the time per step of each code at each N (dt = ``--dt``, the whole run of
``t_end``): the CPU time of the process in the time loop (bezbeam's ``generalized_alpha``
from the initial acceleration to the last step, the engine built before with the problem,
after a short warm-up run that loads numba's cache; Exudyn's ``SolveDynamic``, its system
assembled before)
over the number of steps, the median of ``--repeat`` runs of each code, run alternately;
CPU time rather than wall time, so that other processes on a shared machine count less
(both codes step on one thread).
Also printed: the Newton iterations per step, and the ratio bezbeam / Exudyn.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "spaghetti.toml"
START, END = np.array([6.0, 0.0]), np.array([0.0, 8.0])
EA, KGA, EI, RHO_A, RHO_I = 1.0e4, 1.0e4, 500.0, 1.0, 10.0
FORCE, TORQUE, T_OFF = (8.0, 0.0), -80.0, 2.5
RHO_INF = 0.8
OUTPUT = 0.2  # s between compared positions
NOT_INSTALLED = "exudyn is not installed: pip install -e '.[bench]'"


def exudyn():
    """The exudyn module (the fast build unless the caller chose)."""
    if "exudyn" not in sys.modules and not hasattr(sys, "exudynFast") and "EXUDYN_MODULE" not in os.environ:
        sys.exudynFast = True
    try:
        import exudyn as exu
    except ImportError as error:
        raise RuntimeError(NOT_INSTALLED) from error
    return exu


def output_times(t_end: float) -> np.ndarray:
    return np.round(np.arange(0.0, t_end + 0.5 * OUTPUT, OUTPUT), 9)


def _every(dt: float) -> int:
    every = round(OUTPUT / dt)
    if every < 1 or abs(every * dt - OUTPUT) > 1e-9:
        raise ValueError(f"dt = {dt} must divide the output interval {OUTPUT} s")
    return every


def bezbeam_run(
    elements: int, dt: float, t_end: float, element: str = "bezier", engine: str = "auto"
) -> dict:
    """bezbeam: ``{"t", "start" (n, 2), "end" (n, 2), "wall_s", "iterations", "steps"}``."""
    from bezbeam.io.scenario import read_scenario
    from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
    from bezbeam.study.build import build_problem

    scenario = read_scenario(SAMPLE).with_overrides(element=element, elements=elements, dt=dt, t_end=t_end)
    problem = build_problem(scenario)
    # the engine is built with the problem, as bezbeam's runs build it (study.simulate.prepare)
    # and as Exudyn's Assemble builds its system, before the clock starts
    stepper = make_engine(problem, engine, AlphaParameters.from_rho(RHO_INF))
    every = _every(dt)
    times, positions, iterations = [], [], 0
    start, cpu = time.perf_counter(), time.process_time()
    for state in generalized_alpha(problem, t_end, dt, rho_inf=RHO_INF, engine=stepper):
        iterations += state.iterations
        if state.step % every == 0:
            times.append(state.t)
            positions.append(problem.positions(state.q, problem.sensors))
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    p = np.array(positions)
    return {
        "t": np.array(times),
        "start": p[:, 0],
        "end": p[:, 1],
        "wall_s": wall,
        "cpu_s": cpu,
        "iterations": iterations,
    }


def exudyn_run(elements: int, dt: float, t_end: float, absolute_tolerance: float = 1e-5) -> dict:
    """Exudyn's ObjectBeamGeometricallyExact2D: the same dict as :func:`bezbeam_run`."""
    exu = exudyn()
    from exudyn import itemInterface as items

    system = exu.SystemContainer()
    mbs = system.AddSystem()
    axis = END - START
    length, angle = float(np.linalg.norm(axis)), float(np.arctan2(axis[1], axis[0]))
    nodes = [
        mbs.AddNode(items.NodeRigidBody2D(referenceCoordinates=[*(START + axis * i / elements), angle]))
        for i in range(elements + 1)
    ]
    for i in range(elements):
        mbs.AddObject(
            items.ObjectBeamGeometricallyExact2D(
                nodeNumbers=[nodes[i], nodes[i + 1]],
                length=length / elements,
                massPerLength=RHO_A,
                crossSectionInertia=RHO_I,
                bendingStiffness=EI,
                axialStiffness=EA,
                shearStiffness=KGA,
            )
        )

    def switched(mbs, t, load):
        return [x if t <= T_OFF + 1e-9 else 0.0 for x in load]

    position = mbs.AddMarker(items.MarkerNodePosition(nodeNumber=nodes[0]))
    rigid = mbs.AddMarker(items.MarkerNodeRigid(nodeNumber=nodes[0]))
    mbs.AddLoad(
        items.LoadForceVector(
            markerNumber=position, loadVector=[*FORCE, 0.0], loadVectorUserFunction=switched
        )
    )
    mbs.AddLoad(
        items.LoadTorqueVector(
            markerNumber=rigid, loadVector=[0.0, 0.0, TORQUE], loadVectorUserFunction=switched
        )
    )
    sensors = [
        mbs.AddSensor(
            items.SensorNode(
                nodeNumber=node,
                outputVariableType=exu.OutputVariableType.Position,
                storeInternal=True,
                writeToFile=False,
            )
        )
        for node in (nodes[0], nodes[-1])
    ]
    mbs.Assemble()
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    integration.solverType = exu.DynamicSolverType.GeneralizedAlpha
    integration.endTime = t_end
    integration.numberOfSteps = round(t_end / dt)
    integration.adaptiveStep = False
    integration.verboseMode = 0
    integration.generalizedAlpha.spectralRadius = RHO_INF
    integration.newton.absoluteTolerance = absolute_tolerance
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    settings.solution.file.write = False
    settings.solution.restart.write = False
    settings.solution.sensors.writePeriod = _every(dt) * dt
    settings.show.statistics = False
    settings.show.computationTime = False
    start, cpu = time.perf_counter(), time.process_time()
    mbs.SolveDynamic(settings)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    data = [np.asarray(mbs.GetSensorStoredData(s)) for s in sensors]
    solver = mbs.sys.get("dynamicSolver")
    iterations = int(solver.it.newtonStepsCount) if solver is not None else -1
    return {
        "t": data[0][:, 0],
        "start": data[0][:, 1:3],
        "end": data[1][:, 1:3],
        "wall_s": wall,
        "cpu_s": cpu,
        "iterations": iterations,
    }


def on_grid(run: dict, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both ends at the output times (each code writes them at multiples of OUTPUT)."""
    index = {round(float(t), 6): i for i, t in enumerate(run["t"])}
    rows = [index[round(float(t), 6)] for t in times]
    return run["start"][rows], run["end"][rows]


def distance(a: dict, b: dict, times: np.ndarray) -> float:
    """Largest distance of either end between two runs over the output times."""
    (sa, ea), (sb, eb) = on_grid(a, times), on_grid(b, times)
    return float(max(np.linalg.norm(sa - sb, axis=1).max(), np.linalg.norm(ea - eb, axis=1).max()))


def convergence(label: str, settings: list, runs: dict, times: np.ndarray) -> None:
    """Successive differences and orders of both codes, and the gap between them."""
    print(
        f"{label:>8} {'bezbeam vs next':>16} {'order':>6} {'Exudyn vs next':>16} {'order':>6} {'bezbeam-Exudyn':>15}"
    )
    previous: dict = {}
    for i, s in enumerate(settings):
        gap = distance(runs["bezbeam", s], runs["exudyn", s], times)
        cells = []
        for code in ("bezbeam", "exudyn"):
            if i + 1 < len(settings):
                d = distance(runs[code, s], runs[code, settings[i + 1]], times)
                order = np.log2(previous[code] / d) if code in previous and d > 0 else float("nan")
                previous[code] = d
                cells.append(f"{d:16.3e} {order:6.2f}")
            else:
                cells.append(f"{'-':>16} {'':>6}")
        print(f"{s:>8g} {cells[0]} {cells[1]} {gap:15.3e}", flush=True)


def per_step(elements: list[int], dt: float, t_end: float, element: str, engine: str, repeat: int) -> None:
    """The time per step of both codes at each N, and their ratio (see the docstring)."""
    from bezbeam.io.scenario import read_scenario
    from bezbeam.solver.dynamics import make_engine
    from bezbeam.study.build import build_problem

    steps = round(t_end / dt)
    for n in elements:
        scenario = read_scenario(SAMPLE).with_overrides(element=element, elements=n)
        chosen = make_engine(build_problem(scenario), engine)
        if chosen.name != "compiled":
            print(f"  N = {n}: bezbeam runs on the {chosen.name} engine ({chosen.note})")
    bezbeam_run(elements[0], dt, 2 * OUTPUT, element, engine)  # warm-up: numba's cache
    print(f"{'N':>4} {'bezbeam ms/step':>16} {'its':>5} {'Exudyn ms/step':>15} {'its':>5} {'ratio':>6}")
    for n in elements:
        runs: dict[str, list[dict]] = {"bezbeam": [], "exudyn": []}
        for _ in range(repeat):  # alternately, so that the machine's load falls on both alike
            runs["bezbeam"].append(bezbeam_run(n, dt, t_end, element, engine))
            runs["exudyn"].append(exudyn_run(n, dt, t_end))
        b, e = (sorted(r, key=lambda x: x["cpu_s"])[len(r) // 2] for r in runs.values())
        tb, te = 1e3 * b["cpu_s"] / steps, 1e3 * e["cpu_s"] / steps
        print(
            f"{n:>4} {tb:16.4f} {b['iterations'] / steps:5.2f} {te:15.4f} {e['iterations'] / steps:5.2f}"
            f" {tb / te:6.2f}",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 16, 32, 64])
    parser.add_argument("--dts", type=float, nargs="+", default=[0.04, 0.02, 0.01, 0.005])
    parser.add_argument("--dt", type=float, default=0.01, help="time step of the study in N")
    parser.add_argument("--t-end", type=float, default=10.0)
    parser.add_argument("--element", choices=["bezier", "ancf"], default="bezier")
    parser.add_argument("--engine", choices=["auto", "compiled", "numpy"], default="auto")
    parser.add_argument("--per-step", action="store_true", help="time per step of both codes at each N")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (--per-step): the median")
    args = parser.parse_args()
    try:
        exu = exudyn()
    except RuntimeError as error:
        parser.exit(1, f"{error}\n")
    elements, dts = sorted(args.elements), sorted(args.dts, reverse=True)
    for dt in {*dts, args.dt}:
        try:
            _every(dt)
            steps_of = round(args.t_end / dt)
            if abs(steps_of * dt - args.t_end) > 1e-9 * args.t_end:
                raise ValueError(f"t_end = {args.t_end} is not a multiple of dt = {dt}")
        except ValueError as error:
            parser.error(str(error))
    if args.per_step:
        print(
            f"Flying spaghetti, time per step: dt = {args.dt} s, t_end = {args.t_end} s; bezbeam"
            f" {args.element} element, engine {args.engine}; Exudyn {exu.__version__}"
            f" ({getattr(exu, '_compiledModuleName', '?')}) ObjectBeamGeometricallyExact2D"
        )
        per_step(elements, args.dt, args.t_end, args.element, args.engine, args.repeat)
        return
    n_fine, dt_mid, dt_fine = elements[-1], args.dt, dts[-1]
    times = output_times(args.t_end)
    print(
        f"Flying spaghetti, t_end = {args.t_end} s, rho_inf = {RHO_INF}; bezbeam {args.element} element; "
        f"Exudyn {exu.__version__} ({getattr(exu, '_compiledModuleName', '?')}) ObjectBeamGeometricallyExact2D"
    )
    runs: dict = {}

    def run(code: str, n: int, dt: float) -> dict:
        key = (code, n, dt)
        if key not in runs:
            out = (
                bezbeam_run(n, dt, args.t_end, args.element, args.engine)
                if code == "bezbeam"
                else exudyn_run(n, dt, args.t_end)
            )
            runs[key] = out
            steps = round(args.t_end / dt)
            print(
                f"  ran {code:>7} N = {n:>3}, dt = {dt:<6g}: {out['wall_s']:7.2f} s wall, "
                f"{out['iterations'] / steps:5.2f} Newton iterations per step",
                flush=True,
            )
        return runs[key]

    for n in elements:
        for code in ("bezbeam", "exudyn"):
            run(code, n, dt_mid)
    for dt in dts:
        for code in ("bezbeam", "exudyn"):
            run(code, n_fine, dt)
    fine_b, fine_e = run("bezbeam", n_fine, dt_fine), run("exudyn", n_fine, dt_fine)
    print(f"\nEnd positions (m), N = {n_fine}, dt = {dt_fine} s: lower (loaded) end and upper end")
    print(
        f"{'t':>5}  {'bezbeam lower':>20}  {'Exudyn lower':>20}  {'bezbeam upper':>20}  {'Exudyn upper':>20}"
    )
    shown = [t for t in times if abs(t - round(t)) < 1e-9]  # every second
    (sb, eb), (se, ee) = on_grid(fine_b, np.array(shown)), on_grid(fine_e, np.array(shown))
    for i, t in enumerate(shown):
        print(
            f"{t:5.1f}  ({sb[i, 0]:8.4f}, {sb[i, 1]:8.4f})  ({se[i, 0]:8.4f}, {se[i, 1]:8.4f})"
            f"  ({eb[i, 0]:8.4f}, {eb[i, 1]:8.4f})  ({ee[i, 0]:8.4f}, {ee[i, 1]:8.4f})"
        )
    print(
        f"\nConvergence in N (dt = {dt_mid} s): max over t <= {args.t_end} s and both ends of the distance (m)"
    )
    convergence(
        "N", elements, {(c, n): run(c, n, dt_mid) for c in ("bezbeam", "exudyn") for n in elements}, times
    )
    print(
        f"\nConvergence in dt (N = {n_fine}): max over t <= {args.t_end} s and both ends of the distance (m)"
    )
    convergence("dt", dts, {(c, dt): run(c, n_fine, dt) for c in ("bezbeam", "exudyn") for dt in dts}, times)


if __name__ == "__main__":
    main()
