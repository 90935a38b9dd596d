"""Spring-dampers and joint reactions through Problem with rigid bodies and the
generalized-alpha integrator: oscillators against their analytic solutions, reactions
against a pendulum's, a driven body's and a static frame's analytic values, and the
balance of momentum of a mechanism with a flexible link. Run with ``-s`` for numbers."""

import numpy as np
import pytest

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.bodies import BodyJoint, RigidBody, Spring
from bezbeam.solver.dynamics import generalized_alpha
from bezbeam.solver.loads import Gravity
from bezbeam.solver.problem import Support
from bezbeam.solver.reactions import joint_reactions, joint_row_indices
from bezbeam.solver.section import Material, Section
from mechanism_parts import Poly, at_body, at_node, ground, mechanism

G = 9.81
STIFF = Section(EA=1e8, kGA=4e7, EI=1e5, rhoA=1.0, rhoI=1e-4)


def held_beam():
    """A one-element beam held at both ends (no free coordinate): the bodies alone move."""
    ref = mesh_chain(chain_from_line([0.0, -5.0], [0.2, -5.0]), elements=1)
    return ref, [Support(0, "fixed"), Support(1, "fixed")]


def bodies_problem(bodies, joints=(), springs=(), gravity=False):
    ref, supports = held_beam()
    loads = [Gravity((0.0, -G))] if gravity else []
    return mechanism(
        ref, STIFF, supports=supports, loads=loads, bodies=bodies, joints=joints, springs=springs
    )


def angle(q, pr, k=0):
    c, s = q[pr.mesh.ndof + 4 * k + 2 : pr.mesh.ndof + 4 * k + 4]
    return np.arctan2(s, c)


def run(pr, t_end, dt, rho_inf=1.0):
    return list(generalized_alpha(pr, t_end, dt, rho_inf, v0=pr.v0, tol=1e-12))


# -- oscillators --------------------------------------------------------------------


def spring_mass(k, m, c, v0, dt, t_end):
    body = RigidBody("mass", m, 0.01, (2.0, 0.0), velocity=(v0, 0.0))
    pr = bodies_problem([body], springs=[Spring("s", ground((1.0, 0.0)), at_body(0, (2.0, 0.0)), k, c)])
    states = run(pr, t_end, dt)
    t = np.array([s.t for s in states])
    x = np.array([s.q[pr.mesh.ndof] for s in states]) - 2.0
    return t, x, states, pr


def test_mass_on_a_spring_oscillates_at_sqrt_k_over_m():
    """``x = v0/omega sin(omega t)``; generalized-alpha's error falls as dt^2."""
    k, m, v0 = 400.0, 2.5, 0.1
    omega = np.sqrt(k / m)
    period = 2 * np.pi / omega
    errors = []
    for n in (50, 100, 200):
        t, x, states, pr = spring_mass(k, m, 0.0, v0, period / n, period)
        errors.append(np.abs(x - v0 / omega * np.sin(omega * t)).max() / (v0 / omega))
        assert max(s.constraint_error for s in states) < 1e-10
        assert np.abs(np.array([angle(s.q, pr) for s in states])).max() < 1e-12  # no torque: no turn
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"spring-mass: relative errors {errors}, rates {rates}")
    assert errors[-1] < 2e-3 and np.all(rates > 1.9)


def test_damped_oscillator_decays_at_c_over_2m():
    """The exact damped solution; the energy lost is the dampers' work ``int c l'^2``."""
    k, m, c, v0 = 400.0, 2.5, 3.0, 0.1
    zw = c / (2 * m)
    wd = np.sqrt(k / m - zw**2)
    t, x, states, pr = spring_mass(k, m, c, v0, 2e-3, 1.0)
    exact = v0 / wd * np.exp(-zw * t) * np.sin(wd * t)
    err = np.abs(x - exact).max() / (v0 / wd)
    print(f"damped oscillator: relative error {err:.2e} at dt = 2e-3")
    assert err < 2e-3
    # the decay rate from successive peaks of |x|
    peaks = [i for i in range(1, len(x) - 1) if abs(x[i]) >= abs(x[i - 1]) and abs(x[i]) >= abs(x[i + 1])]
    rate = -np.polyfit(t[peaks], np.log(np.abs(x[peaks])), 1)[0]
    print(f"  decay rate {rate:.5f} (c/2m = {zw:.5f})")
    assert rate == pytest.approx(zw, rel=5e-3)


