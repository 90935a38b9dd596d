"""What the driven-motion benchmarks share (spinup.py, slider_crank.py, tip_mass_pendulum.py).

Each of those scripts puts one problem side by side in Exudyn (ObjectBeamGeometricallyExact2D,
Simo & Vu-Quoc's shear beam on NodeRigidBody2D nodes, linear elements) and in bezbeam (a
scenario file run with ``bezbeam.simulate``). This module holds the Exudyn plumbing (the
build of the beam, coordinate constraints to ground, optionally driven through an
``offsetUserFunction``, the solver settings), the bezbeam side (which fails cleanly while
the scenario keys it needs do not exist yet), the convergence tables and the timing of a
step and of a whole process; the command line, the runs of the study and their tables.

Conventions: every run returns a dict with ``"t"`` (output times), the problem's output
arrays, ``"wall_s"``, ``"cpu_s"`` (the time loop alone), ``"steps"`` and ``"iterations"``
(Newton iterations in all). Output times are multiples of ``OUTPUT`` s.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NOT_INSTALLED = "exudyn is not installed: pip install -e '.[bench]'"
CANNOT = "bezbeam cannot run this yet"


def exudyn():
    """The exudyn module (the fast build unless the caller chose)."""
    if "exudyn" not in sys.modules and not hasattr(sys, "exudynFast") and "EXUDYN_MODULE" not in os.environ:
        sys.exudynFast = True
    try:
        import exudyn as exu
    except ImportError as error:
        raise RuntimeError(NOT_INSTALLED) from error
    return exu


def exudyn_label() -> str:
    exu = exudyn()
    return f"Exudyn {exu.__version__} ({getattr(exu, '_compiledModuleName', '?')})"


def steps_of(dt: float, t_end: float) -> int:
    steps = round(t_end / dt)
    if steps < 1 or abs(steps * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end} is not a multiple of dt = {dt}")
    return steps


def every(dt: float, output: float) -> int:
    """Steps between outputs: ``output`` must be a multiple of ``dt``."""
    n = round(output / dt)
    if n < 1 or abs(n * dt - output) > 1e-9 * output:
        raise ValueError(f"dt = {dt} must divide the output interval {output} s")
    return n


@dataclass(frozen=True)
class Section:
    """Section resultants of a beam (N, N, N m^2, kg/m, kg m)."""

    EA: float
    kGA: float
    EI: float
    rhoA: float
    rhoI: float


class Model:
    """An Exudyn system under construction: ``mbs``, a ground coordinate marker, helpers.

    Keep the Model (it owns the SystemContainer) while ``mbs`` is used.
    """

    def __init__(self) -> None:
        exu = exudyn()
        from exudyn import itemInterface as items

        self.exu, self.items = exu, items
        self.container = exu.SystemContainer()
        self.mbs = self.container.AddSystem()
        ground = self.mbs.AddNode(items.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        self.ground = self.mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
        self.ground_body = self.mbs.AddObject(items.ObjectGround())
        self.sensors: dict[str, int] = {}
        self.bodies: list[int] = []

    def beam(
        self,
        start: Sequence[float],
        end: Sequence[float],
        elements: int,
        section: Section,
        velocity: Callable[[np.ndarray], Sequence[float]] | None = None,
    ) -> list[int]:
        """A straight beam of ``elements`` equal GE elements; returns its node numbers.

        ``velocity(x) -> (vx, vy, omega)``: initial velocities of the node at ``x``.
        """
        items = self.items
        a, b = np.asarray(start, float), np.asarray(end, float)
        axis = b - a
        length, angle = float(np.linalg.norm(axis)), float(np.arctan2(axis[1], axis[0]))
        nodes = []
        for i in range(elements + 1):
            x = a + axis * i / elements
            v = [0.0, 0.0, 0.0] if velocity is None else [float(c) for c in velocity(x)]
            nodes.append(
                self.mbs.AddNode(items.NodeRigidBody2D(referenceCoordinates=[*x, angle], initialVelocities=v))
            )
        for i in range(elements):
            self.bodies.append(
                self.mbs.AddObject(
                    items.ObjectBeamGeometricallyExact2D(
                        nodeNumbers=[nodes[i], nodes[i + 1]],
                        length=length / elements,
                        massPerLength=section.rhoA,
                        crossSectionInertia=section.rhoI,
                        bendingStiffness=section.EI,
                        axialStiffness=section.EA,
                        shearStiffness=section.kGA,
                    )
                )
            )
        return nodes

    def gravity(self, g: Sequence[float]) -> None:
        items = self.items
        for body in self.bodies:
            marker = self.mbs.AddMarker(items.MarkerBodyMass(bodyNumber=body))
            self.mbs.AddLoad(items.LoadMassProportional(markerNumber=marker, loadVector=[*g, 0.0]))

    def hold(self, node: int, coordinate: int, offset: Callable[[float], float] | None = None) -> int:
        """Coordinate ``coordinate`` (0 x, 1 y, 2 rotation) of ``node`` held at its reference
        value, or at reference + ``offset(t)`` (a CoordinateConstraint with an
        ``offsetUserFunction``: Exudyn's coordinate markers measure the displacement)."""
        items = self.items
        marker = self.mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))
        if offset is None:
            return self.mbs.AddObject(items.CoordinateConstraint(markerNumbers=[self.ground, marker]))

        def user(mbs, t, item, value):
            return offset(t)

        return self.mbs.AddObject(
            items.CoordinateConstraint(markerNumbers=[self.ground, marker], offsetUserFunction=user)
        )

    def mass(self, node: int, mass: float, inertia: float = 0.0) -> int:
        """A rigid body of ``mass`` and ``inertia`` (about the node) sharing the beam's node."""
        items = self.items
        return self.mbs.AddObject(items.ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=inertia))

    def rigid_body(self, centre: Sequence[float], mass: float, inertia: float) -> tuple[int, int]:
        """A free planar rigid body (ObjectRigidBody2D) on its own NodeRigidBody2D at the centre
        of mass, reference rotation 0 (so its local frame is the global one at the reference):
        ``(node, body)``. ``inertia`` about the centre of mass."""
        node = self.mbs.AddNode(self.items.NodeRigidBody2D(referenceCoordinates=[*centre, 0.0]))
        return node, self.mass(node, mass, inertia)

    def body_point(self, body: int, local: Sequence[float], rigid: bool = False) -> int:
        """A marker at ``local`` (body frame) of ``body`` (``self.ground_body``: a fixed point);
        ``rigid``: with the body's orientation (a prismatic joint needs it)."""
        kind = self.items.MarkerBodyRigid if rigid else self.items.MarkerBodyPosition
        return self.mbs.AddMarker(kind(bodyNumber=body, localPosition=[*local, 0.0]))

    def node_point(self, node: int) -> int:
        return self.mbs.AddMarker(self.items.MarkerNodePosition(nodeNumber=node))

    def revolute(self, a: int, b: int) -> int:
        """ObjectJointRevolute2D between the position markers ``a`` and ``b``."""
        return self.mbs.AddObject(self.items.ObjectJointRevolute2D(markerNumbers=[a, b]))

    def prismatic(self, a: int, b: int, direction: Sequence[float]) -> int:
        """ObjectJointPrismatic2D: ``b`` slides along ``direction`` (the frame of marker ``a``),
        rotations equal; ``a`` and ``b`` rigid markers."""
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        return self.mbs.AddObject(
            self.items.ObjectJointPrismatic2D(
                markerNumbers=[a, b], axisMarker0=[*d, 0.0], normalMarker1=[-d[1], d[0], 0.0]
            )
        )

    def torque(self, node: int, torque: float) -> int:
        """A constant torque (N m, counter-clockwise) on a NodeRigidBody2D (LoadTorqueVector)."""
        marker = self.mbs.AddMarker(self.items.MarkerNodeRigid(nodeNumber=node))
        return self.mbs.AddLoad(
            self.items.LoadTorqueVector(markerNumber=marker, loadVector=[0.0, 0.0, torque])
        )

    def body_gravity(self, body: int, g: Sequence[float]) -> None:
        marker = self.mbs.AddMarker(self.items.MarkerBodyMass(bodyNumber=body))
        self.mbs.AddLoad(self.items.LoadMassProportional(markerNumber=marker, loadVector=[*g, 0.0]))

    def sensor(self, name: str, node: int, kind: str = "Position") -> None:
        exu, items = self.exu, self.items
        self.sensors[name] = self.mbs.AddSensor(
            items.SensorNode(
                nodeNumber=node,
                outputVariableType=getattr(exu.OutputVariableType, kind),
                storeInternal=True,
                writeToFile=False,
            )
        )

    def object_sensor(self, name: str, item: int, kind: str = "Force") -> None:
        """A sensor of object ``item`` (e.g. a joint's constraint force)."""
        exu, items = self.exu, self.items
        self.sensors[name] = self.mbs.AddSensor(
            items.SensorObject(
                objectNumber=item,
                outputVariableType=getattr(exu.OutputVariableType, kind),
                storeInternal=True,
                writeToFile=False,
            )
        )

    def solve(
        self,
        dt: float,
        t_end: float,
        output: float,
        rho_inf: float,
        absolute_tolerance: float = 1e-5,
        modified_newton: bool = False,
        newton: dict | None = None,
    ) -> dict:
        """Generalized-alpha with fixed dt; ``{"t", name: (n, k) sensor data, wall_s, ...}``.
        ``newton``: further NewtonSettings (name: value)."""
        exu = self.exu
        self.mbs.Assemble()
        settings = exu.SimulationSettings()
        integration = settings.timeIntegration
        integration.solverType = exu.DynamicSolverType.GeneralizedAlpha
        integration.endTime = t_end
        integration.numberOfSteps = steps_of(dt, t_end)
        integration.adaptiveStep = False
        integration.verboseMode = 0
        integration.generalizedAlpha.spectralRadius = rho_inf
        integration.newton.absoluteTolerance = absolute_tolerance
        integration.newton.useModifiedNewton = modified_newton
        for key, value in (newton or {}).items():
            setattr(integration.newton, key, value)
        settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        settings.linearSolver.reuseAnalyzedPattern = True
        settings.parallel.numberOfThreads = 1
        settings.solution.file.write = False
        settings.solution.restart.write = False
        settings.solution.sensors.writePeriod = every(dt, output) * dt
        settings.show.statistics = False
        settings.show.computationTime = False
        start, cpu = time.perf_counter(), time.process_time()
        self.mbs.SolveDynamic(settings)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        solver = self.mbs.sys.get("dynamicSolver")
        out: dict = {
            "wall_s": wall,
            "cpu_s": cpu,
            "steps": integration.numberOfSteps,
            "iterations": int(solver.it.newtonStepsCount) if solver is not None else -1,
        }
        for name, sensor in self.sensors.items():
            data = np.asarray(self.mbs.GetSensorStoredData(sensor))
            out["t"] = np.round(data[:, 0], 9)
            out[name] = data[:, 1:]
        return out


