"""The flexible pendulum of Berzeri & Shabana in Exudyn: cost per time step and tip trajectory.

    .venv/bin/python benchmarks/exudyn_pendulum.py [--elements 8 64 256] [--element ge cable] [--repeat 3]
    .venv/bin/python benchmarks/exudyn_pendulum.py --check      # tips, energy, convergence, reference

A reference for the cost per step of benchmarks/pendulum.py, with an independent code.
Importable: ``run(n, element)`` and ``reference()`` return a dict (see ``run``).

Model (the pendulum of samples/pendulum.toml): straight beam from (0, 0) to (1.2, 0) m,
rectangular section h = 0.009 m, b = 0.2 m, E = 0.7e6 Pa, nu = 0.3, G = E/(2(1+nu)),
rho = 5540 kg/m^3, Cowper's shear factor of a rectangle k = 10(1+nu)/(12+11nu); EA = Ebh,
EI = Ebh^3/12, kGA = kGbh, rho A, rho I. Pinned at x = 0 (position fixed, rotation free),
released from rest in the horizontal position under gravity (0, -9.81) m/s^2, which Exudyn
applies to every element as a mass-proportional load (MarkerBodyMass + LoadMassProportional).
Two element types on N equal elements:

- "ge": ObjectBeamGeometricallyExact2D (shear deformable, linear, NodeRigidBody2D nodes with
  x, y, phi); the pin is two CoordinateConstraint of x and y of the first node to ground;
- "cable": ObjectANCFCable2D (Euler-Bernoulli, cubic, NodePoint2DSlope1 nodes with x, y and
  the slope); the pin is two CoordinateConstraint of the position coordinates of the first
  node, the slope stays free.

The tip (free end, x = 1.2 in the reference configuration) is a SensorNode of the position
of the last node, stored in memory (storeInternal=True, writeToFile=False) every
``output_every`` steps.

Settings (``simulation_settings``): implicit generalized-alpha (Exudyn's default solver
GeneralizedAlpha) with timeIntegration.generalizedAlpha.spectralRadius = rho_inf = 0.8,
fixed step dt = 1e-3 (adaptiveStep = False), t_end = 1 s; index-3 constraints (Exudyn's
useIndex2Constraints requires useNewmark, i.e. a different integrator than generalized-alpha,
and Lie-group integration concerns NodeRigidBodyRotVecLG of 3D beams only: the rotation of
NodeRigidBody2D is additive); modified Newton (newton.useModifiedNewton = True) with Exudyn's
default tolerances (relative 1e-8, absolute 1e-10) and Jacobian update rules; sparse LU
(linearSolver.solverType = EigenSparse) with the symbolic analysis of its (constant) pattern
reused (reuseAnalyzedPattern = True: 2-5 % faster, bit-identical results); constant mass
matrix reused (Exudyn's default); one thread (parallel.numberOfThreads = 1: two threads are
slower at every size measured, 8 to 256 elements);
no rendering, no solution file (solution.file.write = False), no sensor file, no console output
(verboseMode = 0, show.statistics and show.computationTime off).

Why it is fair: the solve is what Exudyn does at its fastest for this model - its own C++
elements and solver, no Python user function in the loop, the sparse solver, modified Newton,
and the compiled module without range checks (exudynCPPfast, which Exudyn offers for speed,
chosen here before the first import of exudyn unless the caller decided: sys.exudynFast or
EXUDYN_MODULE win; 4 to 16 % faster here, bit-identical results). The timer covers SolveDynamic
only (time.perf_counter around it, model building and Assemble excluded; this includes
Exudyn's solver initialisation, the initial accelerations and the in-memory sensor). The
integrator, step and Newton variant are those of benchmarks/pendulum.py (generalized-alpha
rho_inf = 0.8, dt = 1e-3, modified Newton); Newton's tolerance is Exudyn's default, neither
tightened nor loosened (Exudyn's test is on the residual, bezbeam's on the correction; both
take 5 to 7 iterations a step here). The in-memory sensor costs nothing measurable: the same
run with sensors off, or recorded every step, takes the same time.

Checked (--check): the energy kinetic + gravitational + strain computed from Exudyn's mass
matrix and element strains (``energy``) drifts as dt^2 (rho_inf = 1), so the model is the one
intended; GE converges towards ``reference()`` at a rate that approaches second order in the element size, the cable
at a higher order to within about 2 mm of it (Euler-Bernoulli versus shear deformable beam,
and other strain measures, at axial strains of several percent).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

LENGTH = 1.2
HEIGHT = 0.009
WIDTH = 0.2
YOUNG = 0.7e6
POISSON = 0.3
DENSITY = 5540.0
GRAVITY = (0.0, -9.81)

AREA = WIDTH * HEIGHT
INERTIA = WIDTH * HEIGHT**3 / 12.0
SHEAR_MODULUS = YOUNG / (2.0 * (1.0 + POISSON))
SHEAR_FACTOR = 10.0 * (1.0 + POISSON) / (12.0 + 11.0 * POISSON)  # Cowper, rectangle
EA = YOUNG * AREA
EI = YOUNG * INERTIA
KGA = SHEAR_FACTOR * SHEAR_MODULUS * AREA
RHO_A = DENSITY * AREA
RHO_I = DENSITY * INERTIA

ELEMENTS = ("ge", "cable")
NOT_INSTALLED = "exudyn is not installed: pip install -e '.[bench]'"


def exudyn():
    """The exudyn module, imported on first use (the fast build unless the caller chose)."""
    if "exudyn" not in sys.modules and not hasattr(sys, "exudynFast") and "EXUDYN_MODULE" not in os.environ:
        sys.exudynFast = True  # the C++ module without range checks, if this CPU has AVX2
    try:
        import exudyn as exu
    except ImportError as error:
        raise RuntimeError(NOT_INSTALLED) from error
    return exu


def exudyn_module() -> str:
    """Name of the compiled Exudyn module in use: exudynCPPfast or exudynCPP."""
    return getattr(exudyn(), "_compiledModuleName", "unknown")


def build(n_elements: int, element: str = "ge"):
    """The assembled pendulum: (system container, mbs, tip sensor, node indices, element indices).

    Keep the container while mbs is used: it owns mbs.
    """
    if element not in ELEMENTS:
        raise ValueError(f"element must be one of {ELEMENTS}, not {element!r}")
    if n_elements < 1:
        raise ValueError("n_elements must be at least 1")
    exu = exudyn()
    from exudyn import itemInterface as items

    system = exu.SystemContainer()
    mbs = system.AddSystem()
    length = LENGTH / n_elements
    nodes = []
    for i in range(n_elements + 1):
        x = i * length
        if element == "ge":
            node = items.NodeRigidBody2D(referenceCoordinates=[x, 0.0, 0.0])
        else:
            node = items.NodePoint2DSlope1(referenceCoordinates=[x, 0.0, 1.0, 0.0])
        nodes.append(mbs.AddNode(node))
    bodies = []
    for i in range(n_elements):
        pair = [nodes[i], nodes[i + 1]]
        if element == "ge":
            body = items.ObjectBeamGeometricallyExact2D(
                nodeNumbers=pair,
                length=length,
                massPerLength=RHO_A,
                crossSectionInertia=RHO_I,
                bendingStiffness=EI,
                axialStiffness=EA,
                shearStiffness=KGA,
            )
        else:
            body = items.ObjectANCFCable2D(
                nodeNumbers=pair, length=length, massPerLength=RHO_A, bendingStiffness=EI, axialStiffness=EA
            )
        bodies.append(mbs.AddObject(body))
        mass = mbs.AddMarker(items.MarkerBodyMass(bodyNumber=bodies[-1]))
        mbs.AddLoad(items.LoadMassProportional(markerNumber=mass, loadVector=[*GRAVITY, 0.0]))
    ground = mbs.AddNode(items.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    fixed = mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    for coordinate in (0, 1):  # x and y of the first node; its rotation (slope) stays free
        marker = mbs.AddMarker(items.MarkerNodeCoordinate(nodeNumber=nodes[0], coordinate=coordinate))
        mbs.AddObject(items.CoordinateConstraint(markerNumbers=[fixed, marker]))
    sensor = mbs.AddSensor(
        items.SensorNode(
            nodeNumber=nodes[-1],
            outputVariableType=exu.OutputVariableType.Position,
            storeInternal=True,
            writeToFile=False,
        )
    )
    mbs.Assemble()
    return system, mbs, sensor, nodes, bodies


def steps_of(dt: float, t_end: float) -> int:
    """Number of fixed steps of size dt to t_end (t_end must be a multiple of dt)."""
    if dt <= 0.0 or t_end <= 0.0:
        raise ValueError("dt and t_end must be positive")
    steps = round(t_end / dt)
    if steps < 1 or abs(steps * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end} is not a multiple of dt = {dt}")
    return steps


def simulation_settings(
    dt: float = 1e-3,
    t_end: float = 1.0,
    rho_inf: float = 0.8,
    output_every: int = 10,
    absolute_tolerance: float | None = None,
):
    """Exudyn's settings of the benchmark (see the module docstring); ``absolute_tolerance``
    replaces Exudyn's default Newton tolerance (1e-10) when given."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError("rho_inf must be in [0, 1]")
    if output_every < 1:
        raise ValueError("output_every must be at least 1")
    exu = exudyn()
    settings = exu.SimulationSettings()
    integration = settings.timeIntegration
    integration.solverType = exu.DynamicSolverType.GeneralizedAlpha
    integration.startTime = 0.0
    integration.endTime = t_end
    integration.numberOfSteps = steps_of(dt, t_end)
    integration.adaptiveStep = False
    integration.verboseMode = 0
    integration.verboseModeFile = 0
    integration.generalizedAlpha.spectralRadius = rho_inf
    integration.generalizedAlpha.useNewmark = False
    integration.generalizedAlpha.useIndex2Constraints = False
    integration.newton.useModifiedNewton = True
    if absolute_tolerance is not None:
        integration.newton.absoluteTolerance = absolute_tolerance
    settings.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    settings.linearSolver.reuseAnalyzedPattern = True  # the sparsity pattern never changes here
    settings.parallel.numberOfThreads = 1
    settings.solution.file.write = False
    settings.solution.restart.write = False
    settings.solution.sensors.writePeriod = output_every * dt
    settings.show.statistics = False
    settings.show.computationTime = False
    return settings