def test_torsional_pendulum_oscillates_at_sqrt_k_over_j():
    """A body on a revolute joint at its centre with a rotational spring: ``theta =
    w0/omega sin(omega t)``, large amplitude (the spring is linear in the angle)."""
    kr, J, w0 = 3.0, 0.02, 20.0
    omega = np.sqrt(kr / J)
    body = RigidBody("disc", 1.0, J, (0.5, 0.5), angle=0.4, angular_velocity=w0)
    joint = BodyJoint("hinge", "revolute", ground((0.5, 0.5)), at_body(0, (0.5, 0.5)), stiffness=kr)
    pr = bodies_problem([body], [joint])
    period = 2 * np.pi / omega
    amplitude = w0 / omega
    errors = []
    for n in (200, 400):
        states = run(pr, period, period / n)
        t = np.array([s.t for s in states])
        th = np.array([angle(s.q, pr) for s in states]) - 0.4
        errors.append(np.abs(th - amplitude * np.sin(omega * t)).max() / amplitude)
    rate = np.log2(errors[0] / errors[1])
    print(f"torsional pendulum: amplitude {amplitude:.3f} rad, relative errors {errors}, rate {rate:.3f}")
    assert amplitude > 1.5 and errors[-1] < 1e-3 and rate > 1.9
    # the Problem's energies hold the spring's: the total is conserved with rho_inf = 1
    total = np.array([pr.energies(s.q, s.v)["total"] for s in states])
    print(f"  energy {total[0]:.6f} J (J w0^2/2 = {0.5 * J * w0**2:.6f}), drift {np.ptp(total):.1e}")
    assert total[0] == pytest.approx(0.5 * J * w0**2, rel=1e-12)
    assert np.ptp(total) < 5e-4 * total[0]  # 2.4e-4 at T/400 (the index-3 velocities)


def test_rotational_damper_decays_at_c_over_2j():
    """A rotational spring-damper at the hinge: ``theta = w0/wd e^(-c t/2J) sin(wd t)``."""
    kr, cr, J, w0 = 3.0, 0.02, 0.02, 2.0
    zw = cr / (2 * J)
    wd = np.sqrt(kr / J - zw**2)
    body = RigidBody("disc", 1.0, J, (0.5, 0.5), angular_velocity=w0)
    joint = BodyJoint(
        "hinge", "revolute", ground((0.5, 0.5)), at_body(0, (0.5, 0.5)), stiffness=kr, damping=cr
    )
    pr = bodies_problem([body], [joint])
    states = run(pr, 1.0, 1e-3)
    t = np.array([s.t for s in states])
    th = np.array([angle(s.q, pr) for s in states])
    err = np.abs(th - w0 / wd * np.exp(-zw * t) * np.sin(wd * t)).max() / (w0 / wd)
    print(f"rotational damper: relative error {err:.2e} at dt = 1e-3 (decay c/2J = {zw})")
    assert err < 2e-3


# -- reactions ----------------------------------------------------------------------


