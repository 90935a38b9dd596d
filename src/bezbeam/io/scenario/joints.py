"""The ``[[joint]]`` tables: which are curve joints (no ``connects``: where two curves
of the drawing meet, parsed here) and which join bodies or sides (with ``connects``:
:mod:`.bodies`, imported only by the scenarios that have them)."""

from __future__ import annotations

from ... import vocabulary as V
from .schema import Table, as_vector

Point = tuple[float, float]


def split_joints(top: Table) -> tuple[list[Table], list[tuple[int, Table]]]:
    """The ``[[joint]]`` tables: curve joints (no ``connects``) and body joints with their
    index in the file."""
    curve: list[tuple[int, Table]] = []
    body: list[tuple[int, Table]] = []
    for i, t in enumerate(top.tables("joint")):
        (body if t.has("connects") else curve).append((i, t))
    return [t for _, t in curve], body


BODY_JOINT_KEYS = ("name", "direction", "angle", "stiffness", "damping")
"""Keys of a body joint that a curve joint (no ``connects``) does not take."""


def parse_curve_joint(t: Table) -> tuple[Point, str]:
    """A ``[[joint]]`` without ``connects``: where two curves meet, ``rigid`` or ``pin``
    (``fixed`` and ``revolute`` say the same)."""
    for key in BODY_JOINT_KEYS:
        if t.has(key):
            t.raw(key)
            raise t.error(key, "belongs to a joint with connects = [A, B]; a curve joint takes at and type")
    at = as_vector(t, "at", t.raw("at"))
    if t.data.get("type") == "prismatic":
        raise t.error("type", "a prismatic joint joins two sides: give connects = [A, B]")
    kind = t.choice("type", (*V.JOINT_TYPES, *V.CURVE_JOINT_ALIASES), V.JOINT_TYPES[0])
    t.finish()
    return at, V.CURVE_JOINT_ALIASES.get(kind, kind)