def transverse(start: np.ndarray, end: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Distance of ``point`` from the chord ``start`` -> ``end``, positive to the chord's
    left, measured from the chord's midpoint (rows: times; columns: x, y)."""
    chord = end - start
    unit = chord / np.linalg.norm(chord, axis=1, keepdims=True)
    rel = point - 0.5 * (start + end)
    return unit[:, 0] * rel[:, 1] - unit[:, 1] * rel[:, 0]


def bezbeam_solve(path: Path, elements: int, dt: float, t_end: float, output: float, **overrides) -> dict:
    """bezbeam on the scenario ``path``: ``{"t", sensor name: (n, 2) positions, wall_s, ...}``.

    Raises RuntimeError("bezbeam cannot run this yet: ...") when bezbeam cannot read or run
    the scenario (while the keys of issue 14 are being built).
    """
    try:
        import bezbeam

        scenario = bezbeam.load(path).with_overrides(
            elements=elements, dt=dt, t_end=t_end, every=every(dt, output), **overrides
        )
        start, cpu = time.perf_counter(), time.process_time()
        solution = bezbeam.simulate(scenario)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    except Exception as error:  # noqa: BLE001 - any failure means: not yet
        raise RuntimeError(f"{CANNOT}: {type(error).__name__}: {error}") from error
    if not solution.ok:
        raise RuntimeError(f"{CANNOT}: the run {solution.status}: {solution.message}")
    t = np.round(solution.t, 9)
    keep = np.abs(t / output - np.round(t / output)) < 1e-6  # the output grid (bezbeam may record every step)
    out: dict = {
        "t": t[keep],
        "wall_s": wall,
        "cpu_s": cpu,
        "steps": solution.steps,
        "iterations": solution.newton_iterations,
        "engine": solution.engine,
        "engine_note": solution.engine_note,
    }
    out.update({name: np.asarray(p)[keep] for name, p in solution.sensors.items()})
    return out


def at(run: dict, key: str, times: Sequence[float]) -> np.ndarray:
    """``run[key]`` at the output times ``times`` (exact multiples of the output interval)."""
    index = {round(float(t), 6): i for i, t in enumerate(run["t"])}
    return np.asarray(run[key])[[index[round(float(t), 6)] for t in times]]


def convergence_table(
    label: str,
    settings: list,
    runs: dict,
    measure: Callable[[dict, dict], float],
    codes: Sequence[str] = ("exudyn", "bezbeam"),
) -> dict:
    """Print, for each code, ``measure(run(s), run(next s))``, its observed order and the
    gap between the codes at each setting; return ``{(code, s): difference to next}``."""
    present = [c for c in codes if all((c, s) in runs for s in settings)]
    head = "".join(f" {c + ' vs next':>16} {'order':>6}" for c in present)
    gap = len(present) == 2
    print(f"{label:>8}{head}" + (f" {present[0] + '-' + present[1]:>16}" if gap else ""))
    result: dict = {}
    previous: dict = {}
    for i, s in enumerate(settings):
        cells = []
        for code in present:
            if i + 1 < len(settings):
                d = measure(runs[code, s], runs[code, settings[i + 1]])
                order = np.log2(previous[code] / d) if code in previous and d > 0 else float("nan")
                previous[code] = d
                result[code, s] = d
                cells.append(f" {d:16.3e} {order:6.2f}")
            else:
                cells.append(f" {'-':>16} {'':>6}")
        tail = f" {measure(runs[present[0], s], runs[present[1], s]):16.3e}" if gap else ""
        print(f"{s:>8g}{''.join(cells)}{tail}", flush=True)
    return result


def whole_process(script: Path, code: str, elements: int, dt: float, t_end: float, repeat: int) -> float:
    """Best wall time (s) of a fresh Python process that imports everything, builds and
    solves one case (``script --one CODE N DT T_END``) and exits."""
    env = dict(os.environ)
    try:  # the child imports the bezbeam this process imports (PYTHONPATH or installed)
        import bezbeam

        source = str(Path(bezbeam.__file__).resolve().parents[1])
    except ImportError:
        source = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (source, env.get("PYTHONPATH", "")) if p)
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, str(script), "--one", code, str(elements), repr(dt), repr(t_end)],
            env=env,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(
                done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr[-300:]
            )
        best = min(best, wall)
    return best


