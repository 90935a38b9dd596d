"""Spring-dampers (translational, rotational): finite differences of energy -> force ->
tangent, and oscillators against their analytic solutions."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bezbeam.errors import SolverError
from bezbeam.solver.bodies import BodyJoint, Spring
from bezbeam.solver.springs import SpringForces
from body_stub import Bodies
from mechanism_parts import at_body, at_node, ground


def mixed():
    """Three bodies, two "nodes", springs and rotational springs between all kinds."""
    pr = Bodies([((0.3, 0.1), 0.4), ((1.0, -0.2), -1.1), ((0.2, 0.9), 2.0)], extra=4)
    springs = [
        Spring("s1", ground((0.0, 0.0)), at_body(0, (0.5, 0.2)), 300.0, 2.0),
        Spring("s2", at_body(0, (0.1, 0.1)), at_body(1, (1.2, 0.0)), 120.0, 0.7, length=0.6),
        Spring("s3", at_node(0, (0.0, 1.0)), at_body(2, (0.3, 0.8)), 50.0, 0.0),
        Spring("s4", at_body(1, (0.9, -0.3)), at_body(2, (0.2, 0.9)), 10.0, 0.3, length=0.0),
    ]
    joints = [
        BodyJoint("j1", "revolute", ground((0.0, 0.0)), at_body(0, (0.3, 0.1)), stiffness=20.0, damping=0.5),
        BodyJoint(
            "j2", "revolute", at_body(0, (1.0, -0.2)), at_body(1, (1.0, -0.2)), stiffness=7.0, damping=0.0
        ),
        BodyJoint("j3", "revolute", at_node(1), at_body(2, (0.2, 0.9)), stiffness=3.0, damping=1.5),
        BodyJoint("j4", "revolute", at_body(1, (0.0, 0.0)), at_body(2, (0.0, 0.0))),  # no spring
    ]
    return pr, SpringForces(pr, springs, joints)


def perturbed(pr, rng, size=0.3):
    return pr.q0 + size * rng.standard_normal(pr.ndof)


def test_builds_only_the_springs_it_should():
    _, forces = mixed()
    assert [j.name for j in forces.rotary] == ["j1", "j2", "j3"]
    assert forces.active
    assert forces.assembly.map.shape[1] == 4 * 4 + 3 * 16  # the blocks of 4 springs and 3 rotational ones


def test_rest_state_has_no_force_and_no_energy():
    """At the reference only the springs with a free length of their own act (s2, s4)."""
    pr, forces = mixed()
    energy, force, _ = forces(pr.q0, np.zeros(pr.ndof))
    l = forces.lengths(pr.q0)
    assert energy == pytest.approx(0.5 * 120.0 * (l[1] - 0.6) ** 2 + 0.5 * 10.0 * l[3] ** 2)
    r = (forces.R @ pr.q0 + forces.r0).reshape(-1, 2)
    by_hand = forces.R[2:4].T @ (120.0 * (l[1] - 0.6) * r[1] / l[1]) + forces.R[6:8].T @ (10.0 * r[3])
    assert np.abs(force - by_hand).max() < 1e-12
    assert np.abs(forces.angles(pr.q0)).max() < 1e-15


def test_force_is_the_gradient_of_the_energy(rng):
    pr, forces = mixed()
    for _ in range(3):
        q = perturbed(pr, rng)
        _, force, _ = forces(q, None, tangent=False)
        h = 1e-6
        fd = np.array(
            [
                (forces(q + h * e, None, False)[0] - forces(q - h * e, None, False)[0]) / (2 * h)
                for e in np.eye(pr.ndof)
            ]
        )
        assert np.abs(fd - force).max() < 1e-6 * max(1.0, np.abs(force).max())


@pytest.mark.parametrize("rate_scale", [0.0, 0.0, 37.0])
def test_tangent_is_the_derivative_of_the_force(rng, rate_scale):
    """``d force/dq + rate_scale d force/dv`` with the damping at non-zero velocities."""
    pr, forces = mixed()
    q = perturbed(pr, rng)
    v = rng.standard_normal(pr.ndof)
    _, force, K = forces(q, v, True, rate_scale)
    h = 1e-6
    cols = []
    for e in np.eye(pr.ndof):
        dq = (forces(q + h * e, v, False)[1] - forces(q - h * e, v, False)[1]) / (2 * h)
        dv = (forces(q, v + h * e, False)[1] - forces(q, v - h * e, False)[1]) / (2 * h)
        cols.append(dq + rate_scale * dv)
    fd = np.array(cols).T
    assert np.abs(K.toarray() - fd).max() < 1e-6 * np.abs(fd).max()


def test_elastic_tangent_is_symmetric(rng):
    pr, forces = mixed()
    K = forces(perturbed(pr, rng), None, True)[2].toarray()
    assert np.abs(K - K.T).max() < 1e-12 * np.abs(K).max()


def test_damping_force_is_along_the_line_and_dissipates(rng):
    pr, forces = mixed()
    q, v = perturbed(pr, rng), rng.standard_normal(pr.ndof)
    damping = forces(q, v, False)[1] - forces(q, None, False)[1]
    assert v @ damping > 0.0  # power into the dampers
    lengths = forces.lengths
    h = 1e-7
    ldot = (lengths(q + h * v) - lengths(q - h * v)) / (2 * h)
    phidot = (forces.angles(q + h * v) - forces.angles(q - h * v)) / (2 * h)
    c, cr = forces.c, forces.cr
    assert v @ damping == pytest.approx(c @ ldot**2 + cr @ phidot**2, rel=1e-6)


def test_zero_length_spring_without_damping_is_linear():
    """``length = 0``, no damping: the force ``k r`` is defined where the ends meet."""
    pr = Bodies([((1.0, 0.0), 0.0)])
    forces = SpringForces(pr, [Spring("zero", ground((1.0, 0.0)), at_body(0, (1.0, 0.0)), 40.0, length=0.0)])
    energy, force, K = forces(pr.q0, None)
    assert energy == 0.0 and np.abs(force).max() == 0.0
    assert np.allclose(K.toarray()[:2, :2], 40.0 * np.eye(2))


@pytest.mark.parametrize("length, damping", [(None, 0.0), (0.0, 1.0)])
def test_spring_with_meeting_ends_is_an_error(length, damping):
    pr = Bodies([((1.0, 0.0), 0.0)])
    forces = SpringForces(
        pr, [Spring("s", ground((0.0, 0.0)), at_body(0, (1.0, 0.0)), 40.0, damping, length)]
    )
    q = pr.q0.copy()
    q[0] = 0.0  # the body point onto the ground point
    with pytest.raises(SolverError, match="'s' has zero length"):
        forces(q, np.ones(pr.ndof))


def test_rotation_vector_of_zero_length_is_an_error():
    pr = Bodies([], extra=2)
    forces = SpringForces(pr, [], [BodyJoint("r", "revolute", ground((0, 0)), at_node(0), stiffness=1.0)])
    with pytest.raises(SolverError, match="'r'"):
        forces(np.zeros(2), None)


def test_angle_of_a_director_that_is_not_unit():
    """A beam director stretched and turned by 0.7 rad from the reference: phi = 0.7."""
    pr = Bodies([], extra=2)
    forces = SpringForces(pr, [], [BodyJoint("r", "revolute", ground((0, 0)), at_node(0), stiffness=2.0)])
    ref = np.arctan2(1.0, 0.0)
    q = 3.0 * np.array([np.cos(ref + 0.7), np.sin(ref + 0.7)])
    assert forces.angles(q)[0] == pytest.approx(0.7)
    assert forces(q, None, False)[0] == pytest.approx(0.5 * 2.0 * 0.7**2)


def test_angle_about_the_reference_winds_back_past_half_a_turn():
    """phi is taken in (-pi, pi] about the reference, not about zero."""
    pr = Bodies([((0.0, 0.0), 2.5)])
    forces = SpringForces(
        pr, [], [BodyJoint("r", "revolute", ground((0, 0)), at_body(0, (0, 0)), stiffness=1.0)]
    )
    for turn, expect in [(3.0, 3.0), (-3.0, -3.0), (3.3, 3.3 - 2 * np.pi)]:
        q = pr.q0.copy()
        q[2:] = np.cos(2.5 + turn), np.sin(2.5 + turn)
        assert forces.angles(q)[0] == pytest.approx(expect)


# --- oscillators: the forces in the equations of motion of one body --------------------


def body_dynamics(forces, pr, mass, inertia, pivot=None):
    """``y' = f(t, y)`` of one body, ``y = (x, y, theta, x', y', theta')`` (the body's
    natural coordinates from ``theta``); on a pivot at its centre when ``pivot``."""

    def rhs(t, y):
        x, yy, th, vx, vy, w = y
        q = np.array([x, yy, np.cos(th), np.sin(th)])
        v = np.array([vx, vy, -np.sin(th) * w, np.cos(th) * w])
        f = forces(q, v, False)[1]
        torque = -(f[2] * -np.sin(th) + f[3] * np.cos(th))  # -dW/dtheta (chain rule through c, s)
        ax, ay = (0.0, 0.0) if pivot else (-f[0] / mass, -f[1] / mass)
        return [vx, vy, w, ax, ay, torque / inertia]

    return rhs


def test_mass_on_a_spring_oscillates_at_sqrt_k_over_m():
    k, m, c = 400.0, 2.5, 0.0
    pr = Bodies([((1.0, 0.0), 0.0)])
    forces = SpringForces(pr, [Spring("s", ground((0.0, 0.0)), at_body(0, (1.0, 0.0)), k, c)])
    omega = np.sqrt(k / m)
    t = np.linspace(0.0, 1.0, 101)
    sol = solve_ivp(
        body_dynamics(forces, pr, m, 1.0), (0, 1), [1.05, 0, 0, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-12
    )
    assert np.abs(sol.y[0] - (1.0 + 0.05 * np.cos(omega * t))).max() < 1e-7
    # and the linearisation: K's eigenvalue along the line is k
    K = forces(pr.q0, None)[2].toarray()
    assert K[0, 0] == pytest.approx(k) and abs(K[1, 1]) < 1e-12


def test_damped_oscillator_decays_at_c_over_2m():
    k, m, c = 400.0, 2.5, 3.0
    pr = Bodies([((1.0, 0.0), 0.0)])
    forces = SpringForces(pr, [Spring("s", ground((0.0, 0.0)), at_body(0, (1.0, 0.0)), k, c)])
    zeta_w = c / (2 * m)
    wd = np.sqrt(k / m - zeta_w**2)
    t = np.linspace(0.0, 1.0, 101)
    sol = solve_ivp(
        body_dynamics(forces, pr, m, 1.0), (0, 1), [1.05, 0, 0, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-12
    )
    exact = 0.05 * np.exp(-zeta_w * t) * (np.cos(wd * t) + zeta_w / wd * np.sin(wd * t))
    assert np.abs(sol.y[0] - 1.0 - exact).max() < 1e-7


def test_torsional_pendulum_oscillates_at_sqrt_k_over_j():
    """Large amplitude (2.5 rad: no small-angle assumption; the spring is linear in phi)."""
    kr, J = 3.0, 0.02
    pr = Bodies([((0.5, 0.5), 0.3)])
    joint = BodyJoint("r", "revolute", ground((0.5, 0.5)), at_body(0, (0.5, 0.5)), stiffness=kr)
    forces = SpringForces(pr, [], [joint])
    omega = np.sqrt(kr / J)
    t = np.linspace(0.0, 1.0, 101)
    sol = solve_ivp(
        body_dynamics(forces, pr, 1.0, J, pivot=True),
        (0, 1),
        [0.5, 0.5, 0.3 + 2.5, 0, 0, 0],
        t_eval=t,
        rtol=1e-10,
        atol=1e-12,
    )
    assert np.abs(sol.y[2] - (0.3 + 2.5 * np.cos(omega * t))).max() < 1e-7


@pytest.mark.parametrize(
    "springs, joints, message",
    [
        ([Spring("s", ground((0, 0)), at_body(0, (1, 0)), -1.0)], [], "spring 's': its stiffness"),
        ([Spring("s", ground((0, 0)), at_body(0, (1, 0)), 1.0, float("nan"))], [], "spring 's': its damping"),
        (
            [Spring("s", ground((0, 0)), at_body(0, (1, 0)), 1.0, length=-0.1)],
            [],
            "spring 's': its free length",
        ),
        (
            [],
            [BodyJoint("w", "fixed", ground((0, 0)), at_body(0, (1, 0)), stiffness=5.0)],
            "needs a revolute joint",
        ),
        (
            [],
            [BodyJoint("r", "revolute", ground((0, 0)), at_body(0, (1, 0)), damping=-2.0)],
            "joint 'r': its damping",
        ),
    ],
)
def test_bad_springs_are_value_errors(springs, joints, message):
    pr = Bodies([((1.0, 0.0), 0.0)])
    with pytest.raises(ValueError, match=message):
        SpringForces(pr, springs, joints)
