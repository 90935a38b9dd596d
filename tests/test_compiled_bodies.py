"""The compiled engine on rigid bodies and joints (issue 15): the NumPy engine's
index-3 generalized-alpha with multipliers (ConstrainedEngine), the bordered Newton
system solved by the Schur complement on the banded factors. Both engines take the same
Newton path: the same iterations every step, states equal to round-off, on the
mechanisms of the issue in both elements, and on the analytic cases (free fall, a
torque spinning a body up)."""

import math

import numpy as np
import pytest

from bezbeam.formula import parse_formula
from bezbeam.solver.bodies import BodyTorque, RigidBody
from bezbeam.solver.dynamics import generalized_alpha, make_engine
from bezbeam.solver.dynamics.compiled.layout import unsupported
from bezbeam.solver.loads import Gravity
from bezbeam.vocabulary import NEWTON_TOL
from test_bodies import (
    G,
    bodies_only,
    double_pendulum,
    four_bar,
    pendulum,
    pivot,
    slider_crank,
)


def both(problem, t_end, dt, rho_inf=0.8):
    """The states of both engines, checked to take the same path."""
    runs = [
        list(generalized_alpha(problem, t_end, dt, rho_inf=rho_inf, engine=e)) for e in ("numpy", "compiled")
    ]
    a, b = runs
    assert len(a) == len(b) == int(round(t_end / dt)) + 1
    assert [s.iterations for s in a] == [s.iterations for s in b]
    return a, b


def agree(a, b, size, lam_rel=1e-4):
    """States equal to round-off (relative to the structure's size; a body's ``(c, s)``
    are of size 1): a tenth of the Newton tolerance, the constraints held by both, the
    multipliers equal to the tolerance they are converged to (``g / c`` in the
    residual: round-off in ``g`` over ``c ~ beta h^2``). (A free spin, neutrally stable,
    drifts apart by 8e-12 rad in 100 steps.)"""
    for x, y in zip(a, b):
        assert np.abs(x.q - y.q).max() <= 0.1 * NEWTON_TOL * max(size, 1.0)
        assert np.abs(x.v - y.v).max() <= 1e-9 * max(1.0, np.abs(x.v).max())
        assert x.constraint_error < 1e-11 and y.constraint_error < 1e-11
        assert x.multipliers is not None and y.multipliers is not None
        assert x.multipliers.shape == y.multipliers.shape
        assert np.abs(x.multipliers - y.multipliers).max() <= lam_rel * max(1.0, np.abs(x.multipliers).max())


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_four_bar_compiled_equals_numpy(element):
    p = four_bar(8, element)
    assert make_engine(p, "auto").name == "compiled"
    a, b = both(p, 0.15, 1e-3)
    agree(a, b, p.size)


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_double_pendulum_compiled_equals_numpy_and_conserves_energy(element):
    p = double_pendulum(8, element)
    a, b = both(p, 0.2, 1e-3, rho_inf=1.0)
    agree(a, b, p.size)
    total = np.array([p.energies(s.q, s.v)["total"] for s in b])
    swing = max(abs(p.energies(s.q, s.v)["kinetic"]) for s in b)
    assert np.abs(total - total[0]).max() < 1e-3 * swing


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_slider_crank_with_torque_compiled_equals_numpy(element):
    p = slider_crank(4, element)
    assert len(make_engine(p, "compiled").moments.off) == 2  # the torque, as a moment on (c, s)
    a, b = both(p, 0.02, 1e-4)
    agree(a, b, p.size)
    q = b[-1].q
    assert q[-3] == pytest.approx(0.0, abs=1e-14)  # the slider on its line
    assert math.atan2(q[-5], q[-6]) > math.pi / 2  # the torque turns the crank counter-clockwise


def test_free_fall_and_torque_spin_on_the_compiled_engine():
    """Analytic: a spinning body falls on the exact parabola; a torque spins a body up
    (angle0 + tau t^2 / (2 J) to the method's error) with its centre at rest."""
    body = RigidBody("b", 2.0, 0.05, (0.1, 0.2), angle=0.3, velocity=(1.0, 2.0), angular_velocity=5.0)
    p = bodies_only([body], loads=[Gravity((0.0, -G))])
    a, b = both(p, 0.5, 5e-3)
    agree(a, b, p.size)
    t = np.array([s.t for s in b])
    q = np.array([s.q[-4:] for s in b])
    assert np.abs(q[:, 0] - (0.1 + t)).max() < 1e-13
    assert np.abs(q[:, 1] - (0.2 + 2 * t - 0.5 * G * t * t)).max() < 1e-13
    J, tau = 0.05, 0.2
    p = bodies_only([RigidBody("b", 2.0, J, (0.1, 0.2), angle=0.3)], torques=[BodyTorque(0, tau)])
    a, b = both(p, 0.5, 5e-3)
    agree(a, b, p.size)
    t = np.array([s.t for s in b])
    theta = np.unwrap([math.atan2(s.q[-1], s.q[-2]) for s in b])
    assert np.abs(theta - 0.3 - tau * t * t / (2 * J)).max() < 1e-3


def test_rigid_pendulum_compiled_equals_numpy():
    p = pendulum(0.4)
    a, b = both(p, 0.3, 1e-3)
    agree(a, b, p.size)


def test_spring_dampers_run_compiled():
    """(test_compiled_springs.py holds them to the NumPy engine.)"""
    bar = RigidBody("bar", 1.0, 0.5**2 / 12, (0.25, 0.0))
    p = bodies_only([bar], [pivot(stiffness=3.0)])
    assert unsupported(p) is None
    assert make_engine(p, "auto").name == "compiled"


def test_halved_steps_with_bodies_take_the_same_path():
    """With at most 3 Newton iterations some steps fail and are halved (a failed step
    inside a run of the compiled engine keeps the multipliers of the last accepted one)."""
    p = four_bar(8)
    runs = [list(generalized_alpha(p, 0.03, 1e-3, engine=e, max_iter=3)) for e in ("numpy", "compiled")]
    a, b = runs
    assert [s.iterations for s in a] == [s.iterations for s in b]
    assert max(s.iterations for s in a) > 3  # halved: two pieces
    agree(a, b, p.size)


def test_nothing_free_runs_on_the_numpy_engine():
    """A driven body on a held beam: no free coordinate, nothing for the kernels."""
    crank = RigidBody("crank", 0.2, 0.2 * 0.1**2 / 12, (0.0, 0.05), angle=math.pi / 2)
    p = bodies_only([crank], [pivot(angle=parse_formula("2*t"))], [Gravity((0.0, -G))])
    assert p.elimination.n_free == 0
    assert "no free coordinate" in unsupported(p)
    states = list(generalized_alpha(p, 0.01, 1e-3))  # auto: the NumPy engine
    assert np.allclose(states[-1].q[-2:], [math.cos(math.pi / 2 + 0.02), math.sin(math.pi / 2 + 0.02)])
