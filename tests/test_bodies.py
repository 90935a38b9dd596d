"""Rigid bodies and joints (issue 15): natural coordinates, linear and quadratic joint
rows, index-3 generalized-alpha with multipliers, statics and modes; against analytic
solutions, solve_ivp, the point-mass model of mass.py, energy conservation and the
second-order rate of the method."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.sparse as sp

from bezbeam.formula import parse_formula
from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.bodies import BodyJoint, BodyTorque, RigidBody
from bezbeam.solver.dynamics import generalized_alpha, make_engine
from bezbeam.solver.dynamics.compiled.layout import unsupported
from bezbeam.solver.loads import Gravity
from bezbeam.solver.mass import PointMass
from bezbeam.solver.modes import solve_modes
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.section import Material, Section
from bezbeam.solver.static import solve_static
from mechanism_parts import at_body, at_node, ground, mechanism

STEEL = Section.rectangle(0.01, 0.01, Material(2.1e11, 0.3, 7800.0))
G = 9.81


def held_beam():
    """A short beam held at both ends, far away: the bodies move alone."""
    return mesh_chain(chain_from_line([5.0, 0.0], [5.1, 0.0]), elements=1)


HELD = [Support(0, "fixed"), Support(1, "fixed")]


def bodies_only(bodies, joints=(), loads=(), torques=()):
    return mechanism(
        held_beam(), STEEL, supports=HELD, loads=loads, bodies=bodies, joints=joints, torques=torques
    )


def angle(q, body=-1):
    i = len(q) + 4 * body
    return math.atan2(q[i + 3], q[i + 2])


def pivot(point=(0.0, 0.0), body=0, **kw):
    return BodyJoint("pivot", "revolute", ground(point), at_body(body, point), **kw)


def run(problem, t_end, dt, rho_inf=0.8):
    return list(generalized_alpha(problem, t_end, dt, rho_inf=rho_inf, engine="numpy"))


def test_beam_only_problem_is_unchanged():
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=3)
    p = Problem(ref, "bezier", STEEL, "structural", {}, [Support(0, "clamp")], [])
    assert p.ndof == p.mesh.ndof and p.q0 is p.mesh.q0 and p.quadratic.count == 0
    assert p.newton_map is p.mesh.nets_map and p.size == float(p.mesh.lengths.sum())


def test_attachment_maps_are_the_body_kinematics(rng):
    body = RigidBody("b", 1.0, 0.1, (0.3, -0.2), angle=0.7)
    p = bodies_only([body])
    point = (0.5, 0.1)
    D, d = p.attachment_point(at_body(0, point))
    E, e = p.attachment_rotation(at_body(0, point))
    assert np.allclose(D @ p.q0 + d, point, atol=1e-15)  # the point sits there at the reference
    q = p.q0.copy()
    x, y, th = 1.2, 0.4, -2.1
    q[-4:] = x, y, math.cos(th), math.sin(th)
    local = np.array(point) - body.position
    turned = np.array([[math.cos(th - 0.7), -math.sin(th - 0.7)], [math.sin(th - 0.7), math.cos(th - 0.7)]])
    assert np.allclose(D @ q + d, np.array([x, y]) + turned @ local, atol=1e-14)
    assert np.allclose(E @ q + e, [math.cos(th), math.sin(th)])
    Dg, dg = p.attachment_point(ground(point))
    assert Dg.nnz == 0 and np.allclose(dg, point)
    # a node: its point operator; its rotation the section director r_y
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 1.0]), elements=2)
    for element in ("bezier", "ancf"):
        pb = mechanism(ref, STEEL, element=element, bodies=[body])
        Dn, _ = pb.attachment_point(at_node(2, (1.0, 1.0)))
        En, _ = pb.attachment_rotation(at_node(2, (1.0, 1.0)))
        assert Dn.shape == (2, pb.ndof) and np.allclose(Dn @ pb.q0, [1.0, 1.0])
        assert np.allclose(En @ pb.q0, [-math.sqrt(0.5), math.sqrt(0.5)])


def test_free_fall_is_a_parabola_and_the_spin_converges_at_second_order():
    errors = []
    for dt in (1e-2, 5e-3):
        body = RigidBody("b", 2.0, 0.05, (0.1, 0.2), angle=0.3, velocity=(1.0, 2.0), angular_velocity=5.0)
        states = run(bodies_only([body], loads=[Gravity((0.0, -G))]), 1.0, dt)
        t = np.array([s.t for s in states])
        q = np.array([s.q[-4:] for s in states])
        assert np.abs(q[:, 0] - (0.1 + t)).max() < 1e-13
        assert np.abs(q[:, 1] - (0.2 + 2 * t - 0.5 * G * t * t)).max() < 1e-13
        assert max(s.constraint_error for s in states) < 1e-11  # |e| = 1 held
        theta = np.unwrap(np.arctan2(q[:, 3], q[:, 2]))
        errors.append(np.abs(theta - 0.3 - 5.0 * t).max())
    assert errors[0] < 2e-3 and 3.6 < errors[0] / errors[1] < 4.4


def pendulum(angle0=0.0):
    """A bar of 0.5 m, 1 kg, on a pivot at its end, its centre 0.25 m off."""
    body = RigidBody(
        "bar", 1.0, 0.5**2 / 12, (0.25 * math.cos(angle0), 0.25 * math.sin(angle0)), angle=angle0
    )
    return bodies_only([body], [pivot()], [Gravity((0.0, -G))])


def test_rigid_pendulum_against_solve_ivp_at_second_order():
    m, d = 1.0, 0.25
    JO = 0.5**2 / 12 + m * d * d
    ref = scipy.integrate.solve_ivp(
        lambda t, y: [y[1], -m * G * d * math.cos(y[0]) / JO],
        (0, 1),
        [0, 0],
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    errors = []
    for dt in (4e-3, 2e-3, 1e-3):
        states = run(pendulum(), 1.0, dt)
        t = np.array([s.t for s in states])
        theta = np.unwrap([angle(s.q) for s in states])
        errors.append(np.abs(theta - ref.sol(t)[0]).max())
        assert max(s.constraint_error for s in states) < 1e-11
        assert states[-1].multipliers is not None and states[-1].multipliers.shape == (1,)
    assert errors[-1] < 1e-4  # released horizontally: a swing of 180 degrees
    assert all(3.6 < a / b < 4.4 for a, b in zip(errors, errors[1:]))


def double_pendulum(elements=8, element="bezier"):
    upper = RigidBody("upper", 1.0, 0.5**2 / 12, (0.25, 0.0))
    ref = mesh_chain(chain_from_line([0.5, 0.0], [1.5, 0.0]), elements=elements)
    joints = [
        pivot(),
        BodyJoint(
            "elbow",
            "revolute",
            at_body(0, (0.5, 0.0)),
            at_node(0, (0.5, 0.0)),
        ),
    ]
    return mechanism(ref, STEEL, element=element, loads=[Gravity((0.0, -G))], bodies=[upper], joints=joints)


def test_double_pendulum_conserves_energy_with_rho_one():
    errors = []
    for dt in (2e-3, 1e-3):
        p = double_pendulum()
        states = run(p, 0.4, dt, rho_inf=1.0)
        total = np.array([p.energies(s.q, s.v)["total"] for s in states])
        swing = max(abs(p.energies(s.q, s.v)["kinetic"]) for s in states)
        assert max(s.constraint_error for s in states) < 1e-10
        errors.append(np.abs(total - total[0]).max() / swing)
    assert errors[-1] < 1e-4 and errors[0] / errors[1] > 3.0


def test_hanging_body_turned_by_a_torque_in_statics():
    m, J, d, tau = 1.5, 0.02, 0.3, 2.0
    body = RigidBody("b", m, J, (0.0, -d), angle=-math.pi / 2)
    p = bodies_only([body], [pivot()], [Gravity((0.0, -G))], [BodyTorque(0, tau)])
    states = list(solve_static(p, steps=4))
    q = states[-1].q
    phi = angle(q) + math.pi / 2  # from hanging straight down
    assert phi == pytest.approx(math.asin(tau / (m * G * d)), abs=1e-12)
    assert np.allclose(q[-4:-2], d * np.array([math.sin(phi), -math.cos(phi)]), atol=1e-12)


def test_rigid_pendulum_mode():
    m, J, d = 1.5, 0.02, 0.3
    body = RigidBody("b", m, J, (0.0, -d), angle=-math.pi / 2)
    p = bodies_only([body], [pivot()], [Gravity((0.0, -G))])
    modes = solve_modes(p, 1, q=p.q0.copy())  # about the loaded reference (it hangs in equilibrium)
    assert modes.omega[0] == pytest.approx(math.sqrt(m * G * d / (J + m * d * d)), rel=1e-12)


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_body_fixed_at_a_beam_end_is_the_point_mass(element):
    """The body's mass and inertia on its own coordinates, tied by a fixed joint (linear
    position rows, the quadratic section alignment, |e| = 1) against PointMass of mass.py
    on the node's own coordinates: two independent models."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=8)
    end = 8
    pm = Problem(
        ref, element, STEEL, "structural", {}, [Support(0, "clamp")], [], masses=[PointMass(end, 0.5, 0.01)]
    )
    tip = RigidBody("tip", 0.5, 0.01, (1.0, 0.0))
    joint = BodyJoint("weld", "fixed", at_node(end, (1.0, 0.0)), at_body(0, (1.0, 0.0)))
    pb = mechanism(ref, STEEL, element=element, supports=[Support(0, "clamp")], bodies=[tip], joints=[joint])
    assert pb.quadratic.names == ["tip.unit", "weld.alignment"]
    a, b = solve_modes(pm, 6).omega, solve_modes(pb, 6).omega
    # the point mass also gives inertia to the director's stretch (stiff: the section
    # penalty), the body does not: equal to the eigen solver's accuracy of the stiff beam
    assert np.allclose(a, b, rtol=2e-6)


