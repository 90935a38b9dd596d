"""Rigid bodies, body joints and springs in scenario files (issue 15): parsing, the
round trip through the writer, every error path, the area properties of a ``from``
body against analytic values, and the solver data the study layer builds."""

import math
import tomllib

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.errors import InputError
from bezbeam.io.scenario import parse_scenario
from bezbeam.io.scenario.write import mechanism_toml
from bezbeam.isogeo.area import area_properties
from bezbeam.study.mechanism import AngleTracker, BodyShapes, build_mechanism
from scenario_tables import table

BEAM = """
title = "four-bar"
[geometry]
line = { start = [0.0, 0.1], end = [0.4, 0.1] }
[section]
height = 0.004
width = 0.01
[material]
E = 7e10
nu = 0.33
rho = 2700.0
[mesh]
elements = 4
[analysis]
t_end = 0.01
dt = 0.001
"""

MECHANISM = "\n" + "\n".join(
    [
        table(
            "body",
            name="crank",
            mass=0.2,
            inertia=0.000166,
            center=[0.0, 0.05],
            angle=1.5707963267948966,
            outline=[[-0.005, 0.0], [0.005, 0.0], [0.005, 0.1], [-0.005, 0.1]],
            velocity=[0.1, 0.0],
            angular_velocity=-2.0,
        ),
        table("body", name="wheel", mass=1.0, inertia=0.01, center=[0.6, 0.0], radius=0.05),
        table(
            "joint",
            name="drive",
            type="revolute",
            connects=["ground", "crank"],
            at=[0.0, 0.0],
            angle="where(t < 0.5, pi*(t - 0.5/pi*sin(2*pi*t)), 2*pi*(t - 0.25))",
        ),
        table(
            "joint", type="revolute", connects=["crank", "beam"], at=[0.0, 0.1], stiffness=2.0, damping=0.1
        ),
        table("joint", type="fixed", connects=["beam", "wheel"], at=[0.4, 0.1]),
        table("joint", type="prismatic", connects=["wheel", "ground"], at=[0.6, 0.0], direction=[1.0, 0.0]),
        table(
            "spring",
            connects=["wheel", "ground"],
            at=[[0.6, 0.0], [1.0, 0.0]],
            stiffness=100.0,
            damping=0.5,
            length=0.3,
        ),
        table("load", type="torque", body="crank", torque=0.2, time="sin(t)"),
    ]
)
"""Every kind of body, joint, spring and torque, as a user writes them (the error cases
below edit this text)."""


def scenario(text: str, file: str = "s.toml"):
    return parse_scenario(file, tomllib.loads(text))


def error(text: str) -> str:
    with pytest.raises(InputError) as info:
        scenario(text)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_mechanism_is_parsed_into_specs():
    sc = scenario(BEAM + MECHANISM)
    crank, wheel = sc.bodies
    assert (crank.name, crank.mass, crank.center, crank.angle) == ("crank", 0.2, (0.0, 0.05), math.pi / 2)
    assert crank.velocity == (0.1, 0.0) and crank.angular_velocity == -2.0 and len(crank.outline) == 4
    assert wheel.radius == 0.05 and wheel.outline == ()
    drive, pin, fixed, slider = sc.body_joints
    assert drive.name == "drive" and drive.connects == ("ground", "crank") and drive.angle is not None
    assert drive.angle(1.0) == pytest.approx(2 * math.pi * 0.75)
    assert pin.name == "joint1" and (pin.stiffness, pin.damping) == (2.0, 0.1)
    assert fixed.type == "fixed" and slider.direction == (1.0, 0.0)
    (spring,) = sc.springs
    assert spring.name == "spring0" and spring.length == 0.3 and spring.at == ((0.6, 0.0), (1.0, 0.0))
    (torque,) = sc.loads
    assert (torque.type, torque.body, torque.torque, torque.time["type"]) == (
        "torque",
        "crank",
        0.2,
        "expression",
    )
    assert sc.joints == ()  # no curve joints