def _solve(mbs, settings) -> tuple[float, float]:
    """Wall and CPU time (s) of SolveDynamic alone."""
    start, cpu = time.perf_counter(), time.process_time()
    mbs.SolveDynamic(settings)
    return time.perf_counter() - start, time.process_time() - cpu


def _result(mbs, sensor, wall: float, steps: int, cpu: float = float("nan")) -> dict:
    solver = mbs.sys.get("dynamicSolver")
    iterations = int(solver.it.newtonStepsCount) if solver is not None else None
    data = np.asarray(mbs.GetSensorStoredData(sensor))
    return {
        "us_per_step": wall / steps * 1e6,
        "cpu_us_per_step": cpu / steps * 1e6,
        "t": data[:, 0].copy(),
        "tip": data[:, 1:3].copy(),
        "steps": steps,
        "newton_iterations": iterations,
        "wall_s": wall,
        "cpu_s": cpu,
        "exudyn_module": exudyn_module(),
    }


def run(
    n_elements: int,
    element: str = "ge",
    dt: float = 1e-3,
    t_end: float = 1.0,
    rho_inf: float = 0.8,
    output_every: int = 10,
    absolute_tolerance: float | None = None,
) -> dict:
    """Simulate the pendulum with n_elements elements of type "ge" or "cable" (Newton's
    absolute tolerance Exudyn's default unless ``absolute_tolerance``).

    Returns {"us_per_step": wall time of SolveDynamic / steps in µs, "cpu_us_per_step": its
    CPU time (this process's, time.process_time) / steps in µs, "t": output times (0,
    output_every*dt, ...), "tip": (n, 2) tip positions (x, y) at those times, "steps",
    "newton_iterations": total Newton iterations (Exudyn's it.newtonStepsCount), "wall_s":
    wall time of SolveDynamic in s, "cpu_s": its CPU time in s, "exudyn_module": compiled module used}.
    """
    settings = simulation_settings(dt, t_end, rho_inf, output_every, absolute_tolerance)
    system, mbs, sensor, _, _ = build(n_elements, element)  # system owns mbs: keep it to the end
    steps = steps_of(dt, t_end)
    wall, cpu = _solve(mbs, settings)
    return _result(mbs, sensor, wall, steps, cpu)


