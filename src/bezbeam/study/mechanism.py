"""The rigid bodies of a scenario as solver data, and where they are in a state.

:func:`build_mechanism` turns the parsed ``[[body]]``, ``[[joint]]`` (with
``connects``) and ``[[spring]]`` tables into the solver's
:class:`~bezbeam.solver.bodies.RigidBody`, :class:`~bezbeam.solver.bodies.BodyJoint`
and :class:`~bezbeam.solver.bodies.Spring`, finding the beam nodes they hold in the
reference mesh; :class:`BodyShapes` moves the bodies' drawn outlines with a state (the
VTK series, the frames) and gives their positions and unwrapped angles (``sensors.csv``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import vocabulary as V
from ..errors import InputError
from ..io.scenario import Scenario
from ..isogeo import as_chain, closest_point
from ..solver.bodies import Attachment, BodyJoint, RigidBody, Spring
from ..solver.mechanism import BODY_DOFS


@dataclass
class Mechanism:
    """The solver data of a scenario's bodies, joints and springs."""

    bodies: list[RigidBody] = field(default_factory=list)
    joints: list[BodyJoint] = field(default_factory=list)
    springs: list[Spring] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.bodies or self.joints or self.springs)


def structure_size(reference: Any) -> float:
    """The largest side of the beams' bounding box (the scale of the joint tolerance)."""
    return float(np.ptp(reference.node_positions, axis=0).max()) or 1.0


def attachment(
    side: str,
    point: tuple[float, float],
    index: dict[str, int],
    reference: Any,
    size: float,
    file: str = "",
    key: str = "",
) -> Attachment:
    """One side of a joint or a spring at ``point``: ``"ground"``, ``"beam"`` (the node of
    ``reference`` at ``point``: an ``InputError`` naming ``file`` and ``key`` if none is
    within the joint tolerance of ``size``) or a body's name (``index``: its number)."""
    if side == V.GROUND:
        return Attachment("ground", point)
    if side == V.BEAM:
        positions = reference.node_positions
        gaps = np.linalg.norm(positions - np.asarray(point, dtype=float), axis=1)
        node = int(np.argmin(gaps))
        if gaps[node] > V.JOINT_TOLERANCE * size:
            raise InputError(
                file,
                key,
                f"no beam node at {list(point)} (the nearest, {positions[node].tolist()}, is {gaps[node]:.3g} m away)",
            )
        return Attachment("node", (float(positions[node, 0]), float(positions[node, 1])), node=node)
    return Attachment("body", point, body=index[side])


def build_mechanism(scenario: Scenario, reference: Any) -> Mechanism:
    """The solver data of ``scenario``'s bodies, body joints and springs; a ``"beam"``
    side is the node at its point (an ``InputError`` naming the key if none is there)."""
    file = str(scenario.path)
    size = structure_size(reference)
    index = {b.name: i for i, b in enumerate(scenario.bodies)}
    out = Mechanism()
    for b in scenario.bodies:
        out.bodies.append(
            RigidBody(
                b.name,
                b.mass,
                b.inertia,
                b.center,
                b.angle,
                b.velocity,
                b.angular_velocity,
                b.outline,
                b.radius,
            )
        )
    for j in scenario.body_joints:
        a, c = (attachment(s, j.at, index, reference, size, file, f"{j.key}.at") for s in j.connects)
        out.joints.append(BodyJoint(j.name, j.type, a, c, j.direction, j.angle, j.stiffness, j.damping))
    for s in scenario.springs:
        a, c = (
            attachment(side, s.at[k], index, reference, size, file, f"{s.key}.at[{k}]")
            for k, side in enumerate(s.connects)
        )
        out.springs.append(Spring(s.name, a, c, s.stiffness, s.damping, s.length))
    for i, b in enumerate(scenario.bodies):
        if b.joints is not None and b.contour is not None:
            out.joints += _contour_joints(file, b, i, reference, size)
    return out


