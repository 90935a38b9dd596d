"""What the tests of rigid bodies build their mechanisms from: the sides of joints and
springs (:class:`~bezbeam.solver.bodies.Attachment`) in short, and a
:class:`~bezbeam.solver.problem.Problem` of a beam with bodies, joints, springs and
torques (the structural model, default options), and a polynomial motion function."""

from dataclasses import dataclass

from bezbeam.solver.bodies import Attachment
from bezbeam.solver.problem import Problem


def ground(point):
    """The fixed point ``point``."""
    return Attachment("ground", tuple(point))


def at_body(index, point):
    """The point of body ``index`` that sits at ``point`` in the reference."""
    return Attachment("body", tuple(point), body=index)


def at_node(index, point=(0.0, 0.0)):
    """Beam node ``index``; ``point``: its reference position."""
    return Attachment("node", tuple(point), node=index)


def mechanism(
    reference,
    section,
    *,
    element="bezier",
    supports=(),
    loads=(),
    bodies=(),
    joints=(),
    springs=(),
    torques=(),
):
    """The problem of ``reference`` (a beam mesh) with rigid bodies, body joints, springs
    and body torques."""
    return Problem(
        reference,
        element,
        section,
        "structural",
        {},
        list(supports),
        list(loads),
        bodies=list(bodies),
        body_joints=list(joints),
        springs=list(springs),
        torques=list(torques),
    )


@dataclass(frozen=True)
class Poly:
    """``sum c_i t^i`` with its derivatives (a motion function of the tests' own)."""

    c: tuple[float, ...]

    def __call__(self, t):
        return self.derivatives(t)[0]

    def derivatives(self, t):
        c = self.c
        f = sum(ci * t**i for i, ci in enumerate(c))
        df = sum(i * ci * t ** (i - 1) for i, ci in enumerate(c) if i >= 1)
        ddf = sum(i * (i - 1) * ci * t ** (i - 2) for i, ci in enumerate(c) if i >= 2)
        return f, df, ddf
