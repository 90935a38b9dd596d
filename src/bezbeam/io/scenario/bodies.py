"""Rigid bodies of a scenario file and what joins them (issue 15): ``[[body]]``, the
``[[joint]]`` tables with ``connects``, ``[[spring]]``.

A body is given by its mass, inertia and centre, or made of a closed curve of the
drawing (``from = "<curve name>"``): its mass and inertia are the enclosed area times
``[section] width`` times ``[material] rho`` (:func:`bezbeam.isogeo.area.area_properties`),
and the curve is then drawn as its outline and is no beam. Names are resolved here; the
beam nodes a joint holds are found with the mesh (:mod:`bezbeam.study.mechanism`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import vocabulary as V
from ...errors import GeometryError, InputError
from ...isogeo.area import area_properties, is_closed, join_loop, outline_points
from .motion import time_value
from .schema import Table, as_vector, did_you_mean, type_name

if TYPE_CHECKING:
    from ...formula import Formula

Point = tuple[float, float]


@dataclass(frozen=True)
class BodySpec:
    """``[[body]]``: ``mass`` (kg), ``inertia`` (kg m^2 about the centre of mass), the
    centre of mass ``center`` and ``angle`` (rad) at the reference, the initial
    ``velocity`` and ``angular_velocity``; drawn as ``outline`` (a closed polygon, global
    reference coordinates) or a circle of ``radius`` (both empty: a small circle).
    ``source`` names the curve a body was made of (``from``), ``contour`` holds that
    curve's control points and ``joints`` the joint type made where beams touch it.
    ``key`` is the table's path in the file (``body[2]``), for errors."""

    name: str
    mass: float
    inertia: float
    center: Point
    angle: float = V.BODY_ANGLE
    velocity: Point = (0.0, 0.0)
    angular_velocity: float = 0.0
    outline: tuple[Point, ...] = ()
    radius: float = 0.0
    source: str | None = None
    contour: np.ndarray | None = field(default=None, compare=False, repr=False)
    joints: str | None = None
    key: str = ""


@dataclass(frozen=True)
class BodyJointSpec:
    """A ``[[joint]]`` with ``connects = [A, B]`` (each a body's name, ``"ground"`` or
    ``"beam"``: the beam node at ``at``): ``type`` one of
    :data:`~bezbeam.vocabulary.BODY_JOINT_TYPES`, the reference point ``at``, a
    prismatic joint's ``direction``, a driven revolute joint's ``angle`` (the rotation of
    B relative to A, a formula in ``t``, zero at ``t = 0``), a rotational spring-damper's
    ``stiffness`` and ``damping``."""

    name: str
    type: str
    connects: tuple[str, str]
    at: Point
    direction: Point | None = None
    angle: Formula | None = None
    stiffness: float = 0.0
    damping: float = 0.0
    key: str = ""


@dataclass(frozen=True)
class SpringSpec:
    """``[[spring]]``: a translational spring-damper from the point ``at[0]`` of
    ``connects[0]`` to ``at[1]`` of ``connects[1]``; free ``length`` ``None``: the
    reference distance."""

    name: str
    connects: tuple[str, str]
    at: tuple[Point, Point]
    stiffness: float
    damping: float = 0.0
    length: float | None = None
    key: str = ""


SIDES = (V.GROUND, V.BEAM)
FROM_EXCLUDES = ("mass", "inertia", "center", "outline", "radius", "angle")
"""Keys a ``from`` body takes from its contour."""


def _not_negative(t: Table, key: str) -> float:
    value = t.number(key, 0.0)
    if not value >= 0.0:
        raise t.error(key, f"must not be negative, got {value:g}")
    return value


def _name(t: Table, default: str, seen: set[str], what: str) -> str:
    name = t.string("name", default) if default else t.string("name")
    if not name.strip():
        raise t.error("name", "must not be empty")
    if any(c in name for c in ',"\r\n'):
        raise t.error("name", f"{name!r}: a name is one line without commas or quotes (it names CSV columns)")
    if name in SIDES:
        raise t.error("name", f"{name!r} names a joint side ({', '.join(SIDES)}); call the {what} otherwise")
    if name in seen:
        raise t.error("name", f"a second {what} named {name!r} (names must be unique)")
    seen.add(name)
    return name


