"""Runs with rigid bodies (issue 15): the samples end to end, the bodies' VTK series read
back with meshio, the sensors.csv columns and the summary's constraint drift."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.results import read_sensors
from bezbeam.io.scenario import read_scenario
from bezbeam.io.vtk import SeriesOutput, read_pvd
from scenario_tables import table

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
FOUR_BAR = SAMPLES / "four_bar.toml"
LINKAGE = SAMPLES / "linkage.toml"


def phi(t):
    """The crank's driven angle of both samples."""
    t = np.asarray(t, dtype=float)
    return np.where(t < 0.5, np.pi * (t - 0.5 / np.pi * np.sin(2 * np.pi * t)), 2 * np.pi * (t - 0.25))


def moved(spec, x, y, angle, points):
    """Reference points of body ``spec`` where the body's pose ``x, y, angle`` puts them."""
    d = angle - spec.angle
    rot = np.array([[math.cos(d), -math.sin(d)], [math.sin(d), math.cos(d)]])
    return np.array([x, y]) + (np.asarray(points, dtype=float) - spec.center) @ rot.T


def check_run(out: Path, scenario, pivots):
    """The files of a run with bodies: sensors.csv columns, the pivots on ground held,
    the bodies series equal to the outlines moved by the sensors' poses, the drift."""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["constraint_drift"] < 1e-10
    rows = read_sensors(out / "sensors.csv")
    names = [b.name for b in scenario.bodies]
    for name in names:
        assert {f"{name}_x", f"{name}_y", f"{name}_angle"} <= set(rows)
    crank = scenario.bodies[names.index("crank")]
    # driven: the crank's angle is the reference angle plus phi(t), exactly
    np.testing.assert_allclose(rows["crank_angle"], crank.angle + phi(rows["t"]), rtol=0, atol=1e-9)
    for name, point in pivots.items():  # a body's pivot on ground stays where it is
        spec = scenario.bodies[names.index(name)]
        for k in range(len(rows["t"])):
            p = moved(spec, rows[f"{name}_x"][k], rows[f"{name}_y"][k], rows[f"{name}_angle"][k], [point])
            np.testing.assert_allclose(p[0], point, rtol=0, atol=1e-10)
    import meshio

    entries = read_pvd(out / "bodies.pvd")
    assert len(entries) == len(read_pvd(out / "beam.pvd")) >= 2
    for t, file in entries:
        mesh = meshio.read(file)
        k = int(np.argmin(np.abs(rows["t"] - t)))
        assert abs(rows["t"][k] - t) < 1e-12
        assert {c.type for c in mesh.cells} == {"polygon"}  # (meshio merges blocks of equal size)
        polygons = [row for block in mesh.cells for row in block.data]
        ids = [int(i) for a in mesh.cell_data["body"] for i in a]
        assert ids == list(range(len(names)))
        for spec, cell in zip(scenario.bodies, polygons):
            pts = mesh.points[cell, :2]
            expect = moved(
                spec,
                rows[f"{spec.name}_x"][k],
                rows[f"{spec.name}_y"][k],
                rows[f"{spec.name}_angle"][k],
                spec.outline,
            )
            np.testing.assert_allclose(pts, expect, rtol=0, atol=1e-12)
    return rows, summary


def test_four_bar_runs_end_to_end(tmp_path):
    out = tmp_path / "four_bar"
    assert main(["run", str(FOUR_BAR), "--t-end", "0.05", "-q", "-o", str(out)]) == 0
    scenario = read_scenario(FOUR_BAR)
    rows, summary = check_run(out, scenario, {"crank": (0.0, 0.0), "rocker": (0.4, 0.0)})
    assert summary["t"] == pytest.approx(0.05) and summary["engine"] == "compiled"  # auto
    assert len(rows["t"]) == 51
    # the coupler's ends (sensors start, end) stay on the crank's B and the rocker's C
    crank, rocker = scenario.bodies
    b0, c0 = (0.0, 0.1), tuple(scenario.curves[0][-1])
    for k in range(len(rows["t"])):
        b = moved(crank, rows["crank_x"][k], rows["crank_y"][k], rows["crank_angle"][k], [b0])[0]
        c = moved(rocker, rows["rocker_x"][k], rows["rocker_y"][k], rows["rocker_angle"][k], [c0])[0]
        np.testing.assert_allclose((rows["start_x"][k], rows["start_y"][k]), b, rtol=0, atol=1e-12)
        np.testing.assert_allclose((rows["end_x"][k], rows["end_y"][k]), c, rtol=0, atol=1e-12)
    # the midpoint (p2) bends off the chord B-C, by far less than the coupler's length
    chord = np.column_stack([rows["end_x"] - rows["start_x"], rows["end_y"] - rows["start_y"]])
    rel = np.column_stack([rows["p2_x"] - rows["start_x"], rows["p2_y"] - rows["start_y"]])
    w = (chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]) / np.linalg.norm(chord, axis=1)
    assert abs(w[0]) < 1e-15 and 0 < np.abs(w).max() < 1e-3


