"""The compiled engine on spring-dampers (issue 15): translational springs between
attachment points and rotational spring-dampers at revolute joints, evaluated in the
kernel (:func:`bezbeam.solver.dynamics.compiled.kernels.spring_loads`) with the operators
of :class:`bezbeam.solver.springs.SpringForces` in the banded numbering. Where the
NumPy engine's tangent is symmetric both engines take the same Newton path: the same
iterations every step, states equal to round-off, on a body on a spring, a damped
oscillator, a torsional pendulum, a rotational damper, a beam with a tip spring, and
rotational spring-dampers at a mechanism's joints (both elements; one under a drive).
The damping's turning terms are not symmetric; the banded factors take their symmetric
part: there the iteration matrices differ and the states agree within the Newton
tolerance (the rotational damper: 6.5e-12 of the bound 1e-11; a body swinging on a damped
spring 1.8e-15). Run with ``-s`` for the differences."""

import dataclasses

import numpy as np
import pytest

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.bodies import BodyJoint, RigidBody, Spring
from bezbeam.solver.dynamics import generalized_alpha, make_engine
from bezbeam.solver.dynamics.compiled import kernels
from bezbeam.solver.dynamics.compiled.stepper import spring_arrays
from bezbeam.solver.loads import Gravity, PointLoad
from bezbeam.solver.problem import Problem, Support
from bezbeam.vocabulary import NEWTON_TOL
from mechanism_parts import at_body, at_node, ground, mechanism
from test_bodies import double_pendulum, four_bar
from test_springs_mechanism import STIFF, bodies_problem


def both(problem, t_end, dt, rho_inf=1.0, same_path=True):
    runs = [
        list(generalized_alpha(problem, t_end, dt, rho_inf, v0=problem.v0, engine=e))
        for e in ("numpy", "compiled")
    ]
    a, b = runs
    assert len(a) == len(b) == int(round(t_end / dt)) + 1
    if same_path:
        assert [s.iterations for s in a] == [s.iterations for s in b]
    return a, b


def agree(a, b, size, tol=0.1 * NEWTON_TOL):
    dq = max(np.abs(x.q - y.q).max() for x, y in zip(a, b))
    print(f"  max |q_compiled - q_numpy| = {dq:.1e} (bound {tol * max(size, 1.0):.1e})")
    for x, y in zip(a, b):
        assert np.abs(x.q - y.q).max() <= tol * max(size, 1.0)
        assert np.abs(x.v - y.v).max() <= 1e-9 * max(1.0, np.abs(x.v).max())


def test_body_on_a_spring():
    body = RigidBody("mass", 2.5, 0.01, (2.0, 0.0), velocity=(0.1, 0.0))
    p = bodies_problem([body], springs=[Spring("s", ground((1.0, 0.0)), at_body(0, (2.0, 0.0)), 400.0)])
    assert make_engine(p, "auto").name == "compiled"
    a, b = both(p, 0.5, 2e-3)
    agree(a, b, 2.0)
    x = np.array([s.q[p.mesh.ndof] for s in b]) - 2.0
    t = np.array([s.t for s in b])
    w = np.sqrt(400.0 / 2.5)
    assert np.abs(x - 0.1 / w * np.sin(w * t)).max() < 2e-3 * 0.1 / w


def test_damped_oscillator():
    k, m, c, v0 = 400.0, 2.5, 3.0, 0.1
    body = RigidBody("mass", m, 0.01, (2.0, 0.0), velocity=(v0, 0.0))
    p = bodies_problem([body], springs=[Spring("s", ground((1.0, 0.0)), at_body(0, (2.0, 0.0)), k, c)])
    a, b = both(p, 1.0, 2e-3)
    agree(a, b, 2.0)
    zw = c / (2 * m)
    wd = np.sqrt(k / m - zw**2)
    t = np.array([s.t for s in b])
    x = np.array([s.q[p.mesh.ndof] for s in b]) - 2.0
    assert np.abs(x - v0 / wd * np.exp(-zw * t) * np.sin(wd * t)).max() < 2e-3 * v0 / wd