def test_pendulum_pivot_force_along_the_swing():
    """A rigid pendulum released horizontally: the pivot force ``m a_c - m g`` with
    ``omega^2`` from the energy and ``alpha`` from ``J_O alpha = -m g d cos theta``, at
    the state's own angle; at the bottom ``m (g + d omega^2)``. The error is the
    integrator's (second order in dt; rho_inf = 0.8: with 1.0 the index-3 method leaves
    the accelerations and multipliers undamped, their error growing as dt falls)."""
    m, J, d = 1.3, 0.02, 0.4
    body = RigidBody("bob", m, J, (d, 0.0))
    joint = BodyJoint("pivot", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0)))
    pr = bodies_problem([body], [joint], gravity=True)
    JO = J + m * d * d
    worst = []
    for dt in (2e-3, 1e-3):
        states = run(pr, 0.5, dt, rho_inf=0.8)  # 1.0 leaves q'' and lambda oscillating (index 3)
        error, bottom = 0.0, None
        for s in states:
            th = angle(s.q, pr)
            w2 = 2 * m * G * d * (-np.sin(th)) / JO
            alpha = -m * G * d * np.cos(th) / JO
            a_c = d * np.array([-np.sin(th) * alpha - np.cos(th) * w2, np.cos(th) * alpha - np.sin(th) * w2])
            expect = m * a_c + np.array([0.0, m * G])
            got = joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)["pivot"]
            error = max(error, float(np.abs(got - expect).max()) / (m * G))
            fitted = joint_reactions(pr, s.q, s.v, s.qdd, None, s.t)["pivot"] if s.step % 20 == 0 else got
            assert np.abs(fitted - got).max() < 1e-7 * m * G  # equal but for the Newton residual
            if bottom is None or abs(th + np.pi / 2) < abs(bottom[0] + np.pi / 2):
                bottom = (th, got)
        worst.append(error)
        print(
            f"pendulum pivot force, dt {dt}: max error {error:.2e} m g; at the bottom {bottom[1][1] / (m * G):.6f} m g"
        )
    assert worst[-1] < 3e-5 and worst[0] / worst[1] > 3.5  # generalized-alpha's dt^2
    assert bottom[1][1] == pytest.approx(m * G * (1 + 2 * m * d * d / JO), rel=1e-3)


def test_driven_body_reaction_and_drive_moment():
    """A body turned about a ground pivot at ``theta = 0.3 + 2 t + 1.5 t^2``: the force
    ``m a_c - m g`` and the drive's moment ``J_O alpha + m g d cos theta``, exact."""
    m, J, d = 0.8, 0.01, 0.25
    body = RigidBody("arm", m, J, (d * np.cos(0.3), d * np.sin(0.3)), angle=0.3)
    joint = BodyJoint(
        "motor", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0)), angle=Poly((0.0, 2.0, 1.5))
    )
    pr = bodies_problem([body], [joint], gravity=True)
    states = run(pr, 0.5, 1e-3)
    worst = 0.0
    for s in states:
        th, w, alpha = 0.3 + 2 * s.t + 1.5 * s.t**2, 2 + 3 * s.t, 3.0
        a_c = d * np.array([-np.sin(th) * alpha - np.cos(th) * w**2, np.cos(th) * alpha - np.sin(th) * w**2])
        expect = [*(m * a_c + np.array([0.0, m * G])), (J + m * d * d) * alpha + m * G * d * np.cos(th)]
        got = joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)["motor"]
        assert got.shape == (3,)
        worst = max(worst, float(np.abs(got - expect).max()))
    print(f"driven body: max reaction error {worst:.2e}")
    assert worst < 1e-9