def test_torque_spins_a_free_body_up():
    J, tau = 0.05, 0.2
    errors = []
    for dt in (1e-2, 5e-3):
        body = RigidBody("b", 2.0, J, (0.1, 0.2), angle=0.3)
        states = run(bodies_only([body], torques=[BodyTorque(0, tau)]), 1.0, dt)
        t = np.array([s.t for s in states])
        theta = np.unwrap([angle(s.q) for s in states])
        errors.append(np.abs(theta - 0.3 - tau * t * t / (2 * J)).max())
        assert np.abs(np.array([s.q[-4:-2] for s in states]) - [0.1, 0.2]).max() == 0.0
    assert errors[0] < 1e-3 and 3.6 < errors[0] / errors[1] < 4.4


def test_driven_crank_follows_its_drive_exactly():
    phi = parse_formula("where(t < 0.5, pi*(t - 0.5/pi*sin(2*pi*t)), 2*pi*(t - 0.25))")
    crank = RigidBody("crank", 0.2, 0.2 * 0.1**2 / 12, (0.0, 0.05), angle=math.pi / 2)
    p = bodies_only([crank], [pivot(angle=phi)], [Gravity((0.0, -G))])
    assert p.quadratic.count == 0  # its rotation is prescribed: |e| = 1 is dropped
    for s in run(p, 1.0, 1e-2):
        th, rate = math.pi / 2 + phi(s.t), phi.derivatives(s.t)[1]
        expected = [0.05 * math.cos(th), 0.05 * math.sin(th), math.cos(th), math.sin(th)]
        assert np.allclose(s.q[-4:], expected, atol=1e-15, rtol=0)
        assert np.allclose(s.v[-2:], rate * np.array([-math.sin(th), math.cos(th)]), atol=1e-13, rtol=0)


