"""Planar rigid bodies, and the joints and springs between bodies, beam nodes and ground.

A rigid body has four coordinates, appended to the beams' ones in the full vector
``q`` (body ``b`` at ``mesh.ndof + 4 b``): the centre of mass ``(x, y)`` and the
rotation vector ``e = (c, s) = (cos theta, sin theta)`` (natural coordinates). A body
point at ``p`` in the body frame (from the centre of mass) is

    r = (x + c p_x - s p_y,  y + s p_x + c p_y),

linear in ``q``: so a revolute joint (two positions equal), a fixed joint of two
bodies or of a body and ground (``e_b = R(phi0) e_a``), a prismatic joint on ground
and a driven revolute joint on ground (``e = (cos, sin)(theta0 + theta(t))``) are
linear constraints, eliminated with the supports
(:mod:`bezbeam.solver.constraints`, :mod:`bezbeam.solver.drives`). The kinetic energy
``m/2 (x'^2 + y'^2) + J/2 (c'^2 + s'^2)`` gives the constant mass block
``diag(m, m, J, J)`` (``J`` about the centre of mass; ``c'^2 + s'^2 = theta'^2`` on
``|e| = 1``). What stays nonlinear is quadratic in ``q``: ``|e|^2 = 1`` of each body
whose rotation is not prescribed, the alignment of a beam's cross-section with a body
in a fixed joint, a prismatic joint between two moving parts. These are
:class:`QuadraticConstraint` rows, held exactly by Lagrange multipliers (index 3).

This module holds the data; ``Problem(bodies=..., body_joints=..., springs=...)``
assembles them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .loads import TimeFunction, constant


@dataclass(frozen=True)
class RigidBody:
    """A planar rigid body: ``mass`` (kg), ``inertia`` (kg m^2, about the centre of
    mass), the centre of mass at ``position`` and the body turned by ``angle`` (rad,
    counter-clockwise) at the reference; ``velocity`` (m/s) and ``angular_velocity``
    (rad/s) at the start. ``shape`` is what the pictures draw: a closed polygon in
    global reference coordinates (``outline``), or a circle of ``radius`` about the
    centre of mass (both empty: a small circle)."""

    name: str
    mass: float
    inertia: float
    position: tuple[float, float]
    angle: float = 0.0
    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0
    outline: tuple[tuple[float, float], ...] = ()
    radius: float = 0.0


@dataclass(frozen=True)
class Attachment:
    """One side of a joint or a spring, at the global reference point ``point``:
    ``"node"`` (beam node ``node``; ``point`` is then its reference position),
    ``"body"`` (the point of body ``body``, an index into the problem's bodies, that
    sits at ``point`` in the reference) or ``"ground"`` (the fixed point ``point``)."""

    kind: str
    point: tuple[float, float]
    node: int | None = None
    body: int | None = None


@dataclass(frozen=True)
class BodyJoint:
    """A joint between two attachments: ``"revolute"`` (positions equal, rotations free),
    ``"prismatic"`` (relative motion along ``direction``, global at the reference;
    rotations equal), ``"fixed"`` (a rigid connection). A revolute joint may be driven:
    ``angle`` the rotation of ``b`` relative to ``a`` from the reference (rad, a time
    function) where one side is ground; ``stiffness`` (N m/rad) and ``damping``
    (N m s/rad) make it a rotational spring-damper about the reference angle."""

    name: str
    kind: str
    a: Attachment
    b: Attachment
    direction: tuple[float, float] | None = None
    angle: TimeFunction | None = None
    stiffness: float = 0.0
    damping: float = 0.0


@dataclass(frozen=True)
class Spring:
    """A translational spring-damper between two attachments: ``stiffness`` (N/m),
    ``damping`` (N s/m), free ``length`` (m; ``None``: the reference distance)."""

    name: str
    a: Attachment
    b: Attachment
    stiffness: float
    damping: float = 0.0
    length: float | None = None


@dataclass(frozen=True)
class BodyTorque:
    """A torque ``torque`` (N m, counter-clockwise) times ``time(t)`` on body ``body``."""

    body: int
    torque: float
    time: TimeFunction = field(default=constant)