def test_linkage_from_a_drawing_runs(tmp_path):
    out = tmp_path / "linkage"
    assert main(["run", str(LINKAGE), "--t-end", "0.05", "-q", "-o", str(out)]) == 0
    scenario = read_scenario(LINKAGE)
    assert [b.source for b in scenario.bodies] == ["crank", "plate"]
    check_run(out, scenario, {"crank": (0.05, -0.1), "plate": (0.14, -0.085)})


def test_bodies_series_from_plain_arrays(tmp_path):
    """SeriesOutput writes the bodies sampler's polygons, read back with meshio."""
    import meshio

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    triangle = np.array([[2.0, 0.0], [3.0, 0.0], [2.5, 1.0]])

    def bodies(q):
        pts = np.concatenate([square + q[0], triangle + q[1]])
        return pts, [np.arange(4), np.arange(4, 7)], np.arange(2)

    def sample(q, v):
        pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.1], [0.0, 0.1]])
        return (pts, np.array([[0, 1, 2, 3]]), {}), (pts, np.array([[0, 1]]))

    output = SeriesOutput(tmp_path, sample, np.zeros((4, 2)), every=1, bodies=bodies)
    for step in range(3):
        output.offer(step, 0.1 * step, np.array([0.5 * step, -0.25 * step]))
    output.close()
    entries = read_pvd(tmp_path / "bodies.pvd")
    assert [t for t, _ in entries] == [0.0, 0.1, 0.2]
    for step, (_, file) in enumerate(entries):
        mesh = meshio.read(file)
        np.testing.assert_allclose(mesh.points[:4, :2], square + 0.5 * step)
        np.testing.assert_allclose(mesh.points[4:, :2], triangle - 0.25 * step)
        assert [row.tolist() for block in mesh.cells for row in block.data] == [[0, 1, 2, 3], [4, 5, 6]]
        assert [int(i) for a in mesh.cell_data["body"] for i in a] == [0, 1]


CANTILEVER = """
[geometry]
line = { start = [0.0, 0.0], end = [1.0, 0.0] }
[section]
height = 0.02
width = 0.02
[material]
E = 2.1e11
nu = 0.3
rho = 7850.0
[mesh]
elements = 8
[[support]]
at = "start"
type = "%(support)s"
[[load]]
type = "gravity"
%(tip)s
[analysis]
%(analysis)s
[output]
sensors = ["end"]
"""
BODY_TIP = "\n" + (
    table("body", name="tip", mass=2.0, inertia=0.05, center=[1.0, 0.0], radius=0.03)
    + table("joint", type="fixed", connects=["beam", "tip"], at=[1.0, 0.0])
)
MASS_TIP = """
[[mass]]
at = "end"
mass = 2.0
inertia = 0.05
"""


def _solve(tmp_path, name, tip, analysis, support="clamp", **overrides):
    import bezbeam

    path = tmp_path / f"{name}.toml"
    path.write_text(CANTILEVER % {"tip": tip, "analysis": analysis, "support": support})
    return bezbeam.simulate(bezbeam.load(path).with_overrides(**overrides))