def four_bar(elements=4, element="bezier"):
    phi = parse_formula("where(t < 0.5, pi*(t - 0.5/pi*sin(2*pi*t)), 2*pi*(t - 0.25))")
    xc = (9.6 + math.sqrt(5.12)) / 34
    B, C, O4 = (0.0, 0.1), (xc, 4 * xc - 1.1), (0.4, 0.0)
    ref = mesh_chain(chain_from_line(list(B), list(C)), elements=elements)
    crank = RigidBody("crank", 0.2, 0.2 * 0.1**2 / 12, (0.0, 0.05), angle=math.pi / 2)
    rocker = RigidBody(
        "rocker", 0.3, 0.3 * 0.3**2 / 12, ((O4[0] + C[0]) / 2, C[1] / 2), angle=math.atan2(C[1], C[0] - O4[0])
    )
    joints = [
        pivot(angle=phi),
        BodyJoint("B", "revolute", at_body(0, B), at_node(0, B)),
        BodyJoint("C", "revolute", at_node(elements, C), at_body(1, C)),
        BodyJoint("O4", "revolute", at_body(1, O4), ground(O4)),
    ]
    section = Section.rectangle(0.004, 0.01, Material(7e10, 0.33, 2700.0))
    return mechanism(
        ref, section, element=element, loads=[Gravity((0.0, -G))], bodies=[crank, rocker], joints=joints
    )