@pytest.mark.parametrize("damping", [0.0, 0.02])
def test_torsional_pendulum_and_rotational_damper(damping):
    kr, J, w0 = 3.0, 0.02, 20.0
    body = RigidBody("disc", 1.0, J, (0.5, 0.5), angle=0.4, angular_velocity=w0)
    joint = BodyJoint(
        "hinge", "revolute", ground((0.5, 0.5)), at_body(0, (0.5, 0.5)), stiffness=kr, damping=damping
    )
    p = bodies_problem([body], [joint])
    a, b = both(p, 0.3, 1e-3)
    agree(a, b, 1.0)
    # the engine's energy holds the spring's: conserved with rho_inf = 1 when undamped
    e = make_engine(p, "compiled")
    q = b[-1].q
    assert e.strain_energy(q) == pytest.approx(p.internal(q, tangent=False)[0], rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_beam_with_a_tip_spring(element):
    """A cantilever with a tip spring to ground, set swinging by a tip load: the spring
    turns as the tip moves (its geometric stiffness), undamped and damped along its line."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=8)
    spring = Spring("tip", ground((1.0, -0.5)), at_node(8, (1.0, 0.0)), 5e4)
    p = Problem(
        ref,
        element,
        STIFF,
        "structural",
        {},
        [Support(0, "clamp")],
        [PointLoad(8, (2e3, 1e3))],
        springs=[spring],
    )
    assert make_engine(p, "auto").name == "compiled"
    a, b = both(p, 0.02, 1e-4, rho_inf=0.8)
    agree(a, b, 1.0)
    tip = p.mesh.node_dofs(8, ("position",))
    assert np.abs(b[-1].q[tip] - p.q0[tip]).max() > 1e-4  # it moved


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_rotational_spring_damper_at_a_mechanism_joint(element):
    """The double pendulum (rigid upper link, flexible lower link) with a rotational
    spring-damper at the elbow (a body and a beam node's director)."""
    p0 = double_pendulum(8, element)
    joints = list(p0.body_joints)
    joints[1] = dataclasses.replace(joints[1], stiffness=20.0, damping=0.5)
    p = mechanism(
        p0.reference,
        p0.section,
        element=element,
        loads=[Gravity((0.0, -9.81))],
        bodies=list(p0.bodies),
        joints=joints,
    )
    assert make_engine(p, "auto").name == "compiled"
    a, b = both(p, 0.1, 1e-3, rho_inf=0.8)
    agree(a, b, p.size)


def test_rotational_spring_under_a_drive():
    """The four-bar driven at its crank with a rotational spring-damper at B (the driven
    crank's (c, s) against the coupler's end director): the operators' offsets and rates
    follow h(t) every step."""
    p0 = four_bar(4, "bezier")
    joints = list(p0.body_joints)
    joints[1] = dataclasses.replace(joints[1], stiffness=2.0, damping=0.01)
    p = mechanism(
        p0.reference, p0.section, loads=[Gravity((0.0, -9.81))], bodies=list(p0.bodies), joints=joints
    )
    assert make_engine(p, "auto").name == "compiled"
    a, b = both(p, 0.05, 1e-3, rho_inf=0.8)
    agree(a, b, p.size)


def test_a_turning_damper_agrees_within_the_newton_tolerance():
    """A body swinging on a damped spring: the damping's turning term is not symmetric;
    the compiled engine's iteration matrix has its symmetric part."""
    body = RigidBody("mass", 1.0, 0.01, (1.0, -1.0), velocity=(1.5, 0.0))
    p = bodies_problem(
        [body], springs=[Spring("s", ground((0.0, 0.0)), at_body(0, (1.0, -1.0)), 300.0, 2.0)], gravity=True
    )
    a, b = both(p, 0.3, 1e-3, same_path=False)
    agree(a, b, 2.0)
    assert max(abs(s.q[p.mesh.ndof] - 1.0) for s in b) > 0.1  # it swings: the line turns


def test_spring_kernel_equals_the_numpy_forces(rng):
    """The kernel's energy, force and (symmetric part of the) tangent at a random state
    of a problem with both kinds of spring-dampers, against SpringForces."""
    p0 = double_pendulum(4, "bezier")
    joints = list(p0.body_joints)
    joints[1] = dataclasses.replace(joints[1], stiffness=20.0, damping=0.5)
    spring = Spring("s", at_body(0, (0.0, 0.0)), at_node(4, (1.5, 0.0)), 40.0, 0.7)
    p = mechanism(p0.reference, p0.section, bodies=list(p0.bodies), joints=joints, springs=[spring])
    e = make_engine(p, "compiled")
    nf = p.elimination.n_free
    Z = p.elimination.Z.tocsr()
    u = (
        rng.normal(scale=0.05, size=nf)
        + np.linalg.lstsq(Z.toarray(), p.q0 - p.elimination.q_p, rcond=None)[0]
    )
    v = rng.normal(size=nf)
    q, qd = p.elimination.q_p + Z @ u, Z @ v
    springs, _, _ = spring_arrays(p, e.expansion.pos)
    pos = e.expansion.pos
    ub, vb = np.empty(nf), np.empty(nf)
    ub[pos], vb[pos] = u, v
    g = np.zeros(nf)
    band = np.zeros((nf, nf))
    energy = kernels.spring_loads(ub, vb, True, springs, True, 1.0, 3.0, g, band)
    want_e, want_f, want_K = p._spring_forces(q, qd, True, 3.0)
    assert energy == pytest.approx(want_e, rel=1e-13)
    assert np.abs(-g[pos] - Z.T @ want_f).max() <= 1e-12 * np.abs(want_f).max()
    K = (Z.T @ want_K @ Z).toarray()
    K = 0.5 * (K + K.T)[np.ix_(np.argsort(pos), np.argsort(pos))]  # banded numbering
    got = np.zeros((nf, nf))
    for j in range(nf):
        for k in range(nf - j):
            got[j + k, j] = band[j, k]
    got = got + np.tril(got, -1).T
    assert np.abs(got - K).max() <= 1e-12 * np.abs(K).max()