def parse_bodies(
    top: Table,
    curves: tuple[np.ndarray, ...],
    names: tuple[str, ...],
    width: float | None,
    rho: float | None,
) -> tuple[tuple[BodySpec, ...], tuple[np.ndarray, ...], tuple[str, ...]]:
    """The ``[[body]]`` tables, and the curves and their names that stay beams."""
    bodies: list[BodySpec] = []
    seen: set[str] = set()
    taken: dict[str, str] = {}
    for t in top.tables("body"):
        name = _name(t, "", seen, "body")
        velocity = t.vector("velocity", (0.0, 0.0))
        omega = t.number("angular_velocity", 0.0)
        if t.has("from"):
            bodies.append(_from_curve(t, name, curves, names, width, rho, taken, velocity, omega))
            continue
        if t.has("joints"):
            t.raw("joints")
            raise t.error("joints", "applies to a body made of a curve (from = '<curve name>')")
        mass = t.number("mass", positive=True)
        inertia = t.number("inertia", positive=True)
        center = t.vector("center")
        angle = t.number("angle", V.BODY_ANGLE)
        if t.has("outline") and t.has("radius"):
            raise t.error("radius", "give either outline or radius, not both")
        outline: tuple[Point, ...] = ()
        if t.has("outline"):
            pts = t.points("outline")
            if len(pts) < 3:
                raise t.error("outline", f"a closed polygon needs at least 3 points, got {len(pts)}")
            if len(pts) > V.MAX_OUTLINE:
                raise t.error("outline", f"{len(pts):,} points, more than the limit of {V.MAX_OUTLINE:,}")
            outline = tuple((float(x), float(y)) for x, y in pts)
        radius = t.number("radius", 0.0, positive=True) if t.has("radius") else 0.0
        t.finish()
        bodies.append(
            BodySpec(name, mass, inertia, center, angle, velocity, omega, outline, radius, key=t.where)
        )
    keep = [i for i, n in enumerate(names) if n not in taken]
    if len(keep) < len(names) and not keep:
        raise InputError(
            top.file, "body", "every curve of the geometry is a body: a scenario needs at least one beam"
        )
    return tuple(bodies), tuple(curves[i] for i in keep), tuple(names[i] for i in keep)


def _from_curve(
    t: Table,
    name: str,
    curves: tuple[np.ndarray, ...],
    names: tuple[str, ...],
    width: float | None,
    rho: float | None,
    taken: dict[str, str],
    velocity: Point,
    omega: float,
) -> BodySpec:
    """A body made of the closed curve ``t["from"]``: its plate of ``width`` and ``rho``.

    The curve is every curve of that name or of a name ``<name>.<k>`` (the pieces into
    which an import splits a drawing's curve at its corners and where other curves
    touch it), joined into one loop."""
    curve = t.string("from")
    for key in FROM_EXCLUDES:
        if t.has(key):
            t.raw(key)
            raise t.error(key, f"a body made of a curve (from = {curve!r}) takes its {key} from the contour")
    pieces = [i for i, n in enumerate(names) if n == curve or n.startswith(curve + ".")]
    if not pieces:
        raise t.error("from", f"no curve named {curve!r}{did_you_mean(curve, names)}")
    for i in pieces:
        if names[i] in taken:
            raise t.error("from", f"curve {names[i]!r} is already body {taken[names[i]]!r}")
    if width is None or rho is None:
        raise t.error(
            "from",
            "a body made of a curve weighs its area times [section] width times [material] rho:"
            " give the section as height and width, and the material's rho",
        )
    points = join_loop([curves[i] for i in pieces])
    if points is None or not is_closed(points):
        raise t.error("from", f"curve {curve!r} is not closed (its end is not its start): it bounds no body")
    try:
        props = area_properties(points)
    except GeometryError as exc:
        raise t.error("from", f"curve {curve!r}: {exc}") from None
    joints = t.choice("joints", V.CONTOUR_JOINTS) if t.has("joints") else None
    t.finish()
    taken.update((names[i], name) for i in pieces)
    density = rho * width
    outline = tuple((float(x), float(y)) for x, y in outline_points(points, V.OUTLINE_SAMPLES))
    return BodySpec(
        name,
        density * props.area,
        density * props.polar,
        props.centroid,
        V.BODY_ANGLE,
        velocity,
        omega,
        outline,
        source=curve,
        contour=points,
        joints=joints,
        key=t.where,
    )


def _connects(t: Table, bodies: tuple[str, ...], what: str) -> tuple[str, str]:
    value = t.raw("connects")
    if not isinstance(value, list) or len(value) != 2 or not all(isinstance(v, str) for v in value):
        raise t.error("connects", f"must be two names [A, B], each a body's, {V.GROUND!r} or {V.BEAM!r}")
    for i, side in enumerate(value):
        if side not in bodies and side not in SIDES:
            options = (*bodies, *SIDES)
            raise t.error(
                f"connects[{i}]",
                f"no body named {side!r}{did_you_mean(side, options)} (a body's name, {V.GROUND!r} or {V.BEAM!r})",
            )
    a, b = value
    if a == b == V.GROUND:
        raise t.error("connects", f"both sides of the {what} are ground: it holds nothing")
    if a == b == V.BEAM:
        raise t.error("connects", "a joint of two beams is a curve joint: leave connects out (at and type)")
    if a == b:
        raise t.error("connects", f"both sides of the {what} are body {a!r}")
    return a, b