def test_four_bar_holds_its_loop():
    p = four_bar()
    assert unsupported(p) is None  # the compiled engine runs it too (test_compiled_bodies.py)
    assert make_engine(p, "auto").name == "compiled"
    states = run(p, 0.1, 1e-3)
    assert max(s.constraint_error for s in states) < 1e-11
    C = p.positions(states[-1].q, [p.sensor("C", "end")])[0]
    D, d = p.attachment_point(at_body(1, (0.4, 0.0)))
    assert np.allclose(D @ states[-1].q + d, [0.4, 0.0], atol=1e-12)  # the rocker's pivot
    assert abs(np.linalg.norm(C - [0.4, 0.0]) - 0.3) < 1e-12  # C on the rocker's circle


def slider_crank(elements=4, element="bezier"):
    """The slider-crank of the mechanisms (issue 15): a crank turned by 0.2 N m, a
    flexible rod, a slider on a prismatic joint to ground; no gravity."""
    section = Section(EA=5.654867e6, kGA=1.927795e6, EI=12.72345, rhoA=0.2225190, rhoI=5.006678e-7)
    O, A = (-0.15, 0.0), (-0.15, 0.15)
    S = (-0.15 + math.sqrt(0.0675), 0.0)
    ref = mesh_chain(chain_from_line(list(A), list(S)), elements=elements)
    crank = RigidBody("crank", 0.1, 0.1 * 0.15**2 / 12, (-0.15, 0.075), angle=math.pi / 2)
    slider = RigidBody("slider", 0.03337785, 1e-6, S)
    joints = [
        pivot(O),
        BodyJoint("A", "revolute", at_body(0, A), at_node(0, A)),
        BodyJoint("S", "revolute", at_node(elements, S), at_body(1, S)),
        BodyJoint("guide", "prismatic", ground(S), at_body(1, S), direction=(1.0, 0.0)),
    ]
    return mechanism(
        ref, section, element=element, bodies=[crank, slider], joints=joints, torques=[BodyTorque(0, 0.2)]
    )


def test_slider_is_held_on_its_line_and_the_crank_turns():
    p = slider_crank()
    assert p.quadratic.names == ["crank.unit"]  # the slider's rotation is held linearly
    states = run(p, 0.05, 1e-4)
    q = states[-1].q
    assert q[-3] == pytest.approx(0.0, abs=1e-14) and angle(q) == pytest.approx(0.0, abs=1e-14)
    assert angle(q, -2) > math.pi / 2 + 0.05  # the torque turns the crank counter-clockwise
    assert max(s.constraint_error for s in states) < 1e-11