def _contour_joints(file: str, body: Any, index: int, reference: Any, size: float) -> list[BodyJoint]:
    """Joints of type ``body.joints`` at every beam end on the body's contour."""
    chain = as_chain(body.contour)
    counts = np.asarray(reference.beam_elements)
    first = np.r_[0, np.cumsum(counts + 1)[:-1]]
    ends = sorted({int(n) for n in np.stack([first, first + counts], axis=1).reshape(-1)})
    joints: list[BodyJoint] = []
    for node in ends:
        p = reference.node_positions[node]
        if closest_point(chain, p)[2] <= V.JOINT_TOLERANCE * size:
            point = (float(p[0]), float(p[1]))
            joints.append(
                BodyJoint(
                    f"{body.name}:{len(joints)}",
                    body.joints,
                    Attachment("node", point, node=node),
                    Attachment("body", point, body=index),
                )
            )
    if not joints:
        raise InputError(
            file,
            f"{body.key}.joints",
            f"no beam end touches the contour of curve {body.source!r} (within"
            f" {V.JOINT_TOLERANCE:g} of the structure's size)",
        )
    return joints


def body_outline(body: RigidBody, size: float) -> np.ndarray:
    """The drawn outline of ``body`` in its own frame (from the centre of mass, turned
    back by its reference angle): its polygon, or a circle of its radius (none: of
    :data:`~bezbeam.vocabulary.BODY_RADIUS` times ``size``)."""
    if body.outline:
        pts = np.asarray(body.outline, dtype=float) - np.asarray(body.position, dtype=float)
    else:
        radius = body.radius or V.BODY_RADIUS * size
        phi = 2 * np.pi * np.arange(V.CIRCLE_SAMPLES) / V.CIRCLE_SAMPLES
        pts = radius * np.column_stack([np.cos(phi + body.angle), np.sin(phi + body.angle)])
    c, s = math.cos(body.angle), math.sin(body.angle)
    return pts @ np.array([[c, -s], [s, c]])  # R(-angle) p, row-wise


class BodyShapes:
    """The bodies of a problem in its states: ``q[offset + 4 b : offset + 4 b + 4]`` is
    ``x, y, cos, sin`` of body ``b`` (:mod:`bezbeam.solver.bodies`)."""

    def __init__(self, bodies: list[RigidBody], offset: int, size: float) -> None:
        self.names = [b.name for b in bodies]
        self.offset = offset
        self.outlines = [body_outline(b, size) for b in bodies]
        self.start = np.array([b.angle for b in bodies], dtype=float)

    def __len__(self) -> int:
        return len(self.names)

    def poses(self, q: np.ndarray) -> np.ndarray:
        """``(n, 4)``: ``x, y, c, s`` of every body."""
        n = len(self.names)
        return np.asarray(q[self.offset : self.offset + BODY_DOFS * n], dtype=float).reshape(n, BODY_DOFS)

    def polygons(self, q: np.ndarray) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
        """The outlines moved by ``q``: all points ``(m, 2)``, each body's point indices
        (a polygon cell), and each cell's body index."""
        points, cells = [], []
        start = 0
        for (x, y, c, s), local in zip(self.poses(q), self.outlines):
            points.append(
                np.column_stack(
                    [x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]]
                )
            )
            cells.append(np.arange(start, start + len(local)))
            start += len(local)
        pts = np.concatenate(points) if points else np.zeros((0, 2))
        return pts, cells, np.arange(len(cells))


class AngleTracker:
    """Unwrapped body angles along a run: each new ``atan2(s, c)`` is taken within pi of
    the last (the first from the reference angles)."""

    def __init__(self, shapes: BodyShapes) -> None:
        self.shapes = shapes
        self.last = shapes.start.copy()

    def columns(self, q: np.ndarray) -> dict[str, float]:
        """``<name>_x``, ``<name>_y``, ``<name>_angle`` of every body at ``q``."""
        poses = self.shapes.poses(q)
        raw = np.arctan2(poses[:, 3], poses[:, 2])
        self.last = self.last + (raw - self.last + np.pi) % (2 * np.pi) - np.pi
        out: dict[str, float] = {}
        for name, (x, y, _, _), angle in zip(self.shapes.names, poses, self.last):
            out |= {f"{name}_x": float(x), f"{name}_y": float(y), f"{name}_angle": float(angle)}
        return out


def body_columns(names: list[str]) -> tuple[str, ...]:
    """The ``sensors.csv`` columns of the bodies ``names``."""
    return tuple(f"{n}_{c}" for n in names for c in ("x", "y", "angle"))


def body_shapes(problem: Any) -> BodyShapes | None:
    """The :class:`BodyShapes` of a problem's rigid bodies (``None``: it has none); the
    bodies' coordinates follow the beams' (``problem.mesh.ndof``)."""
    bodies = list(getattr(problem, "bodies", None) or ())
    if not bodies:
        return None
    return BodyShapes(bodies, problem.mesh.ndof, structure_size(problem.reference))