def parse_body_joint(t: Table, index: int, bodies: tuple[str, ...], seen: set[str]) -> BodyJointSpec:
    """A ``[[joint]]`` table with ``connects``."""
    name = _name(t, f"joint{index}", seen, "joint")
    a, b = _connects(t, bodies, "joint")
    kind = t.choice("type", V.BODY_JOINT_TYPES)
    at = as_vector(t, "at", t.raw("at"))
    direction = None
    if kind == "prismatic":
        direction = t.vector("direction")
        if not math.hypot(*direction) > 0:
            raise t.error(
                "direction", f"a prismatic joint needs a direction of nonzero length, got {list(direction)}"
            )
    elif t.has("direction"):
        t.raw("direction")
        raise t.error("direction", f"only a prismatic joint has a direction (this joint is {kind})")
    for key in ("angle", "stiffness", "damping"):
        if kind != "revolute" and t.has(key):
            t.raw(key)
            raise t.error(key, f"belongs to a revolute joint (this joint is {kind})")
    angle = None
    if t.has("angle"):
        if V.GROUND not in (a, b):
            raise t.error("angle", "a driven angle needs one side of the joint to be ground")
        if t.has("stiffness") or t.has("damping"):
            raise t.error("angle", "a driven joint takes no stiffness or damping (the drive holds the angle)")
        angle = time_value(t, "angle")
        try:
            start = angle(0.0)
        except Exception as exc:  # a domain error of the formula at t = 0
            raise t.error("angle", str(exc)) from None
        if abs(start) > 1e-12:
            raise t.error(
                "angle",
                f"is {start:.6g} at t = 0: the angle is measured from the reference, so it starts at 0",
            )
    stiffness = _not_negative(t, "stiffness")
    damping = _not_negative(t, "damping")
    t.finish()
    return BodyJointSpec(name, kind, (a, b), at, direction, angle, stiffness, damping, key=t.where)


def parse_spring(t: Table, index: int, bodies: tuple[str, ...], seen: set[str]) -> SpringSpec:
    """A ``[[spring]]`` table."""
    name = _name(t, f"spring{index}", seen, "spring")
    a, b = _connects(t, bodies, "spring")
    raw = t.raw("at")
    if not isinstance(raw, list) or len(raw) != 2 or not all(isinstance(p, list) for p in raw):
        raise t.error("at", f"must be two points [[x, y], [x, y]] (on A and on B), got {type_name(raw)}")
    at = (as_vector(t, "at[0]", raw[0]), as_vector(t, "at[1]", raw[1]))
    stiffness = t.number("stiffness", positive=True)
    damping = _not_negative(t, "damping")
    length = t.number("length", None)
    if length is not None and not length >= 0.0:
        raise t.error("length", f"must not be negative, got {length:g}")
    if length is None and math.dist(*at) == 0.0:
        raise t.error("at", "the two points coincide: give the spring's free length (length)")
    t.finish()
    return SpringSpec(name, (a, b), at, stiffness, damping, length, key=t.where)


def parse_torque(t: Table, bodies: tuple[str, ...]) -> tuple[str, float]:
    """``[[load]] type = "torque"``: the body's name and the torque (N m)."""
    for key in ("at", "force", "moment", "q", "pressure", "curve", "g"):
        if t.has(key):
            t.raw(key)
            raise t.error(key, "a torque load takes body and torque (and a time function)")
    body = t.string("body")
    if body not in bodies:
        raise t.error("body", f"no body named {body!r}{did_you_mean(body, bodies)}")
    return body, t.number("torque")


def body_names(bodies: tuple[BodySpec, ...]) -> tuple[str, ...]:
    return tuple(b.name for b in bodies)


def parse_mechanism(
    top: Table,
    connecting: list[tuple[int, Table]],
    curves: tuple[np.ndarray, ...],
    names: tuple[str, ...],
    width: float | None,
    rho: float | None,
) -> tuple[
    tuple[BodySpec, ...],
    tuple[np.ndarray, ...],
    tuple[str, ...],
    tuple[BodyJointSpec, ...],
    tuple[SpringSpec, ...],
]:
    """``[[body]]``, the ``[[joint]]`` tables with ``connects`` (``connecting``: with
    their index in the file) and ``[[spring]]``; the curves and their names that stay
    beams. A scenario without any of them does not import this module."""
    bodies, curves, names = parse_bodies(top, curves, names, width, rho)
    seen: set[str] = set()
    body_joints = tuple(parse_body_joint(j, i, body_names(bodies), seen) for i, j in connecting)
    seen = set()
    springs = tuple(parse_spring(s, i, body_names(bodies), seen) for i, s in enumerate(top.tables("spring")))
    return bodies, curves, names, body_joints, springs


__all__: list[Any] = [
    "BodyJointSpec",
    "BodySpec",
    "SpringSpec",
    "body_names",
    "parse_bodies",
    "parse_body_joint",
    "parse_mechanism",
    "parse_spring",
    "parse_torque",
]