def test_writer_round_trip():
    """mechanism_toml writes what the parser reads: the same specs back."""
    sc = scenario(BEAM + MECHANISM)
    torques = tuple(ld for ld in sc.loads if ld.type == "torque")
    text = mechanism_toml(sc.bodies, sc.body_joints, sc.springs, torques)
    again = scenario(BEAM + text)
    assert again.bodies == sc.bodies
    assert again.body_joints == sc.body_joints
    assert again.springs == sc.springs
    assert again.loads[0].body == "crank" and again.loads[0].time["f"] == sc.loads[0].time["f"]


def _rectangle(x0, y0, a, b):
    corners = [(x0, y0), (x0 + a, y0), (x0 + a, y0 + b), (x0, y0 + b), (x0, y0)]
    pts = [corners[0]]
    for p, q in zip(corners[:-1], corners[1:]):
        p, q = np.array(p), np.array(q)
        pts += [tuple(p + (q - p) / 3), tuple(p + 2 * (q - p) / 3), tuple(q)]
    return np.array(pts)


def _circle(cx, cy, r, n=8, clockwise=False):
    """A circle of ``n`` cubic arcs (handles 4/3 tan(theta/4))."""
    theta = 2 * np.pi / n
    k = 4 / 3 * math.tan(theta / 4)
    pts = []
    for i in range(n):
        a0, a1 = i * theta, (i + 1) * theta
        p0 = np.array([math.cos(a0), math.sin(a0)])
        p3 = np.array([math.cos(a1), math.sin(a1)])
        t0, t3 = np.array([-p0[1], p0[0]]), np.array([-p3[1], p3[0]])
        seg = [p0, p0 + k * t0, p3 - k * t3, p3]
        pts += seg[: 3 if i < n - 1 else 4]
    pts = np.array(pts) * r + [cx, cy]
    return pts[::-1] if clockwise else pts


def test_area_properties_of_a_rectangle_and_a_circle():
    a, b = 0.3, 0.12
    p = area_properties(_rectangle(5.0, -2.0, a, b))  # far from the origin
    assert p.area == pytest.approx(a * b, rel=1e-14)
    np.testing.assert_allclose(p.centroid, (5.0 + a / 2, -2.0 + b / 2), rtol=0, atol=1e-14)
    assert p.polar == pytest.approx(a * b * (a * a + b * b) / 12, rel=1e-12)
    r = 0.07
    c = area_properties(_circle(0.2, 0.3, r, clockwise=True))  # either direction
    # 8 cubic arcs: radial deviation 4e-6 r, so area and moment within ~1e-5
    assert c.area == pytest.approx(math.pi * r * r, rel=2e-5)
    np.testing.assert_allclose(c.centroid, (0.2, 0.3), rtol=0, atol=1e-15)
    assert c.polar == pytest.approx(math.pi * r**4 / 2, rel=4e-5)
    fine = area_properties(_circle(0.0, 0.0, r, n=64))  # the error falls as n^-6
    assert fine.polar == pytest.approx(math.pi * r**4 / 2, rel=1e-10)


def _curves(*pairs):
    out = "[geometry]\n"
    for name, pts in pairs:
        out += f'[[geometry.curve]]\nname = "{name}"\nbezier = {np.asarray(pts).tolist()}\n'
    return out


def _drawing(body_table: str) -> str:
    plate = _rectangle(0.4, 0.0, 0.2, 0.1)
    wheel = _circle(1.0, 0.5, 0.05)
    line = np.array([[0.0, 0.0], [0.4 / 3, 0.0], [0.8 / 3, 0.0], [0.4, 0.0]])
    rest = BEAM.split("[section]", 1)[1].replace("elements = 4", "elements = 16")
    return _curves(("arm", line), ("plate", plate), ("wheel", wheel)) + "[section]" + rest + body_table