def per_step_table(
    script: Path,
    run: Callable[[str, int, float, float], dict],
    elements: Sequence[int],
    dt: float,
    t_end: float,
    repeat: int,
    warm_up: Callable[[], None] | None = None,
) -> None:
    """Time per step (best of ``repeat``, the time loop alone) and of the whole process
    (imports, set-up, first-run compile or cache load, solve) of both codes at each N."""
    if warm_up is not None:
        try:
            warm_up()
        except RuntimeError as error:
            print(f"  {error}")
    print(
        f"{'N':>4} {'bezbeam ms/step':>16} {'its':>5} {'Exudyn ms/step':>15} {'its':>5} {'ratio':>6}"
        f" {'bezbeam process s':>18} {'Exudyn process s':>17}"
    )
    for n in elements:
        cells = {}
        for code in ("bezbeam", "exudyn"):
            try:
                best = min((run(code, n, dt, t_end) for _ in range(repeat)), key=lambda r: r["wall_s"])
                process = whole_process(script, code, n, dt, t_end, max(1, repeat // 2))
                cells[code] = (
                    1e3 * best["wall_s"] / best["steps"],
                    best["iterations"] / best["steps"],
                    process,
                )
            except RuntimeError as error:
                cells[code] = None
                print(f"  N = {n}: {code}: {error}")
        b, e = cells["bezbeam"], cells["exudyn"]
        fb = f"{b[0]:16.4f} {b[1]:5.2f}" if b else f"{'-':>16} {'':>5}"
        fe = f"{e[0]:15.4f} {e[1]:5.2f}" if e else f"{'-':>15} {'':>5}"
        ratio = f"{b[0] / e[0]:6.2f}" if b and e else f"{'-':>6}"
        pb = f"{b[2]:18.2f}" if b else f"{'-':>18}"
        pe = f"{e[2]:17.2f}" if e else f"{'-':>17}"
        print(f"{n:>4} {fb} {fe} {ratio} {pb} {pe}", flush=True)


# -- the command line and the study every driven benchmark runs --------------------------
Run = Callable[..., dict]
"""``run(code, elements, dt, t_end, element, engine) -> dict``: one case of one code."""


def either(exudyn_run: Callable[[int, float, float], dict], bezbeam_run: Run) -> Run:
    """The ``run`` of a benchmark: ``exudyn_run(N, dt, t_end)`` for ``"exudyn"``, else
    ``bezbeam_run(N, dt, t_end, element, engine)``."""

    def run(
        code: str, elements: int, dt: float, t_end: float, element: str = "bezier", engine: str = "auto"
    ) -> dict:
        if code == "exudyn":
            return exudyn_run(elements, dt, t_end)
        return bezbeam_run(elements, dt, t_end, element, engine)

    return run


def common_times(a: dict, b: dict) -> list:
    """The output times of ``a`` that ``b`` has too."""
    other = {round(float(s), 6) for s in b["t"]}
    return [t for t in a["t"] if round(float(t), 6) in other]


def parser(
    doc: str | None, elements: list[int], dts: list[float], dt: float, t_end: float
) -> argparse.ArgumentParser:
    """The options of a driven benchmark, with its defaults."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--elements", type=int, nargs="+", default=elements)
    parser.add_argument("--dts", type=float, nargs="+", default=dts)
    parser.add_argument("--dt", type=float, default=dt, help="time step of the study in N")
    parser.add_argument("--t-end", type=float, default=t_end)
    parser.add_argument("--element", choices=["bezier", "ancf"], default="bezier")
    parser.add_argument("--engine", choices=["auto", "compiled", "numpy"], default="auto")
    parser.add_argument("--exudyn-only", action="store_true", help="skip bezbeam")
    parser.add_argument("--per-step", action="store_true", help="time per step and per process of both codes")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (--per-step): the best")
    parser.add_argument("--one", nargs=4, metavar=("CODE", "N", "DT", "T_END"), help=argparse.SUPPRESS)
    return parser


def one_case(args: argparse.Namespace, run: Run, show: Callable[[dict, float], str]) -> bool:
    """``--one CODE N DT T_END`` (the whole-process timing of ``--per-step``): run that case
    in this process and print ``show(out, t_end)`` (exit 1 with the reason when it cannot
    run). False without ``--one``."""
    if not args.one:
        return False
    code, n, dt, t_end = args.one[0], int(args.one[1]), float(args.one[2]), float(args.one[3])
    try:
        out = run(code, n, dt, t_end, args.element, args.engine)
    except RuntimeError as error:
        print(error)
        sys.exit(1)
    print(show(out, t_end))
    return True


def settings(
    parser: argparse.ArgumentParser, args: argparse.Namespace, output: float, even: bool = False
) -> tuple[str, list[int], list[float]]:
    """``(Exudyn's label, N ascending, dts descending)``; exits 1 without Exudyn and 2 (a
    usage error) on an odd N when ``even``, or a dt that does not divide ``output`` and
    ``--t-end``."""
    try:
        label = exudyn_label()
    except RuntimeError as error:
        parser.exit(1, f"{error}\n")
    elements, dts = sorted(args.elements), sorted(args.dts, reverse=True)
    if even and any(n % 2 for n in elements):
        parser.error("the element counts must be even (Exudyn's midpoint is a node)")
    for dt in {*dts, args.dt}:
        try:
            every(dt, output)
            steps_of(dt, args.t_end)
        except ValueError as error:
            parser.error(str(error))
    return label, elements, dts


def per_step(
    script: Path, args: argparse.Namespace, run: Run, bezbeam_run: Run, elements: list[int], warm_t_end: float
) -> None:
    """:func:`per_step_table` of ``run`` with the options' element and engine, after a
    warm-up of bezbeam at the smallest N up to ``warm_t_end``."""
    per_step_table(
        script,
        lambda code, n, dt, t_end: run(code, n, dt, t_end, args.element, args.engine),
        elements,
        args.dt,
        args.t_end,
        args.repeat,
        warm_up=lambda: bezbeam_run(elements[0], args.dt, warm_t_end, args.element, args.engine),
    )


def study(
    args: argparse.Namespace, run: Run, elements: list[int], dts: list[float]
) -> tuple[list[str], dict]:
    """Each code at every N (at ``--dt``) and every dt (at the largest N), a line a run;
    a code that cannot run is said so once and dropped: ``(codes, {(code, N, dt): out})``."""
    codes = ["exudyn"] if args.exudyn_only else ["exudyn", "bezbeam"]
    runs: dict = {}

    def get(code: str, n: int, dt: float) -> None:
        if (code, n, dt) in runs or code not in codes:
            return
        try:
            out = run(code, n, dt, args.t_end, args.element, args.engine)
        except RuntimeError as error:
            print(f"  {error}")
            codes.remove(code)
            return
        runs[code, n, dt] = out
        print(
            f"  ran {code:>7} N = {n:>3}, dt = {dt:<8g}: {out['wall_s']:7.2f} s wall,"
            f" {out['iterations'] / out['steps']:5.2f} Newton iterations per step",
            flush=True,
        )

    for code in list(codes):
        for n in elements:
            get(code, n, args.dt)
        for dt in dts:
            get(code, elements[-1], dt)
    return codes, runs


def convergence_tables(
    codes: list[str],
    runs: dict,
    elements: list[int],
    dts: list[float],
    dt: float,
    measure: Callable[[dict, dict], float],
    what: str,
) -> None:
    """:func:`convergence_table` in N (at ``dt``) and in dt (at the largest N) of the
    study's ``runs``; ``what``: the measure in words."""
    n_fine = elements[-1]
    print(f"\nConvergence in N (dt = {dt} s): max over the outputs of {what} (m)")
    in_n = {(c, n): runs[c, n, dt] for c in codes for n in elements}
    convergence_table("N", elements, in_n, measure, codes)
    print(f"\nConvergence in dt (N = {n_fine}): max over the outputs of {what} (m)")
    in_dt = {(c, step): runs[c, n_fine, step] for c in codes for step in dts}
    convergence_table("dt", dts, in_dt, measure, codes)