def test_joints_it_cannot_hold_say_so():
    body = RigidBody("b", 1.0, 0.1, (0.0, 0.0))
    other = RigidBody("c", 1.0, 0.1, (1.0, 0.0))
    bad = [
        (
            BodyJoint(
                "x",
                "revolute",
                at_body(0, (0, 0)),
                at_body(1, (0, 0)),
                angle=parse_formula("t"),
            ),
            "needs ground on one side",
        ),
        (
            BodyJoint("x", "prismatic", ground((0, 0)), at_body(0, (0, 0))),
            "direction",
        ),
        (
            BodyJoint("x", "hinge", ground((0, 0)), at_body(0, (0, 0))),
            "unknown kind",
        ),
        (BodyJoint("x", "fixed", ground((0, 0)), ground((0, 0))), "both sides"),
        (
            BodyJoint("x", "revolute", ground((0, 0)), at_body(5, (0, 0))),
            "no body 5",
        ),
    ]
    for joint, message in bad:
        with pytest.raises(ValueError, match=message):
            bodies_only([body, other], [joint])
    with pytest.raises(ValueError, match="positive mass"):
        bodies_only([RigidBody("z", 0.0, 0.1, (0.0, 0.0))])


def test_prismatic_between_two_bodies_keeps_them_on_the_line():
    """Body b slides along body a's axis (direction turned with a), a swings on a pivot."""
    a = RigidBody("a", 1.0, 0.1, (0.5, 0.0))
    b = RigidBody("b", 0.5, 0.01, (1.0, 0.0))
    joints = [
        pivot(),
        BodyJoint(
            "slide",
            "prismatic",
            at_body(0, (1.0, 0.0)),
            at_body(1, (1.0, 0.0)),
            direction=(1.0, 0.0),
        ),
    ]
    p = bodies_only([a, b], joints, [Gravity((0.0, -G))])
    assert p.quadratic.names == ["a.unit", "slide.slide"]  # b's rotation follows a's linearly
    states = run(p, 0.5, 1e-3)
    q = states[-1].q
    ea = q[-6:-4]
    r = q[-4:-2] - q[-8:-6]  # b's centre from a's
    assert abs(ea[0] * r[1] - ea[1] * r[0]) < 1e-12  # on a's axis
    assert np.allclose(q[-2:], ea, atol=1e-12)  # turned with a
    assert max(s.constraint_error for s in states) < 1e-11
    assert np.linalg.norm(r) > 0.5 + 1e-3  # it slid outwards


def test_bodies_energy_terms():
    body = RigidBody("b", 2.0, 0.05, (0.1, 0.2), angle=0.3, velocity=(1.0, 2.0), angular_velocity=5.0)
    p = bodies_only([body], loads=[Gravity((0.0, -G))])
    e = p.energies(p.q0 + np.r_[np.zeros(p.mesh.ndof), 0.0, 0.5, 0.0, 0.0], p.v0)
    assert e["kinetic"] == pytest.approx(0.5 * 2.0 * 5.0 + 0.5 * 0.05 * 25.0, rel=1e-14)
    assert e["gravitational"] == pytest.approx(2.0 * G * 0.5, rel=1e-14)
    assert sp.issparse(p.M) and p.M.shape == (p.ndof, p.ndof)


