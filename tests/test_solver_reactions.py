"""Joint reactions from the force balance, against a pendulum's and static frames'
analytic reactions."""

import numpy as np
import pytest
import scipy.sparse as sp

from bezbeam.solver.bodies import BodyJoint
from bezbeam.solver.reactions import JointReactions
from body_stub import Bodies
from mechanism_parts import at_body, ground

G = 9.81
PAIRS = np.array([True, False])  # one body: its centre is a point, (c, s) a vector


def pendulum_state(m, J, d, phi, omega):
    """A body whose centre hangs ``d`` below a ground pivot at the origin, turned by
    ``phi`` from the bottom, spinning at ``omega``: ``q, v, q''`` in natural coordinates
    (the angular acceleration from ``J_O phi'' = -m g d sin phi``) and the analytic
    pivot force on the body ``m a_c - m g``."""
    alpha = -m * G * d * np.sin(phi) / (J + m * d * d)
    c, s = np.cos(phi), np.sin(phi)
    q = np.array([d * s, -d * c, c, s])
    v = np.array([d * c * omega, d * s * omega, -s * omega, c * omega])
    acc = np.array([d * c * alpha - d * s * omega**2, d * s * alpha + d * c * omega**2])
    qdd = np.array([*acc, -s * alpha - c * omega**2, c * alpha - s * omega**2])
    return q, v, qdd, m * acc + np.array([0.0, m * G])


@pytest.mark.parametrize("phi, omega", [(0.0, 0.0), (0.0, 4.0), (0.7, -2.0), (2.9, 1.0), (-1.6, 6.0)])
def test_pendulum_pivot_force(phi, omega):
    """``m (g + d omega^2)`` upward at the bottom; ``m a_c - m g`` anywhere."""
    m, J, d = 1.3, 0.02, 0.4
    pr = Bodies([((0.0, -d), 0.0)])
    joint = BodyJoint("pivot", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0)))
    D, _ = pr.attachment_point(joint.b)
    reactions = JointReactions(pr, [joint], D, [[0, 1]], [[]], PAIRS)
    q, v, qdd, expect = pendulum_state(m, J, d, phi, omega)
    M = np.diag([m, m, J, J])
    f = np.array([0.0, -m * G, 0.0, 0.0])
    C = M @ qdd - f
    unit = sp.csr_matrix(np.array([[0.0, 0.0, 2 * q[2], 2 * q[3]]]))  # |e|^2 = 1
    got = reactions(q, C, unit)["pivot"]
    assert got.shape == (2,)
    assert np.abs(got - expect).max() < 1e-12 * m * G * 10
    if phi == 0.0:
        assert got[1] == pytest.approx(m * (G + d * omega**2), rel=1e-14)
    # side b ground: the ground receives the opposite force
    flipped = BodyJoint("pivot", "revolute", at_body(0, (0.0, 0.0)), ground((0.0, 0.0)))
    back = JointReactions(pr, [flipped], D, [[0, 1]], [[]], PAIRS)(q, C, unit)["pivot"]
    assert np.abs(back + expect).max() < 1e-12 * m * G * 10


def fixed_rows(pr, point_att, rot_att, normal=None):
    """Rows holding a body point (all of it, or along ``normal``) and its rotation."""
    D, _ = pr.attachment_point(point_att)
    E, _ = pr.attachment_rotation(rot_att)
    D = D.toarray() if normal is None else np.asarray(normal, float) @ D.toarray()
    return sp.csr_matrix(np.vstack([D.reshape(-1, pr.ndof), E.toarray()]))


def test_static_cantilever_bar_fixed_to_ground():
    """A bar fixed at its left end: the wall gives ``(0, m g)`` and the moment
    ``m g L / 2`` counter-clockwise."""
    m, L = 2.0, 1.0
    pr = Bodies([((L / 2, 0.0), 0.0)])
    joint = BodyJoint("wall", "fixed", ground((0.0, 0.0)), at_body(0, (0.0, 0.0)))
    A = fixed_rows(pr, joint.b, joint.b)
    C = -np.array([0.0, -m * G, 0.0, 0.0])  # at rest: the constraints carry the weight
    got = JointReactions(pr, [joint], A, [[0, 1, 2, 3]], [[]], PAIRS)(pr.q0, C)["wall"]
    assert np.abs(got - [0.0, m * G, m * G * L / 2]).max() < 1e-12