def test_from_curve_body_weighs_its_plate():
    sc = scenario(_drawing('[[body]]\nname = "p"\nfrom = "plate"\njoints = "revolute"\n'))
    (p,) = sc.bodies
    density = 2700.0 * 0.01
    assert p.mass == pytest.approx(density * 0.02, rel=1e-14)
    assert p.inertia == pytest.approx(density * 0.02 * (0.04 + 0.01) / 12, rel=1e-12)
    np.testing.assert_allclose(p.center, (0.5, 0.05), atol=1e-14)
    assert sc.curve_names == ("arm", "wheel")  # the plate is no beam
    assert p.source == "plate" and len(p.outline) == 4 * 16
    mech = build_mechanism(sc, _reference(sc))
    (joint,) = mech.joints  # the arm's end at (0.4, 0) is on the contour
    assert joint.kind == "revolute" and joint.a.kind == "node" and joint.b.body == 0
    assert joint.a.point == pytest.approx((0.4, 0.0))
    w = scenario(_drawing('[[body]]\nname = "w"\nfrom = "wheel"\n')).bodies[0]
    r = 0.05
    assert w.mass == pytest.approx(density * math.pi * r * r, rel=2e-5)
    assert w.inertia == pytest.approx(density * math.pi * r**4 / 2, rel=4e-5)


def _reference(sc):
    from bezbeam.isogeo import as_chain, mesh_chains

    return mesh_chains([as_chain(c) for c in sc.curves], elements=sc.elements, continuity=sc.continuity)


def test_build_mechanism_attachments():
    sc = scenario(BEAM + MECHANISM)
    reference = _reference(sc)
    mech = build_mechanism(sc, reference)
    assert [b.name for b in mech.bodies] == ["crank", "wheel"]
    drive, pin, fixed, slider = mech.joints
    assert drive.a.kind == "ground" and drive.b.kind == "body" and drive.b.body == 0
    assert pin.b.kind == "node" and pin.b.node == 0
    assert fixed.a.kind == "node" and fixed.a.node == reference.nearest_node((0.4, 0.1))
    (spring,) = mech.springs
    assert spring.a.body == 1 and spring.b.kind == "ground" and spring.b.point == (1.0, 0.0)
    bad = MECHANISM.replace("at = [0.0, 0.1]\nstiffness", "at = [0.05, 0.1]\nstiffness")
    sc = scenario(BEAM + bad)
    with pytest.raises(InputError, match=r"joint\[1\]\.at: no beam node at \[0\.05, 0\.1\]"):
        build_mechanism(sc, _reference(sc))


def test_body_shapes_move_with_the_state_and_angles_unwrap():
    sc = scenario(BEAM + MECHANISM)
    mech = build_mechanism(sc, _reference(sc))
    shapes = BodyShapes(mech.bodies, offset=3, size=0.4)
    q0 = np.zeros(3 + 8)
    for b, spec in enumerate(sc.bodies):
        q0[3 + 4 * b : 7 + 4 * b] = [*spec.center, math.cos(spec.angle), math.sin(spec.angle)]
    pts, cells, ids = shapes.polygons(q0)
    np.testing.assert_allclose(pts[cells[0]], sc.bodies[0].outline, atol=1e-15)  # the reference outline
    assert np.allclose(np.linalg.norm(pts[cells[1]] - (0.6, 0.0), axis=1), 0.05)
    assert list(ids) == [0, 1]
    tracker = AngleTracker(shapes)
    angles = []
    for k in range(1, 40):  # crank turned by 0.3 rad a step: several turns
        q = q0.copy()
        theta = math.pi / 2 + 0.3 * k
        q[3:7] = [1.0, 2.0, math.cos(theta), math.sin(theta)]
        angles.append(tracker.columns(q)["crank_angle"])
        if k == 1:
            pts, cells, _ = shapes.polygons(q)
            local = np.array(sc.bodies[0].outline[0]) - (0.0, 0.05)
            d = 0.3  # turned by 0.3 from the reference
            expect = (1.0, 2.0) + np.array([[math.cos(d), -math.sin(d)], [math.sin(d), math.cos(d)]]) @ local
            np.testing.assert_allclose(pts[0], expect, atol=1e-14)
    np.testing.assert_allclose(angles, math.pi / 2 + 0.3 * np.arange(1, 40), atol=1e-12)