def test_a_body_fixed_to_the_tip_is_its_attached_mass(tmp_path):
    """Statics, modes and the initial kinetic energy of a body fixed at a beam's end equal
    those of the same mass and rotary inertia attached to the node ([[mass]])."""
    static = 'type = "static"\nsteps = 2'
    a = _solve(tmp_path, "body", BODY_TIP, static)
    b = _solve(tmp_path, "mass", MASS_TIP, static)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.sensors["end"][-1], b.sensors["end"][-1], rtol=0, atol=1e-12)
    assert a.sensors["end"][-1][1] < -1e-3  # it does sag
    np.testing.assert_allclose(a.bodies["tip"][-1, :2], a.sensors["end"][-1], atol=1e-12)
    modes = 'type = "modes"\ncount = 3'
    fa = _solve(tmp_path, "body_m", BODY_TIP, modes).frequencies_hz
    fb = _solve(tmp_path, "mass_m", MASS_TIP, modes).frequencies_hz
    np.testing.assert_allclose(fa, fb, rtol=1e-7)  # (measured 2e-8 on the first)
    spin = 'type = "dynamic"\nt_end = 0.002\ndt = 0.001'
    turning = "\n[initial]\nangular_velocity = 1.5\n"
    ka = _solve(tmp_path, "body_v", BODY_TIP + turning, spin, support="pin").energies["kinetic"][0]
    kb = _solve(tmp_path, "mass_v", MASS_TIP + turning, spin, support="pin").energies["kinetic"][0]
    # m L^2 + J about the pin, plus the beam's own rho A L^3/3 (+ its rotary inertia)
    assert ka == pytest.approx(kb, rel=1e-12) and ka > 0.5 * 1.5**2 * (2.0 + 0.05)


def test_static_run_refuses_a_body_nothing_holds(tmp_path):
    from bezbeam.errors import InputError

    loose = BODY_TIP.replace('connects = ["beam", "tip"]', 'connects = ["beam", "tip"]') + (
        '[[body]]\nname = "loose"\nmass = 1.0\ninertia = 0.1\ncenter = [2.0, 0.0]\n'
    )
    with pytest.raises(InputError, match=r"support: 1 of 2 connected parts have no support.*bodies 'loose'"):
        _solve(tmp_path, "loose", loose, 'type = "static"')


@pytest.mark.parametrize(
    "analysis, key",
    [
        ('type = "buckling"', "analysis.type"),
        ('type = "static"\npath = "arc-length"', "analysis.path"),
        ('type = "dynamic"\nintegrator = "radau"\nt_end = 0.01', "analysis.integrator"),
    ],
)
def test_what_does_not_hold_the_joints_is_refused(tmp_path, analysis, key):
    from bezbeam.errors import InputError

    with pytest.raises(InputError, match=rf"{key}: .* does not hold the rigid bodies' joints yet"):
        _solve(tmp_path, "refused", BODY_TIP, analysis)


STANDBY_BEAM = """
[geometry]
line = { start = [0.0, %s], end = [0.5, %s] }   # a beam that only stands by
[section]
height = 0.01
width = 0.01
[material]
E = 2.1e11
rho = 7850.0
[mesh]
elements = 2
[[support]]
at = "start"
type = "clamp"
"""


def standby_beam(y: float) -> str:
    """A short clamped beam at height ``y`` that only stands by: the bodies move alone."""
    return STANDBY_BEAM % (y, y)


OSCILLATORS = (
    standby_beam(-1.0)
    + "\n"
    + table("body", name="slider", mass=2.0, inertia=0.01, center=[1.0, 0.0], velocity=[0.3, 0.0])
    + table("joint", type="prismatic", connects=["ground", "slider"], at=[1.0, 0.0], direction=[1.0, 0.0])
    + table("spring", connects=["ground", "slider"], at=[[0.0, 0.0], [1.0, 0.0]], stiffness=200.0)
    + "\n"
    + table("body", name="wheel", mass=1.0, inertia=0.02, center=[2.0, 0.0], angular_velocity=0.5)
    + table("joint", type="revolute", connects=["ground", "wheel"], at=[2.0, 0.0], stiffness=8.0)
    + """
[analysis]
t_end = 0.6
dt = 5e-4
rho_inf = 1.0
[output]
every = 100
"""
)


def test_springs_and_rotational_springs_oscillate_at_their_frequency(tmp_path):
    """A body on a translational spring (along a prismatic joint) and one on a
    rotational spring at a revolute joint, started moving: x = v0/w sin(w t) with
    w = sqrt(k/m), and theta = w0/w sin(w t) with w = sqrt(k/J)."""
    import bezbeam

    path = tmp_path / "oscillators.toml"
    path.write_text(OSCILLATORS)
    solution = bezbeam.simulate(bezbeam.load(path))
    assert solution.ok and solution.constraint_drift < 1e-10
    t = solution.t
    w = math.sqrt(200.0 / 2.0)
    x = solution.bodies["slider"][:, 0] - 1.0
    np.testing.assert_allclose(x, 0.3 / w * np.sin(w * t), rtol=0, atol=2e-5 * 0.3 / w)
    np.testing.assert_allclose(solution.bodies["slider"][:, 1], 0.0, atol=1e-12)
    w = math.sqrt(8.0 / 0.02)
    angle = solution.bodies["wheel"][:, 2]
    np.testing.assert_allclose(angle, 0.5 / w * np.sin(w * t), rtol=0, atol=2e-4 * 0.5 / w)