def test_static_body_on_a_prismatic_joint_moment_carried_to_b():
    """A body on a horizontal slide (its point a at (0.3, 0), the ground's point b at
    (1, 0)): the ground receives ``(0, -m g)`` and, about its own point, the moment of
    the weight ``m g (1 - 0.5)``."""
    m = 0.7
    pr = Bodies([((0.5, 0.2), 0.3)])
    joint = BodyJoint("slide", "prismatic", at_body(0, (0.3, 0.0)), ground((1.0, 0.0)), direction=(1.0, 0.0))
    A = fixed_rows(pr, joint.a, joint.a, normal=(0.0, 1.0))
    C = -np.array([0.0, -m * G, 0.0, 0.0])
    rx = JointReactions(pr, [joint], A, [[0, 1, 2]], [[]], PAIRS)
    got = rx(pr.q0, C)["slide"]
    assert np.abs(got - [0.0, -m * G, m * G * 0.5]).max() < 1e-12
    # seen from the body (sides swapped): (0, m g) and the moment about its point
    swapped = BodyJoint(
        "slide", "prismatic", ground((1.0, 0.0)), at_body(0, (0.3, 0.0)), direction=(1.0, 0.0)
    )
    got = JointReactions(pr, [swapped], A, [[0, 1, 2]], [[]], PAIRS)(pr.q0, C)["slide"]
    assert np.abs(got - [0.0, m * G, m * G * 0.2]).max() < 1e-12


def test_two_joints_share_a_body():
    """A bar on two revolute pins to ground at its ends (x of the right pin free: a
    roller): each carries half the weight when the centre is midway."""
    m, L = 3.0, 0.8
    pr = Bodies([((L / 2, 0.0), 0.0)])
    left = BodyJoint("left", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0)))
    right = BodyJoint("right", "revolute", ground((L, 0.0)), at_body(0, (L, 0.0)))
    Dl = pr.attachment_point(left.b)[0].toarray()
    Dr = pr.attachment_point(right.b)[0].toarray()
    A = sp.csr_matrix(np.vstack([Dl, Dr[1:]]))  # the right one a roller: y only
    unit = sp.csr_matrix(np.array([[0.0, 0.0, 2.0, 0.0]]))
    C = -np.array([0.0, -m * G, 0.0, 0.0])
    got = JointReactions(pr, [left, right], A, [[0, 1], [2]], [[], []], PAIRS)(pr.q0, C, unit)
    assert np.abs(got["left"] - [0.0, m * G / 2]).max() < 1e-12
    assert np.abs(got["right"] - [0.0, m * G / 2]).max() < 1e-12


def test_only_the_reported_joints_groups_are_solved():
    """Two pendulums sharing nothing: reporting one solves its group alone, with the
    same answer as both together (and a fitted |e| = 1 row of the other ignored)."""
    m, J, d = 1.3, 0.02, 0.4
    pr = Bodies([((0.0, -d), 0.0), ((2.0, -d), 0.0)])
    joints = [
        BodyJoint("p0", "revolute", ground((0.0, 0.0)), at_body(0, (0.0, 0.0))),
        BodyJoint("p1", "revolute", ground((2.0, 0.0)), at_body(1, (2.0, 0.0))),
    ]
    A = sp.vstack([pr.attachment_point(j.b)[0] for j in joints], format="csr")
    q0, _, qdd0, f0 = pendulum_state(m, J, d, 0.7, -2.0)
    q1, _, qdd1, f1 = pendulum_state(m, J, d, -0.3, 5.0)
    q = np.concatenate([q0, q1]) + np.array([0, 0, 0, 0, 2.0, 0, 0, 0])
    qdd = np.concatenate([qdd0, qdd1])
    C = np.diag([m, m, J, J] * 2) @ qdd - np.array([0.0, -m * G, 0.0, 0.0] * 2)
    unit = sp.csr_matrix(
        np.array([[0, 0, 2 * q[2], 2 * q[3], 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 2 * q[6], 2 * q[7]]])
    )
    pairs = np.tile([True, False], 2)
    both = JointReactions(pr, joints, A, [[0, 1], [2, 3]], [[], []], pairs)
    one = JointReactions(pr, joints[1:], A, [[2, 3]], [[]], pairs)
    assert len(one.rows) == 2 and len(both.rows) == 4
    got_both, got_one = both(q, C, unit), one(q, C, unit)
    assert np.abs(got_both["p0"] - f0).max() < 1e-12 and np.abs(got_both["p1"] - f1).max() < 1e-12
    assert np.abs(got_one["p1"] - f1).max() < 1e-12