def reference(n_elements: int = 1024, dt: float = 1e-4, t_end: float = 0.5) -> dict:
    """A fine GE solution (cross-check reference), tip every 1e-3 s; same dict as run."""
    return run(n_elements, "ge", dt=dt, t_end=t_end, output_every=max(1, round(1e-3 / dt)))


def _gauss(order: int):
    points, weights = np.polynomial.legendre.leggauss(order)
    return 0.5 * (points + 1.0), 0.5 * weights  # on [0, 1]


def energy(
    n_elements: int, element: str = "ge", dt: float = 1e-3, t_end: float = 1.0, rho_inf: float = 1.0
) -> dict:
    """Energies after every step (verification; a Python function per step, so not timed).

    Kinetic 1/2 v.M v with Exudyn's (constant) mass matrix, gravitational -(M g_nodal).q (the
    mass-proportional load is M g_nodal for both elements), strain from Exudyn's element strains:
    GE at the midpoint (its one-point integration), cable at its Gauss points (5 axial, 3 bending).
    Returns {"t", "kinetic", "gravitational", "strain", "total"}, arrays starting at t = 0.
    """
    exu = exudyn()
    settings = simulation_settings(dt, t_end, rho_inf, output_every=1)
    system, mbs, _, _, bodies = build(n_elements, element)
    mass = np.asarray(mbs.ComputeLinearizedSystem()[0])
    per_node = 3 if element == "ge" else 4
    nodal_gravity = np.zeros(per_node)
    nodal_gravity[:2] = GRAVITY
    gravity_load = mass @ np.tile(nodal_gravity, n_elements + 1)
    q_ref = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
    length = LENGTH / n_elements
    strain_type = exu.OutputVariableType.StrainLocal
    curvature_type = exu.OutputVariableType.CurvatureLocal
    axial_points, axial_weights = _gauss(5)
    bending_points, bending_weights = _gauss(3)

    def strain_energy() -> float:
        total = 0.0
        for body in bodies:
            if element == "ge":
                strain = mbs.GetObjectOutputBody(body, strain_type, localPosition=[0.0, 0.0, 0.0])
                kappa = mbs.GetObjectOutputBody(body, curvature_type, localPosition=[0.0, 0.0, 0.0])[2]
                total += 0.5 * length * (EA * strain[0] ** 2 + KGA * strain[5] ** 2 + EI * kappa**2)
                continue
            for s, w in zip(axial_points, axial_weights):
                eps = mbs.GetObjectOutputBody(body, strain_type, localPosition=[s * length, 0.0, 0.0])
                total += 0.5 * w * length * EA * float(eps) ** 2
            for s, w in zip(bending_points, bending_weights):
                kappa = mbs.GetObjectOutputBody(body, curvature_type, localPosition=[s * length, 0.0, 0.0])
                total += 0.5 * w * length * EI * float(kappa) ** 2
        return total

    rows = []

    def record(mbs, t) -> bool:
        if rows and t <= rows[-1][0]:
            return True  # Exudyn calls it once at t = 0 as well
        q = q_ref + np.asarray(mbs.systemData.GetODE2Coordinates())
        v = np.asarray(mbs.systemData.GetODE2Coordinates_t())
        rows.append((t, 0.5 * v @ mass @ v, -gravity_load @ q, strain_energy()))
        return True

    record(mbs, 0.0)
    mbs.SetPostStepUserFunction(record)
    mbs.SolveDynamic(settings)
    data = np.array(rows)
    return {
        "t": data[:, 0],
        "kinetic": data[:, 1],
        "gravitational": data[:, 2] - data[0, 2],
        "strain": data[:, 3],
        "total": data[:, 1] + data[:, 2] - data[0, 2] + data[:, 3],
    }