def test_spring_dampers_through_the_problem():
    """Spring-dampers (bezbeam.solver.springs) as Problem.internal calls them: a body on a
    vertical spring oscillates at sqrt(k/m); a bar on a pivot with a rotational spring at
    sqrt(k/J_O)."""
    pytest.importorskip("bezbeam.solver.springs")
    from bezbeam.solver.bodies import Spring

    k, m = 200.0, 2.0
    body = RigidBody("b", m, 0.05, (0.0, -0.5))
    spring = Spring("s", ground((0.0, 0.0)), at_body(0, (0.0, -0.5)), k)
    p = mechanism(held_beam(), STEEL, supports=list(HELD), bodies=[body], springs=[spring])
    assert solve_modes(p, 3).omega[-1] == pytest.approx(math.sqrt(k / m), rel=1e-12)
    q0 = p.q0.copy()
    q0[-3] -= 0.1
    states = list(generalized_alpha(p, 1.0, 1e-3, rho_inf=1.0, q0=q0))
    t = np.array([s.t for s in states])
    y = np.array([s.q[-3] for s in states])
    assert np.abs(y - (-0.5 - 0.1 * np.cos(math.sqrt(k / m) * t))).max() < 1e-5
    kr = 3.0
    JO = 0.5**2 / 12 + 0.25**2
    bar = RigidBody("bar", 1.0, 0.5**2 / 12, (0.25, 0.0), angular_velocity=1.0)
    p = bodies_only([bar], [pivot(stiffness=kr)])
    assert solve_modes(p, 1).omega[0] == pytest.approx(math.sqrt(kr / JO), rel=1e-12)
    states = run(p, 1.0, 1e-3, rho_inf=1.0)
    w = math.sqrt(kr / JO)
    t = np.array([s.t for s in states])
    assert np.abs(np.array([angle(s.q) for s in states]) - np.sin(w * t) / w).max() < 5e-6
    energy = [p.energies(s.q, s.v)["total"] for s in states]
    assert np.ptp(energy) < 1e-5 * energy[0]


def test_a_rigid_velocity_field_moves_the_bodies_too():
    from bezbeam.solver.drives import rigid_velocity

    body = RigidBody("b", 1.0, 0.1, (0.3, -0.2), angle=0.7)
    p = bodies_only([body])
    v = rigid_velocity(p.mesh, p.q0, (0.5, -1.0), 2.0, (0.1, 0.1))
    assert np.allclose(v[-4:-2], np.array([0.5, -1.0]) + 2.0 * np.array([0.3, 0.2]))  # v + w J (x - c)
    assert np.allclose(v[-2:], 2.0 * np.array([-math.sin(0.7), math.cos(0.7)]))  # e' = w J e


def test_two_bodies_fixed_together_swing_as_one():
    """A bar and a disc welded (fixed joint) on a pivot: one pendulum of the summed mass
    and inertia about the pivot; the second |e| = 1 is dropped (it follows the first)."""
    bar = RigidBody("bar", 1.0, 0.5**2 / 12, (0.0, -0.25), angle=-math.pi / 2)
    disc = RigidBody("disc", 2.0, 0.5 * 2.0 * 0.1**2, (0.0, -0.5), angle=0.3)
    weld = BodyJoint("weld", "fixed", at_body(0, (0.0, -0.5)), at_body(1, (0.0, -0.5)))
    p = bodies_only([bar, disc], [pivot(), weld], [Gravity((0.0, -G))])
    assert p.quadratic.names == ["bar.unit"]
    JO = 0.5**2 / 12 + 1.0 * 0.25**2 + 0.5 * 2.0 * 0.1**2 + 2.0 * 0.5**2
    omega = math.sqrt((1.0 * 0.25 + 2.0 * 0.5) * G / JO)
    assert solve_modes(p, 1, q=p.q0.copy()).omega[0] == pytest.approx(omega, rel=1e-12)
    states = run(p, 0.2, 1e-3)
    q = states[-1].q
    assert angle(q, -1) - angle(q, -2) == pytest.approx(0.3 + math.pi / 2, abs=1e-12)  # still welded