def test_static_frame_reactions():
    """A bracket fixed to ground at P with a weight hanging from it by a pin at Q,
    at rest: the pin carries ``m_B g``, the wall ``(m_A + m_B) g`` and the moment of
    both weights about P. The state stays at rest in the dynamics (the reactions hold
    it exactly), and the sides swapped give the opposite reactions."""
    P, Q = (0.0, 0.0), (0.6, 0.1)
    mA, mB = 2.0, 0.5
    bracket = RigidBody("bracket", mA, 0.05, (0.3, 0.05), angle=0.2)
    weight = RigidBody("weight", mB, 0.002, (0.6, -0.1))
    wall = BodyJoint("wall", "fixed", ground(P), at_body(0, P))
    pin = BodyJoint("pin", "revolute", at_body(0, Q), at_body(1, Q))
    pr = bodies_problem([bracket, weight], [wall, pin], gravity=True)
    expect_wall = [0.0, (mA + mB) * G, mA * G * 0.3 + mB * G * 0.6]
    states = run(pr, 0.05, 1e-2)
    assert np.abs(states[-1].q - pr.q0).max() < 1e-12
    for s in (states[0], states[-1]):
        got = joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)
        assert np.abs(got["pin"] - [0.0, mB * G]).max() < 1e-10
        assert np.abs(got["wall"] - expect_wall).max() < 1e-10
    static = joint_reactions(pr, pr.q0, None, None)
    assert np.abs(static["wall"] - expect_wall).max() < 1e-10
    swapped = bodies_problem(
        [bracket, weight],
        [
            BodyJoint("wall", "fixed", at_body(0, P), ground(P)),
            BodyJoint("pin", "revolute", at_body(1, Q), at_body(0, Q)),
        ],
        gravity=True,
    )
    got = joint_reactions(swapped, swapped.q0, None, None)
    assert np.abs(got["wall"] + np.array(expect_wall)).max() < 1e-10
    assert np.abs(got["pin"] + np.array([0.0, mB * G])).max() < 1e-10


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_double_pendulum_reactions_balance_momentum(element):
    """A rigid upper link and a flexible lower link (the double pendulum of issue 15):
    the force the lower link receives at the joint is its momentum's rate minus its
    weight, the ground's force on the upper link the whole system's; the joint's
    reaction on the upper link is the opposite of the lower's (Newton's third law)."""
    ref = mesh_chain(chain_from_line([0.5, 0.0], [1.5, 0.0]), elements=4)
    steel = Section.rectangle(0.01, 0.01, Material(E=2.1e11, nu=0.3, rho=7800.0))
    upper = RigidBody("upper", 1.0, 1.0 * 0.5**2 / 12, (0.25, 0.0))
    joints = [
        BodyJoint("O", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0))),
        BodyJoint("A", "revolute", at_body(0, (0.5, 0.0)), at_node(0, (0.5, 0.0))),
    ]
    pr = mechanism(ref, steel, element=element, loads=[Gravity((0.0, -G))], bodies=[upper], joints=joints)
    nb = pr.mesh.ndof
    pairs = pr.mesh.point_pairs
    beam_tx = np.zeros(pr.ndof)
    beam_tx[:nb] = np.repeat(pairs, 2) * np.tile([1.0, 0.0], nb // 2)
    beam_ty = np.zeros(pr.ndof)
    beam_ty[:nb] = np.repeat(pairs, 2) * np.tile([0.0, 1.0], nb // 2)
    body_tx, body_ty = np.zeros(pr.ndof), np.zeros(pr.ndof)
    body_tx[nb], body_ty[nb + 1] = 1.0, 1.0
    worst = 0.0
    for s in generalized_alpha(pr, 0.2, 1e-3, 0.8, tol=1e-12):
        if s.step % 20:
            continue
        rx = joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)
        f, _ = pr.loads.force(s.q, s.t, 1.0, tangent=False)
        r = pr.M @ s.qdd - f  # momentum rate minus the external forces, per coordinate
        lower = np.array([beam_tx @ r, beam_ty @ r])
        whole = lower + np.array([body_tx @ r, body_ty @ r])
        scale = 2.0 * G
        worst = max(worst, np.abs(rx["A"] - lower).max() / scale, np.abs(rx["O"] - whole).max() / scale)
    # exact but for the residual Newton leaves in the steel link's stiff equations (~1e-5 N)
    print(f"double pendulum ({element}): reactions against the momentum balance, max {worst:.2e} (weights)")
    assert worst < 1e-5
    lin, quad = joint_row_indices(pr)
    assert [len(r) for r in lin] == [2, 2] and quad == [[], []]


@pytest.mark.parametrize("body_side", ["b", "a"])
def test_body_fixed_to_a_beam_tip_obeys_newton_euler(body_side):
    """A body fixed to the tip of a flexible cantilever (the director aligned by a
    quadratic row): the force and moment the body receives satisfy its own equations
    ``m a_c = F + m g``, ``J theta'' = M + (r_P - r_c) x F``; with the sides swapped the
    beam's node receives the opposite."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=4)
    alu = Section.rectangle(0.01, 0.02, Material(E=7e10, nu=0.33, rho=2700.0))
    m, J = 0.5, 1e-3
    box = RigidBody("box", m, J, (1.1, -0.05))
    tip, at_box = at_node(4, (1.0, 0.0)), at_body(0, (1.0, 0.0))
    a, b = (tip, at_box) if body_side == "b" else (at_box, tip)
    joint = BodyJoint("weld", "fixed", a, b)
    pr = mechanism(
        ref, alu, supports=[Support(0, "clamp")], loads=[Gravity((0.0, -G))], bodies=[box], joints=[joint]
    )
    assert joint_row_indices(pr)[1] == [[pr.quadratic.names.index("weld.alignment")]]
    nb = pr.mesh.ndof
    sign = 1.0 if body_side == "b" else -1.0
    worst = 0.0
    for s in generalized_alpha(pr, 0.05, 1e-3, 0.8, tol=1e-12):
        F0, F1, M = sign * joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)["weld"]
        x, y, c, sn = s.q[nb : nb + 4]
        ax, ay, cdd, sdd = s.qdd[nb : nb + 4]
        rP = pr.attachment_point(at_box)[0] @ s.q
        lever = rP - np.array([x, y])
        theta_dd = c * sdd - sn * cdd  # on |e| = 1
        res = [m * ax - F0, m * ay - F1 + m * G, J * theta_dd - M - (lever[0] * F1 - lever[1] * F0)]
        worst = max(worst, float(np.abs(res).max()) / (m * G))
    print(f"body on a beam tip ({body_side}): Newton-Euler residual {worst:.2e} m g")
    assert worst < 1e-5  # the residual Newton leaves (1.3e-6 m g at tol 1e-12, 5e-9 at 1e-13)


# -- springs on beams: statics and the tangent through Problem ---------------------------


def cantilever(supports, joints=(), springs=(), load=-1.0):
    from bezbeam.solver.loads import PointLoad

    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=8)
    return mechanism(
        ref,
        STIFF,
        supports=supports,
        loads=[PointLoad(8, (0.0, load))],
        joints=list(joints),
        springs=list(springs),
    )


def tip_deflection(pr):
    from bezbeam.solver.static import solve_static

    *_, last = solve_static(pr, steps=1)
    return -last.q[pr.mesh.node_dofs(8, ("position",))[1]]


def test_static_tip_spring_adds_its_stiffness():
    """A cantilever with a vertical spring from its tip to ground: ``P/delta`` grows by
    ``k`` exactly (linear range; the beam's own discretisation cancels)."""
    k = 2.0e4
    tip = at_node(8, (1.0, 0.0))
    free = tip_deflection(cantilever([Support(0, "clamp")]))
    held = tip_deflection(
        cantilever([Support(0, "clamp")], springs=[Spring("s", ground((1.0, -0.5)), tip, k)])
    )
    got = 1.0 / held - 1.0 / free
    print(f"tip spring: stiffness added {got:.6f} (k = {k})")
    assert got == pytest.approx(k, rel=1e-6)


def test_static_rotational_spring_at_the_base():
    """A cantilever on a pin with a rotational spring ``k_r`` instead of a clamp: the
    tip sinks by ``P L^2 / k_r`` more (the section at the base turns by ``P L / k_r``)."""
    kr = 5.0e3
    base = BodyJoint("base", "revolute", ground((0.0, 0.0)), at_node(0, (0.0, 0.0)), stiffness=kr)
    clamped = tip_deflection(cantilever([Support(0, "clamp")]))
    sprung = tip_deflection(cantilever([], joints=[base]))
    print(f"base spring: extra tip deflection {sprung - clamped:.6e} (P L^2/k_r = {1.0 / kr:.6e})")
    assert sprung - clamped == pytest.approx(1.0 / kr, rel=1e-6)


def test_spring_tangent_through_problem(rng):
    """Translational and rotational spring-dampers on beam nodes (directors not unit)
    and a body, through the Problem's attachments: finite differences of the force."""
    from bezbeam.solver.springs import spring_forces

    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=3)
    body = RigidBody("box", 1.0, 0.01, (1.2, 0.1), angle=0.3)
    n0, n3 = at_node(0, (0.0, 0.0)), at_node(3, (1.0, 0.0))
    springs = [
        Spring("s1", ground((0.2, -0.4)), at_node(1, (1.0 / 3, 0.0)), 300.0, 2.0),
        Spring("s2", n3, at_body(0, (1.3, 0.2)), 50.0, 0.5, length=0.1),
    ]
    joints = [
        BodyJoint("j1", "revolute", ground((0.0, 0.0)), n0, stiffness=20.0, damping=0.5),
        BodyJoint("j2", "revolute", n3, at_body(0, (1.0, 0.0)), stiffness=7.0, damping=0.3),
    ]
    pr = mechanism(ref, STIFF, element="ancf", bodies=[body], joints=joints, springs=springs)
    q = pr.q0 + 0.05 * rng.standard_normal(pr.ndof)
    v = rng.standard_normal(pr.ndof)
    rate = 13.0
    _, force, K = spring_forces(pr, q, v, True, rate)
    h = 1e-6
    fd = np.array(
        [
            (spring_forces(pr, q + h * e, v, False)[1] - spring_forces(pr, q - h * e, v, False)[1]) / (2 * h)
            + rate
            * (spring_forces(pr, q, v + h * e, False)[1] - spring_forces(pr, q, v - h * e, False)[1])
            / (2 * h)
            for e in np.eye(pr.ndof)
        ]
    ).T
    assert np.abs(K.toarray() - fd).max() < 1e-6 * np.abs(fd).max()
    # and Problem.internal adds them to the beam's
    e_all, f_all, _ = pr.internal(q, False, v)
    e_s, f_s, _ = spring_forces(pr, q, v, False)
    plain = mechanism(ref, STIFF, element="ancf", bodies=[body])
    e_b, f_b, _ = plain.internal(q, False, v)
    assert e_all == pytest.approx(e_b + e_s, rel=1e-14)
    assert np.abs(f_all - f_b - f_s).max() < 1e-9 * np.abs(f_all).max()


def test_static_reactions_of_bodies_on_a_bent_beam():
    """A bracket welded to a cantilever's tip, a weight on a pin below it, solved in
    statics (multipliers fitted): the pin carries ``m_B g``; the weld gives the bracket
    ``(m_A + m_B) g`` and the moment of both weights about the weld's point where the
    bent beam has carried it."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=8)
    alu = Section.rectangle(0.01, 0.02, Material(E=7e10, nu=0.33, rho=2700.0))
    mA, mB = 0.5, 0.3
    bracket = RigidBody("bracket", mA, 1e-3, (1.1, 0.05))
    weight = RigidBody("weight", mB, 1e-4, (1.2, -0.1))
    P, Q = (1.0, 0.0), (1.2, 0.0)
    joints = [
        BodyJoint("weld", "fixed", at_node(8, P), at_body(0, P)),
        BodyJoint("pin", "revolute", at_body(0, Q), at_body(1, Q)),
    ]
    pr = mechanism(
        ref,
        alu,
        supports=[Support(0, "clamp")],
        loads=[Gravity((0.0, -G))],
        bodies=[bracket, weight],
        joints=joints,
    )
    from bezbeam.solver.static import solve_static

    *_, last = solve_static(pr, steps=2)
    q = last.q
    nb = pr.mesh.ndof
    rP = pr.attachment_point(joints[0].b)[0] @ q
    xA, xB = q[nb], q[nb + 4]
    assert rP[1] < -1e-3  # the beam bends
    got = joint_reactions(pr, q, None, None)
    expect_weld = [0.0, (mA + mB) * G, mA * G * (xA - rP[0]) + mB * G * (xB - rP[0])]
    print(f"static weld reaction {got['weld']}, expected {expect_weld}; pin {got['pin']}")
    assert np.abs(got["pin"] - [0.0, mB * G]).max() < 1e-7  # static Newton residual: 4e-9 N
    assert np.abs(got["weld"] - expect_weld).max() < 1e-7


def test_modes_of_a_body_on_springs():
    """A body on a horizontal and a vertical spring at its centre: ``sqrt(k_x/m)``,
    ``sqrt(k_y/m)``; on a hinge with a rotational spring: ``sqrt(k_r/J)``."""
    from bezbeam.solver.modes import solve_modes

    m, J, kx, ky, kr = 2.0, 0.05, 800.0, 200.0, 3.0
    body = RigidBody("mass", m, J, (1.0, 1.0))
    springs = [
        Spring("x", ground((0.5, 1.0)), at_body(0, (1.0, 1.0)), kx),
        Spring("y", ground((1.0, 0.2)), at_body(0, (1.0, 1.0)), ky),
    ]
    omega = np.sort(solve_modes(bodies_problem([body], springs=springs), 3).omega)
    assert abs(omega[0]) < 1e-6  # the free rotation
    assert omega[1:] == pytest.approx([np.sqrt(ky / m), np.sqrt(kx / m)], rel=1e-10)
    hinge = BodyJoint("hinge", "revolute", ground((1.0, 1.0)), at_body(0, (1.0, 1.0)), stiffness=kr)
    omega = solve_modes(bodies_problem([body], [hinge]), 1).omega
    assert omega[0] == pytest.approx(np.sqrt(kr / J), rel=1e-10)


def test_a_bad_spring_fails_when_the_problem_is_built():
    body = RigidBody("mass", 1.0, 0.01, (1.0, 0.0))
    with pytest.raises(ValueError, match="spring 's': its stiffness"):
        bodies_problem([body], springs=[Spring("s", ground((0.0, 0.0)), at_body(0, (1.0, 0.0)), -3.0)])
    with pytest.raises(ValueError, match="needs a revolute joint"):
        bodies_problem(
            [body], [BodyJoint("w", "fixed", ground((1.0, 0.0)), at_body(0, (1.0, 0.0)), damping=1.0)]
        )


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_driven_beam_reaction_balances_momentum_and_angular_momentum(element):
    """A flexible beam turned at its start node by a driven revolute joint on ground
    (a clamp turned by the drive): the joint's force is the beam's momentum rate minus
    its weight, its moment the rate of angular momentum about the pivot minus the
    weight's moment (the virtual work of a rigid translation and rotation of the beam:
    the internal forces do none)."""
    from bezbeam.solver.drives import rigid_velocity

    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=4)
    alu = Section.rectangle(0.01, 0.02, Material(E=7e10, nu=0.33, rho=2700.0))
    drive = BodyJoint(
        "hub",
        "revolute",
        ground((0.0, 0.0)),
        at_node(0, (0.0, 0.0)),
        angle=Poly((0.0, 0.0, 2.0)),
    )
    pr = mechanism(ref, alu, element=element, loads=[Gravity((0.0, -G))], joints=[drive])
    n = pr.mesh.ndof
    worst, weight = 0.0, float(alu.rhoA) * G
    for s in generalized_alpha(pr, 0.2, 1e-3, 0.8, tol=1e-12):
        if s.step % 10:
            continue
        f, _ = pr.loads.force(s.q, s.t, 1.0, tangent=False)
        r = pr.M @ s.qdd - f
        tx = rigid_velocity(pr.mesh, s.q, (1.0, 0.0))
        ty = rigid_velocity(pr.mesh, s.q, (0.0, 1.0))
        turn = rigid_velocity(pr.mesh, s.q, (0.0, 0.0), 1.0, (0.0, 0.0))
        expect = np.array([tx @ r[:n], ty @ r[:n], turn @ r[:n]])
        got = pr.reactions(s.q, s.v, s.qdd, s.t, s.multipliers)["hub"]
        assert got.shape == (3,)
        worst = max(worst, float(np.abs(got - expect).max()) / weight)
    print(f"driven beam ({element}): reactions against the momentum balances, max {worst:.2e} of the weight")
    assert worst < 1e-5