def tip_at(result: dict, t: float) -> np.ndarray:
    """The tip position of a run result at output time t (the nearest output)."""
    return result["tip"][int(np.argmin(np.abs(result["t"] - t)))]


def max_difference(coarse: dict, fine: dict, t_max: float = 0.5) -> float:
    """max over common output times t <= t_max of |tip(coarse) - tip(fine)| (Euclidean)."""
    fine_index = {round(t, 9): i for i, t in enumerate(fine["t"])}
    pairs = [(i, fine_index.get(round(t, 9))) for i, t in enumerate(coarse["t"]) if t <= t_max + 1e-12]
    pairs = [(i, j) for i, j in pairs if j is not None]
    return max(float(np.linalg.norm(coarse["tip"][i] - fine["tip"][j])) for i, j in pairs)


def timings(elements, element_types, repeat: int = 3, **options) -> list[dict]:
    """Median us_per_step of `repeat` runs for every N and element type (rows of the table)."""
    rows = []
    for n in elements:
        for element in element_types:
            runs = [run(n, element, **options) for _ in range(repeat)]
            result = runs[-1]
            result["us_per_step"] = statistics.median(r["us_per_step"] for r in runs)
            result["runs_us_per_step"] = [r["us_per_step"] for r in runs]
            result.update(n_elements=n, element=element)
            rows.append(result)
    return rows


