"""Time functions of a scenario file (a number or a formula) and what the supports
and ``[initial]`` hold: sliders, prescribed motion, the initial state (issue 14)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ... import vocabulary as V
from .schema import REQUIRED, Table, type_name

if TYPE_CHECKING:  # the formula package is imported by the scenarios that hold a time function
    from ...formula import Formula

Where = str | tuple[float, float]
"""``"start"``, ``"end"`` or an ``[x, y]`` reference point."""


@dataclass(frozen=True)
class SupportSpec:
    """A support; a slider's line runs along ``direction``; ``motion`` maps ``x``, ``y``,
    ``angle`` (:data:`bezbeam.vocabulary.MOTION_KEYS`, those given) to their time
    functions (a number is a constant :class:`~bezbeam.formula.Formula`)."""

    at: Where
    type: str
    direction: tuple[float, float] | None = None
    motion: dict[str, Formula] = field(default_factory=dict)


@dataclass(frozen=True)
class InitialSpec:
    """``[initial]``: the rigid velocity field ``velocity + angular_velocity J (r -
    center)``, or (``static``) the static equilibrium under the loads at ``t = 0``."""

    velocity: tuple[float, float] = (0.0, 0.0)
    angular_velocity: float = 0.0
    center: tuple[float, float] = V.INITIAL_CENTER
    static: bool = False

    @property
    def moving(self) -> bool:
        return self.velocity != (0.0, 0.0) or self.angular_velocity != 0.0


def _formula(t: Table, key: str, text: Any) -> Formula:
    """``text`` parsed as a formula in ``t``; errors name the key."""
    from ...errors import FormulaError
    from ...formula import parse_formula

    if not isinstance(text, str):
        raise t.error(key, f"must be a formula in t (a string), got {type_name(text)}")
    try:
        return parse_formula(text)
    except FormulaError as exc:
        raise t.error(key, str(exc)) from None


def time_value(t: Table, key: str, default: Any = REQUIRED) -> Formula:
    """``t[key]`` as a function of time: a number (a constant), a formula in ``t`` (a
    string), or ``{ type = "expression", f = "..." }``; ``default`` (a number) when the
    key is missing. Errors name the key, e.g. ``support[0].motion.angle``."""
    from ...formula import Formula

    value = t.raw(key, default)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise t.error(key, f"must be finite, got {value}")
        return Formula.constant(value)
    if isinstance(value, dict):
        spec = Table(t.file, t.path(key), value)
        spec.choice("type", ("expression",))
        formula = _formula(spec, "f", spec.raw("f"))
        spec.finish()
        return formula
    if not isinstance(value, str):
        raise t.error(key, f"must be a number or a formula in t (a string), got {type_name(value)}")
    return _formula(t, key, value)


def support_spec(t: Table, at: Where) -> SupportSpec:
    kind = t.choice("type", V.SUPPORT_TYPES)
    direction = None
    if kind == "slider":
        direction = t.vector("direction")
        if not math.hypot(*direction) > 0:
            raise t.error(
                "direction", f"a slider's line needs a direction of nonzero length, got {list(direction)}"
            )
    elif t.has("direction"):
        raise t.error("direction", f"only a slider has a direction (this support is a {kind})")
    motion: dict[str, Formula] = {}
    if t.has("motion"):
        m = t.table("motion")
        for key in V.MOTION_KEYS:
            if not m.has(key):
                continue
            if key == "angle" and kind not in V.TURNING_SUPPORTS:
                m.raw(key)
                raise m.error(
                    key, f"a {kind} lets the cross-section turn: only a clamp or fixed support can turn it"
                )
            motion[key] = time_value(m, key)
        m.finish()
    t.finish()
    return SupportSpec(at, kind, direction, motion)


def initial_spec(t: Table) -> InitialSpec:
    velocity = t.vector("velocity", (0.0, 0.0))
    angular = t.number("angular_velocity", 0.0)
    if t.has("center") and not t.has("angular_velocity"):
        raise t.error("center", "the center of a rotation needs angular_velocity")
    center = t.vector("center", V.INITIAL_CENTER)
    static = t.boolean("static", False)
    if static and (t.has("velocity") or t.has("angular_velocity")):
        raise t.error(
            "static", "starts at rest in equilibrium: give either static = true or a velocity field"
        )
    t.finish()
    return InitialSpec(velocity, angular, center, static)