ERRORS = [
    (
        MECHANISM.replace('connects = ["crank", "beam"]', 'connects = ["crnk", "beam"]'),
        r"joint\[1\]\.connects\[0\]: no body named 'crnk' \(did you mean 'crank'\?\)",
    ),
    (
        MECHANISM.replace(
            'connects = ["wheel", "ground"]\nat = [0.6', 'connects = ["ground", "ground"]\nat = [0.6'
        ),
        r"joint\[3\]\.connects: both sides of the joint are ground",
    ),
    (
        MECHANISM.replace('connects = ["crank", "beam"]', 'connects = ["beam", "beam"]'),
        r"joint\[1\]\.connects: a joint of two beams is a curve joint",
    ),
    (
        MECHANISM.replace('connects = ["crank", "beam"]', 'connects = ["crank", "crank"]'),
        r"both sides of the joint are body 'crank'",
    ),
    (MECHANISM.replace('name = "wheel"', 'name = "crank"'), r"body\[1\]\.name: a second body named 'crank'"),
    (MECHANISM.replace('name = "wheel"', 'name = "ground"'), r"body\[1\]\.name: 'ground' names a joint side"),
    (
        MECHANISM
        + '[[joint]]\nname = "drive"\ntype = "fixed"\nconnects = ["crank", "wheel"]\nat = [0.0, 0.0]\n',
        r"joint\[4\]\.name: a second joint named 'drive'",
    ),
    (
        MECHANISM.replace('name = "wheel"', 'name = "a,b"'),
        r"body\[1\]\.name: 'a,b': a name is one line without commas",
    ),
    (MECHANISM.replace("mass = 1.0\n", ""), r"body\[1\]: missing key 'mass'"),
    (MECHANISM.replace("mass = 1.0\n", "mass = 0.0\n"), r"body\[1\]\.mass: must be positive"),
    (MECHANISM.replace("inertia = 0.01\n", ""), r"body\[1\]: missing key 'inertia'"),
    (MECHANISM.replace("center = [0.6, 0.0]\n", ""), r"body\[1\]: missing key 'center'"),
    (
        MECHANISM.replace("radius = 0.05", "radius = 0.05\noutline = [[0, 0], [1, 0], [0, 1]]"),
        r"body\[1\]\.radius: give either outline or radius",
    ),
    (
        MECHANISM.replace("outline = [[-0.005, 0.0], [0.005, 0.0], ", "outline = ["),
        r"body\[0\]\.outline: a closed polygon needs at least 3 points",
    ),
    (
        MECHANISM.replace("radius = 0.05", 'joints = "fixed"'),
        r"body\[1\]\.joints: applies to a body made of a curve",
    ),
    (MECHANISM.replace("2*pi*(t - 0.25))", "2*pi*(t - 0.25)) + 0.1"), r"joint\[0\]\.angle: is 0\.1 at t = 0"),
    (
        MECHANISM.replace('connects = ["ground", "crank"]', 'connects = ["wheel", "crank"]'),
        r"joint\[0\]\.angle: a driven angle needs one side",
    ),
    (
        MECHANISM.replace("stiffness = 2.0", "stiffness = -2.0"),
        r"joint\[1\]\.stiffness: must not be negative",
    ),
    (
        MECHANISM.replace("at = [0.4, 0.1]", "at = [0.4, 0.1]\ndirection = [1.0, 0.0]"),
        r"joint\[2\]\.direction: only a prismatic joint has a direction",
    ),
    (
        MECHANISM.replace("at = [0.4, 0.1]", "at = [0.4, 0.1]\ndamping = 1.0"),
        r"joint\[2\]\.damping: belongs to a revolute joint",
    ),
    (
        MECHANISM.replace("direction = [1.0, 0.0]", "direction = [0.0, 0.0]"),
        r"joint\[3\]\.direction: a prismatic joint needs a direction of nonzero",
    ),
    (MECHANISM.replace("direction = [1.0, 0.0]\n", ""), r"joint\[3\]: missing key 'direction'"),
    (
        MECHANISM.replace('type = "prismatic"', 'type = "slider"'),
        r"joint\[3\]\.type: must be one of revolute, prismatic, fixed",
    ),
    (
        MECHANISM.replace(
            'connects = ["wheel", "ground"]\nat = [[', 'connects = ["ground", "ground"]\nat = [['
        ),
        r"spring\[0\]\.connects: both sides of the spring are ground",
    ),
    (
        MECHANISM.replace("at = [[0.6, 0.0], [1.0, 0.0]]", "at = [0.6, 0.0]"),
        r"spring\[0\]\.at: must be two points",
    ),
    (
        MECHANISM.replace("at = [[0.6, 0.0], [1.0, 0.0]]", "at = [[0.6, 0.0], [0.6, 0.0]]").replace(
            "length = 0.3\n", ""
        ),
        r"spring\[0\]\.at: the two points coincide",
    ),
    (MECHANISM.replace("stiffness = 100.0\n", ""), r"spring\[0\]: missing key 'stiffness'"),
    (
        MECHANISM.replace('body = "crank"', 'body = "crankk"'),
        r"load\[0\]\.body: no body named 'crankk' \(did you mean 'crank'\?\)",
    ),
    (MECHANISM.replace("torque = 0.2\n", ""), r"load\[0\]: missing key 'torque'"),
    (
        MECHANISM.replace("torque = 0.2\n", "torque = 0.2\nforce = [1.0, 0.0]\n"),
        r"load\[0\]\.force: a torque load takes body and torque",
    ),
    (
        MECHANISM + '[[load]]\ntype = "point"\nat = "end"\nforce = [1.0, 0.0]\nbody = "crank"\n',
        r"load\[1\]\.body: belongs to a torque load",
    ),
    ('[[joint]]\nat = [0.4, 0.1]\nname = "x"\n', r"joint\[0\]\.name: belongs to a joint with connects"),
    (
        '[[joint]]\nat = [0.4, 0.1]\ntype = "prismatic"\n',
        r"joint\[0\]\.type: a prismatic joint joins two sides",
    ),
]