PENDULUM_BODY = (
    standby_beam(-2.0)
    + table("body", name="bob", mass=1.0, inertia=0.01, center=[0.5, 0.0])
    + table("joint", name="pivot", type="revolute", connects=["ground", "bob"], at=[0.0, 0.0])
    + """[[load]]
type = "gravity"
[analysis]
t_end = 0.2
dt = 1e-3
rho_inf = 1.0
[output]
every = 1
"""
)


def test_joint_reactions_of_a_body_pendulum(tmp_path):
    """reactions.csv: released from rest horizontally, the pivot holds the body with
    F_y = m g (1 - m d^2 / J_O), F_x = 0 (Newton-Euler at t = 0); later, the force is
    Newton's m a - m g with a the centre's acceleration (second differences of x, y)."""
    path = tmp_path / "pendulum.toml"
    path.write_text(PENDULUM_BODY)
    out = tmp_path / "out"
    assert main(["run", str(path), "-q", "--no-vtk", "-o", str(out)]) == 0
    rx = read_sensors(out / "reactions.csv")
    assert set(rx) == {"t", "pivot_Fx", "pivot_Fy"}
    m, d, g = 1.0, 0.5, 9.81
    j_o = 0.01 + m * d * d
    assert rx["pivot_Fx"][0] == pytest.approx(0.0, abs=1e-10)
    assert rx["pivot_Fy"][0] == pytest.approx(m * g * (1 - m * d * d / j_o), rel=1e-12)
    rows = read_sensors(out / "sensors.csv")
    dt = 1e-3
    ax = np.diff(rows["bob_x"], 2) / dt**2
    ay = np.diff(rows["bob_y"], 2) / dt**2
    np.testing.assert_allclose(rx["pivot_Fx"][1:-1], m * ax, rtol=0, atol=1e-4 * m * g)  # (measured 5e-4 N)
    np.testing.assert_allclose(
        rx["pivot_Fy"][1:-1], m * ay + m * g, rtol=0, atol=1e-4 * m * g
    )  # (measured 5e-4 N)


TORQUE = (
    standby_beam(-1.0)
    + "\n"
    + table("body", name="wheel", mass=1.0, inertia=0.02, center=[2.0, 0.0])
    + table("joint", type="revolute", connects=["ground", "wheel"], at=[2.0, 0.0])
    + """[[load]]
type = "torque"
body = "wheel"
torque = 0.3
time = "%s"
[analysis]
t_end = 0.5
dt = 1e-3
rho_inf = 1.0
[output]
every = 100
"""
)


@pytest.mark.parametrize("time, angle", [("1", lambda t: 15.0 * t**2 / 2), ("t", lambda t: 15.0 * t**3 / 6)])
def test_a_torque_load_turns_a_body(tmp_path, time, angle):
    """J theta'' = tau f(t) about the centre (tau/J = 15): theta = tau/J t^2/2 for a
    constant torque, t^3/6 for f = t; the body stays on its pivot, and the angle converges
    at second order in dt (the rotation is carried on the circle (cos, sin), so even the
    constant torque is not integrated exactly)."""
    import bezbeam

    path = tmp_path / "torque.toml"
    path.write_text(TORQUE % time)
    errors = []
    for dt in (2e-3, 1e-3):
        solution = bezbeam.simulate(bezbeam.load(path).with_overrides(dt=dt))
        assert solution.ok
        theta = solution.bodies["wheel"][:, 2]
        errors.append(float(np.abs(theta - angle(solution.t)).max()))
        np.testing.assert_allclose(solution.bodies["wheel"][:, :2], [[2.0, 0.0]] * len(theta), atol=1e-12)
    assert errors[1] < 2e-5 * angle(0.5)
    assert 3.4 < errors[0] / errors[1] < 4.6, errors  # (measured 3.97 and 3.69)