def check() -> None:
    """The verification of the brief: tips at N = 8, 64, energy, convergence, reference."""
    print("tip y at t = 0.5 s and 1.0 s (dt = 1e-3, rho_inf = 0.8)")
    for element in ELEMENTS:
        for n in (8, 64):
            result = run(n, element)
            y05, y10 = tip_at(result, 0.5)[1], tip_at(result, 1.0)[1]
            print(f"  {element:>5} N = {n:>3}: y(0.5) = {y05:+.6f}  y(1.0) = {y10:+.6f}", flush=True)
    print("energy drift, rho_inf = 1.0, N = 16 (max |total| / max kinetic over t <= 1 s)")
    for element in ELEMENTS:
        e = energy(16, element, rho_inf=1.0)
        drift = np.max(np.abs(e["total"]))
        print(
            f"  {element:>5}: max |E - E0| = {drift:.3e} J, max kinetic {e['kinetic'].max():.3f} J,"
            f" total at t_end {e['total'][-1]:+.3e} J",
            flush=True,
        )
    print("convergence, GE, t <= 0.5 s: max |tip(N) - tip(2N)| and vs reference()")
    start = time.perf_counter()
    ref = reference()
    print(f"  reference(): N = 1024, dt = 1e-4, {time.perf_counter() - start:.1f} s wall", flush=True)
    results = {n: run(n, "ge", t_end=0.5, output_every=1) for n in (16, 32, 64, 128, 256)}
    for n in (16, 32, 64, 128):
        print(
            f"  N = {n:>3}: vs 2N {max_difference(results[n], results[2 * n]):.3e} m,"
            f" vs reference {max_difference(results[n], ref):.3e} m",
            flush=True,
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--element", nargs="+", choices=ELEMENTS, default=list(ELEMENTS))
    parser.add_argument("--repeat", type=int, default=3, help="runs per case; the median is printed")
    parser.add_argument("--dt", type=float, default=1e-3)
    parser.add_argument("--t-end", type=float, default=1.0)
    parser.add_argument("--rho-inf", type=float, default=0.8)
    parser.add_argument("--output-every", type=int, default=10, help="tip output every this many steps")
    parser.add_argument("--check", action="store_true", help="run the verification instead of the table")
    args = parser.parse_args()
    try:
        module = exudyn_module()
    except RuntimeError as error:
        parser.exit(1, f"{error}\n")
    if args.check:
        check()
        return
    options = {"dt": args.dt, "t_end": args.t_end, "rho_inf": args.rho_inf, "output_every": args.output_every}
    print(
        f"Exudyn {exudyn().__version__} ({module}), dt = {args.dt}, rho_inf = {args.rho_inf}, median of {args.repeat}"
    )
    print(f"{'N':>5} {'element':>8} {'us/step':>10} {'Newton/step':>12}  tip at t_end")
    for n in args.elements:
        for row in timings([n], args.element, args.repeat, **options):
            tip = row["tip"][-1]
            its = (
                row["newton_iterations"] / row["steps"]
                if row["newton_iterations"] is not None
                else float("nan")
            )
            print(
                f"{n:>5} {row['element']:>8} {row['us_per_step']:>10.1f} {its:>12.2f}  ({tip[0]:+.6f}, {tip[1]:+.6f})",
                flush=True,
            )


if __name__ == "__main__":
    main()