@pytest.mark.parametrize("text, expected", ERRORS)
def test_errors_name_the_file_and_key(text, expected):
    message = error(BEAM + text)
    assert message.startswith("s.toml: ")
    assert __import__("re").search(expected, message), message


FROM_ERRORS = [
    (
        '[[body]]\nname = "p"\nfrom = "plat"\n',
        r"body\[0\]\.from: no curve named 'plat' \(did you mean 'plate'\?\)",
    ),
    ('[[body]]\nname = "p"\nfrom = "arm"\n', r"body\[0\]\.from: curve 'arm' is not closed"),
    (
        '[[body]]\nname = "p"\nfrom = "plate"\nmass = 1.0\n',
        r"body\[0\]\.mass: a body made of a curve .* takes its mass from the contour",
    ),
    (
        '[[body]]\nname = "p"\nfrom = "plate"\n[[body]]\nname = "q"\nfrom = "plate"\n',
        r"body\[1\]\.from: curve 'plate' is already body 'p'",
    ),
    (
        '[[body]]\nname = "p"\nfrom = "plate"\njoints = "pin"\n',
        r"body\[0\]\.joints: must be one of revolute, fixed",
    ),
    (
        '[[load]]\ntype = "distributed"\nq = [0.0, -1.0]\ncurve = "plate"\n[[body]]\nname = "p"\nfrom = "plate"\n',
        r"load\[0\]\.curve: no curve named 'plate'",
    ),
]


@pytest.mark.parametrize("text, expected", FROM_ERRORS)
def test_from_errors(text, expected):
    message = error(_drawing(text))
    assert __import__("re").search(expected, message), message


def test_from_needs_width_and_rho_and_leaves_a_beam():
    text = _drawing('[[body]]\nname = "p"\nfrom = "plate"\n')
    text = text.replace("height = 0.004\nwidth = 0.01", "area = 4e-5\ninertia = 5e-11")
    assert "body[0].from: a body made of a curve weighs" in error(text)
    only = _curves(("plate", _rectangle(0, 0, 1, 1))) + "[section]" + BEAM.split("[section]", 1)[1]
    assert "every curve of the geometry is a body" in error(only + '[[body]]\nname = "p"\nfrom = "plate"\n')
    sc = scenario(_drawing('[[body]]\nname = "p"\nfrom = "plate"\njoints = "fixed"\n'))
    moved = sc.bodies[0]
    # a contour no beam touches: the joints key is an error when the mesh is known
    sc2 = scenario(
        _drawing(
            '[[body]]\nname = "w"\nfrom = "wheel"\njoints = "fixed"\n[[body]]\nname = "p"\nfrom = "plate"\n'
        )
    )
    with pytest.raises(
        InputError, match=r"body\[0\]\.joints: no beam end touches the contour of curve 'wheel'"
    ):
        build_mechanism(sc2, _reference(sc2))
    assert moved.joints == "fixed"