def test_driven_revolute_on_a_beam_node_is_the_driven_clamp():
    from bezbeam.solver.drives import Motion

    phi = parse_formula("0.5*t**2")
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=4)
    body = RigidBody("tip", 0.1, 1e-3, (1.0, 0.0))
    tip = BodyJoint("tip", "revolute", at_node(4, (1.0, 0.0)), at_body(0, (1.0, 0.0)))
    drive = BodyJoint("hub", "revolute", ground((0.0, 0.0)), at_node(0, (0.0, 0.0)), angle=phi)
    a = mechanism(ref, STEEL, bodies=[body], joints=[drive, tip])
    b = mechanism(ref, STEEL, supports=[Support(0, "clamp", Motion(angle=phi))], bodies=[body], joints=[tip])
    qa = [s.q for s in run(a, 0.1, 1e-2)]
    qb = [s.q for s in run(b, 0.1, 1e-2)]
    assert np.abs(np.array(qa) - np.array(qb)).max() < 1e-12  # the same rows, in another order


def test_prismatic_beam_end_on_ground_slides_with_its_section_held():
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=4)
    guide = BodyJoint(
        "guide",
        "prismatic",
        ground((1.0, 0.0)),
        at_node(4, (1.0, 0.0)),
        direction=(1.0, 0.0),
    )
    for element in ("bezier", "ancf"):
        p = mechanism(
            ref,
            STEEL,
            element=element,
            supports=[Support(0, "pin")],
            loads=[Gravity((0.0, -G))],
            joints=[guide],
        )
        q = list(solve_static(p, steps=1))[-1].q
        D, _ = p.attachment_point(guide.b)
        E, _ = p.attachment_rotation(guide.b)
        assert abs((D @ q)[1]) < 1e-15 and np.allclose(E @ q, [0.0, 1.0], atol=1e-15)
        mid = p.positions(q, [p.sensor("mid", (0.5, 0.0))])[0]
        assert mid[1] < -1e-7  # it sags between the pin and the guide


def test_joint_reactions_balance_momentum():
    """The pivot's force on a pendulum is m (a_c - g); the elbow's force on the flexible
    link of the double pendulum is its momentum rate minus its weight (from the beam's
    own mass matrix and a rigid translation: an independent balance)."""
    p = pendulum()
    s = run(p, 0.5, 1e-3)[-1]
    force = p.reactions(s.q, s.v, s.qdd, s.t, s.multipliers)["pivot"]
    assert np.allclose(force, 1.0 * (s.qdd[-4:-2] - [0.0, -G]), rtol=1e-9, atol=1e-9)
    p = double_pendulum()
    s = run(p, 0.3, 1e-3)[-1]
    force = p.reactions(s.q, s.v, s.qdd, s.t, s.multipliers)["elbow"]
    n = p.mesh.ndof
    Mb = p.M[:n, :n]
    points = np.repeat(p.mesh.point_pairs, 2)
    for axis in (0, 1):
        T = np.where(points, np.arange(n) % 2 == axis, 0.0)  # a unit translation of the beam
        weight = float(T @ p.gravity_force[:n])
        assert force[axis] == pytest.approx(float(T @ (Mb @ s.qdd[:n])) - weight, rel=1e-7, abs=1e-7)


def test_bezier_and_ancf_mechanisms_agree():
    """One space, two bases: the double pendulum's states in both elements (the bodies'
    coordinates and the tip), with the same Newton iterations."""
    a, b = double_pendulum(4, "bezier"), double_pendulum(4, "ancf")
    sa, sb = run(a, 0.2, 2e-3), run(b, 0.2, 2e-3)
    assert [s.iterations for s in sa] == [s.iterations for s in sb]
    bodies = np.array([s.q[-4:] for s in sa]) - np.array([s.q[-4:] for s in sb])
    tips = [
        a.positions(x.q, [a.sensor("e", "end")])[0] - b.positions(y.q, [b.sensor("e", "end")])[0]
        for x, y in zip(sa, sb)
    ]
    assert np.abs(bodies).max() < 1e-12 and np.abs(tips).max() < 1e-12
