"""Writing scenario files: the runnable scenario of an imported drawing, and the inline
tables of parsed values (:func:`time_toml`) that read back to the same values."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ... import vocabulary as V
from ..cad.chains import Import

Point = tuple[float, float]


@dataclass(frozen=True)
class Setup:
    """What goes around the imported curves: supports ``(type, at, why)``, point loads
    ``(at, force, why)``, sensors ``(at, why)`` (``at`` in metres), the analysis, the
    continuity the chains need (``"C0"`` when they have kinks) and the section height
    (``None``: 1 % of the drawing's size)."""

    supports: tuple[tuple[str, Point, str], ...] = ()
    loads: tuple[tuple[Point, Point, str], ...] = ()
    sensors: tuple[tuple[Point, str], ...] = ()
    analysis: str = "static"
    continuity: str = V.CONTINUITY
    height: float | None = None
    gravity: bool = True


def section_height(result: Import) -> float:
    """The default section: 1 % of the drawing's size (bounding-box diagonal), 3 digits."""
    (x0, y0), (x1, y1) = result.box
    size = float(np.hypot(x1 - x0, y1 - y0)) or 1.0
    return float(f"{0.01 * size:.3g}")


def _xy(p: Point) -> str:
    return f"[{float(p[0])!r}, {float(p[1])!r}]"


def scenario_toml(
    result: Import,
    source: str,
    elements: int | None = None,
    max_length: float | None = None,
    setup: Setup | None = None,
) -> str:
    """A runnable scenario for the imported curves: a steel rectangle of 1 % of the
    drawing's size, ``setup``'s supports (default: a clamp at the start), gravity and
    point loads, sensors (default: ``end``), static (edit to taste)."""
    setup = Setup(supports=(("clamp", (np.nan, np.nan), "start"),)) if setup is None else setup
    h = setup.height if setup.height is not None else section_height(result)
    lines = [
        f"# Imported by `bezbeam import` from {source}",
        f"# {len(result.curves)} curves, {result.segments} segments, {result.loops} loops;"
        f" plane {result.plane}; scale {result.scale:g} m per file unit ({result.unit}).",
        "# Section, material, supports, loads and analysis are defaults: edit them.",
        f"title = {json.dumps(source)}",
        "",
        "[geometry]",
    ]
    for c in result.curves:
        note = "exact" if c.exact else f"max deviation {c.deviation:.2e} m"
        members = f"; {len(c.members)} entities: {', '.join(c.members[:4])}" if len(c.members) > 1 else ""
        more = " ..." if len(c.members) > 4 else ""
        kinks = f"{c.kinks} kink{'s' if c.kinks != 1 else ''}"
        shape = (", closed" if c.closed else "") + (f", {kinks}" if c.kinks else "")
        lines += [
            "",
            "[[geometry.curve]]",
            f"# {c.entity}, degree {c.degree}, {c.segments} cubic segments, {note}; loop {c.loop}{shape}"
            f"{members}{more}",
            f"name = {json.dumps(c.name)}",
            "bezier = [",
            *[f"    [{x!r}, {y!r}]," for x, y in c.points.tolist()],
            "]",
        ]
    mesh = (
        f"max_length = {max_length!r}"
        if max_length is not None
        else f"elements = {elements or max(V.ELEMENT_COUNT, result.segments)}"
    )
    lines += [
        "",
        "[section]",
        f"height = {h!r}",
        f"width = {h!r}",
        "",
        "[material]",
        "E = 2.1e11",
        "nu = 0.3",
        "rho = 7850.0",
        "",
        "[mesh]",
        'element = "bezier"',
        mesh,
    ]
    if setup.continuity != V.CONTINUITY:
        lines.append(f'continuity = "{setup.continuity}"  # kinks at the corners inside the curves')
    for kind, at, why in setup.supports:
        where = '"start"' if np.isnan(at[0]) else _xy(at)
        lines += ["", "[[support]]", *_comment(why), f"at = {where}", f'type = "{kind}"']
    if setup.gravity:
        lines += ["", "[[load]]", 'type = "gravity"', f"g = {list(V.GRAVITY)!r}"]
    for at, force, why in setup.loads:
        lines += [
            "",
            "[[load]]",
            *_comment(why),
            'type = "point"',
            f"at = {_xy(at)}",
            f"force = {_xy(force)}",
        ]
    lines += ["", "[analysis]", f'type = "{setup.analysis}"']
    if setup.analysis == "static":
        lines.append("steps = 5")
    elif setup.analysis == "dynamic":
        lines += ["t_end = 0.05", "dt = 0.001"]
    sensors = ", ".join(_xy(at) for at, _ in setup.sensors) if setup.sensors else '"end"'
    lines += ["", "[output]"]
    lines += [f"# sensor p{i}: {why}" for i, (_, why) in enumerate(setup.sensors) if why]
    lines += [f"sensors = [{sensors}]", ""]
    return "\n".join(lines)


def _comment(why: str) -> list[str]:
    return [f"# {why}"] if why else []


TIME_KEYS = {
    "constant": (),
    "ramp": ("duration",),
    "sine": ("frequency", "amplitude", "phase", "offset"),
    "table": ("file",),
    "expression": ("f",),
}
"""The keys of each time function as the scenario file writes them."""


def time_toml(spec: dict) -> str:
    """A parsed ``time`` spec (:attr:`~bezbeam.io.scenario.LoadSpec.time`) as the inline
    TOML table it reads from, e.g. ``{ type = "expression", f = "sin(2*pi*t)" }``."""
    parts = [f"type = {json.dumps(spec['type'])}"]
    for key in TIME_KEYS[spec["type"]]:
        if key in spec:
            value = spec[key]
            parts.append(f"{key} = {json.dumps(value) if isinstance(value, str) else repr(float(value))}")
    return "{ " + ", ".join(parts) + " }"


assert set(TIME_KEYS) == set(V.TIME_TYPES)


def _num(value: float) -> str:
    return repr(float(value))


def _pair(p: Point) -> str:
    return f"[{_num(p[0])}, {_num(p[1])}]"


def mechanism_toml(bodies: tuple, joints: tuple, springs: tuple, torques: tuple = ()) -> str:
    """The ``[[body]]``, ``[[joint]]`` (with ``connects``), ``[[spring]]`` and torque
    ``[[load]]`` tables of parsed specs (:mod:`bezbeam.io.scenario.bodies`; ``torques``
    the :class:`~bezbeam.io.scenario.LoadSpec` of type ``torque``), as a scenario file
    writes them: read back, they give the same specs."""
    lines: list[str] = []
    for b in bodies:
        lines += ["", "[[body]]", f"name = {json.dumps(b.name)}"]
        if b.source is not None:
            lines.append(f"from = {json.dumps(b.source)}")
            if b.joints is not None:
                lines.append(f"joints = {json.dumps(b.joints)}")
        else:
            lines += [f"mass = {_num(b.mass)}", f"inertia = {_num(b.inertia)}", f"center = {_pair(b.center)}"]
            if b.angle != V.BODY_ANGLE:
                lines.append(f"angle = {_num(b.angle)}")
            if b.outline:
                lines.append("outline = [" + ", ".join(_pair(p) for p in b.outline) + "]")
            if b.radius:
                lines.append(f"radius = {_num(b.radius)}")
        if b.velocity != (0.0, 0.0):
            lines.append(f"velocity = {_pair(b.velocity)}")
        if b.angular_velocity:
            lines.append(f"angular_velocity = {_num(b.angular_velocity)}")
    for j in joints:
        lines += [
            "",
            "[[joint]]",
            f"name = {json.dumps(j.name)}",
            f"type = {json.dumps(j.type)}",
            f"connects = {json.dumps(list(j.connects))}",
            f"at = {_pair(j.at)}",
        ]
        if j.direction is not None:
            lines.append(f"direction = {_pair(j.direction)}")
        if j.angle is not None:
            lines.append(f"angle = {json.dumps(j.angle.text)}")
        for key in ("stiffness", "damping"):
            if getattr(j, key):
                lines.append(f"{key} = {_num(getattr(j, key))}")
    for s in springs:
        lines += [
            "",
            "[[spring]]",
            f"name = {json.dumps(s.name)}",
            f"connects = {json.dumps(list(s.connects))}",
            f"at = [{_pair(s.at[0])}, {_pair(s.at[1])}]",
            f"stiffness = {_num(s.stiffness)}",
        ]
        if s.damping:
            lines.append(f"damping = {_num(s.damping)}")
        if s.length is not None:
            lines.append(f"length = {_num(s.length)}")
    for ld in torques:
        lines += [
            "",
            "[[load]]",
            'type = "torque"',
            f"body = {json.dumps(ld.body)}",
            f"torque = {_num(ld.torque)}",
        ]
        if ld.time.get("type", "constant") != "constant":
            lines.append(f"time = {time_toml(ld.time)}")
    return "\n".join(lines) + "\n"