def test_curve_joints_keep_working_and_take_the_body_words():
    corner = (
        """
[geometry]
[[geometry.curve]]
name = "a"
bezier = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0]]
[[geometry.curve]]
name = "b"
bezier = [[0.3, 0.0], [0.3, 0.1], [0.3, 0.2], [0.3, 0.3]]
"""
        + "[section]"
        + BEAM.split("[section]", 1)[1]
    )
    for word, kind in (("pin", "pin"), ("revolute", "pin"), ("rigid", "rigid"), ("fixed", "rigid")):
        sc = scenario(corner + f'[[joint]]\nat = [0.3, 0.0]\ntype = "{word}"\n')
        assert [(j.at, j.type) for j in sc.joints] == [((0.3, 0.0), kind)]
    sc = scenario(
        corner
        + MECHANISM.split("[[joint]]")[0]
        + '[[joint]]\nat = [0.3, 0.3]\ntype = "fixed"\nconnects = ["beam", "wheel"]\n[[joint]]\nat = [0.1, 0.0]\n'
    )
    assert len(sc.body_joints) == 1 and sc.joints[0].key == "joint[1]"
    from bezbeam.study.build import find_joints

    with pytest.raises(InputError, match=r"joint\[1\]\.at: no two curves meet at \[0\.1, 0\.0\]"):
        find_joints(sc, _reference(sc))


def test_cli_reports_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(BEAM + MECHANISM.replace('body = "crank"', 'body = "nobody"'))
    assert main(["run", str(bad), "-q", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "load[0].body" in err and str(bad) in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_overrides_keep_the_bodies_made_of_curves():
    """with_overrides parses the document again from the drawing's curves (not from the
    beams that stayed after from = took its curve)."""
    sc = scenario(_drawing('[[body]]\nname = "p"\nfrom = "plate"\n'))
    again = sc.with_overrides(t_end=0.005, elements=20)
    assert again.bodies == sc.bodies and again.curve_names == ("arm", "wheel") and again.elements == 20


def test_writer_round_trip_of_bodies_made_of_curves():
    sc = scenario(
        _drawing('[[body]]\nname = "p"\nfrom = "plate"\njoints = "fixed"\nangular_velocity = 2.0\n')
    )
    text = mechanism_toml(sc.bodies, sc.body_joints, sc.springs)
    assert 'from = "plate"' in text and "mass" not in text
    again = scenario(_drawing(text))
    assert again.bodies == sc.bodies and again.curve_names == sc.curve_names


def test_info_lists_the_bodies_and_joints_of_a_scenario(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(BEAM + MECHANISM)
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert "bodies: 2" in out and "crank: mass 0.2 kg, inertia 0.000166 kg m^2" in out
    assert "joints: 4" in out and "drive: revolute ground - crank at (0, 0) driven" in out
    assert "joint1: revolute crank - beam at (0, 0.1), spring 2 N m/rad, damper 0.1 N m s/rad" in out
    assert "joint3: prismatic wheel - ground at (0.6, 0) along (1, 0)" in out
    assert "springs: 1" in out and "spring0: wheel - ground, 100 N/m, 0.5 N s/m" in out


def test_bodies_beyond_the_limit_are_refused():
    from bezbeam import vocabulary as V

    many = "".join(
        f'[[body]]\nname = "b{i}"\nmass = 1.0\ninertia = 1.0\ncenter = [0.0, 0.0]\n'
        for i in range(V.MAX_BODIES + 1)
    )
    assert "body: 1,001 entries, more than the limit of 1,000" in error(BEAM + many)
