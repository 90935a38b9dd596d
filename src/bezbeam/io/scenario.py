"""Scenario files (TOML): the public contract of DESIGN.md, every key validated.

:func:`read_scenario` parses and checks a file and returns a :class:`Scenario`
(plain validated values); :meth:`Scenario.problem` builds the solver problem.
Every error is an :class:`~bezbeam.io.errors.InputError` naming the file, the key
path (e.g. ``material.E`` or ``load[2].force``) and what is wrong; unknown keys get a
did-you-mean.
"""

from __future__ import annotations

import csv
import difflib
import math
import os
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError

ELEMENTS = ("bezier", "ancf")
CONTINUITIES = ("C1", "C0")
MODELS = ("structural", "continuum")
SUPPORT_TYPES = ("pin", "clamp", "fixed")
ANALYSES = ("dynamic", "static", "modes")
INTEGRATORS = ("generalized-alpha", "radau", "bdf")
ENGINES = (
    "auto",
    "compiled",
    "numpy",
)  # = bezbeam.solver.dynamics.ENGINES, without loading the solver (test)
TIME_TYPES = ("constant", "ramp", "sine", "table")
JOINT_TYPES = ("rigid", "pin")
_REQUIRED = object()


class _Table:
    """A TOML table being validated: typed getters, and unknown keys reported at the end."""

    def __init__(self, file: str, where: str, data: Any) -> None:
        if not isinstance(data, dict):
            raise InputError(file, where, f"must be a table, got {_type(data)}")
        self.file, self.where, self.data, self.used = file, where, data, set()
        known = _KNOWN.get(_schema_name(where))
        for key in data if known is not None else ():
            if key not in known:  # report a misspelt key before the missing one it hides
                raise self.error(key, f"unknown key{_did_you_mean(key, known)}")

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, what: str) -> InputError:
        return InputError(self.file, self.path(key), what)

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = _REQUIRED) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is _REQUIRED:
                raise InputError(self.file, self.where or "top level", f"missing key '{key}'")
            return default
        return self.data[key]

    def number(
        self,
        key: str,
        default: Any = _REQUIRED,
        *,
        positive: bool = False,
        low: float | None = None,
        high: float | None = None,
    ) -> float:
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        value = _number(self, key, value)
        if positive and not value > 0:
            raise self.error(key, f"must be positive, got {value:g}")
        if low is not None and not value > low or high is not None and not value < high:
            raise self.error(key, f"must lie in ({low:g}, {high:g}), got {value:g}")
        return value

    def integer(self, key: str, default: Any = _REQUIRED, *, minimum: int = 1) -> int:
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_type(value)}")
        if value < minimum:
            raise self.error(key, f"must be at least {minimum}, got {value}")
        return value

    def boolean(self, key: str, default: Any = _REQUIRED) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_type(value)}")
        return value

    def choice(self, key: str, options: tuple[str, ...], default: Any = _REQUIRED) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or value not in options:
            hint = _did_you_mean(str(value), options) if isinstance(value, str) else ""
            raise self.error(key, f"must be one of {', '.join(options)}, got {value!r}{hint}")
        return value

    def string(self, key: str, default: Any = _REQUIRED) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_type(value)}")
        return value

    def vector(self, key: str, default: Any = _REQUIRED) -> tuple[float, float]:
        value = self.raw(key, default)
        if value is default and default is not _REQUIRED:
            return value
        return _vector(self, key, value)

    def points(self, key: str) -> np.ndarray:
        value = self.raw(key)
        if not isinstance(value, list) or not value:
            raise self.error(key, "must be a non-empty list of [x, y] points")
        return np.array([_vector(self, f"{key}[{i}]", p) for i, p in enumerate(value)])

    def table(self, key: str, default: Any = _REQUIRED) -> _Table:
        return _Table(self.file, self.path(key), self.raw(key, default))

    def tables(self, key: str) -> list[_Table]:
        value = self.raw(key, [])
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list):
            raise self.error(key, f"must be an array of tables ([[{key}]]), got {_type(value)}")
        return [_Table(self.file, f"{self.path(key)}[{i}]", v) for i, v in enumerate(value)]

    def finish(self) -> None:
        for key in self.data:
            if key not in self.used:
                known = tuple(k for k in _KNOWN.get(_schema_name(self.where), ()) if k != key)
                raise self.error(key, f"unknown key{_did_you_mean(key, known)}")


def _schema_name(where: str) -> str:
    """``load[2].time`` -> ``load.time``."""
    return re.sub(r"\[\d+\]", "", where)


_KNOWN: dict[str, tuple[str, ...]] = {
    "": (
        "title",
        "geometry",
        "section",
        "material",
        "mesh",
        "model",
        "support",
        "load",
        "analysis",
        "output",
        "joint",
    ),
    "geometry": ("line", "bezier", "file", "select", "scale", "tolerance", "curve"),
    "geometry.line": ("start", "end"),
    "geometry.curve": ("name", "bezier"),
    "section": ("height", "width", "area", "inertia", "shear_coefficient"),
    "material": ("E", "nu", "rho"),
    "mesh": ("element", "elements", "max_length", "continuity"),
    "model": ("elastic", "poisson_split", "curvature", "penalty"),
    "support": ("at", "type"),
    "load": ("type", "g", "at", "force", "moment", "ramp", "time"),
    "load.time": ("type", "duration", "frequency", "amplitude", "phase", "offset", "file"),
    "analysis": ("type", "t_end", "dt", "integrator", "rho_inf", "engine", "steps", "count"),
    "output": ("sensors", "every", "vtk", "render", "energies"),
    "joint": ("at", "type"),
}


def _did_you_mean(word: str, options: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _type(value: Any) -> str:
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a table",
    }.get(type(value), type(value).__name__)


def _number(t: _Table, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise t.error(key, f"must be a number, got {_type(value)}")
    if not math.isfinite(value):
        raise t.error(key, f"must be finite, got {value}")
    return float(value)


def _vector(t: _Table, key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise t.error(key, "must be a pair [x, y]")
    return (_number(t, f"{key}[0]", value[0]), _number(t, f"{key}[1]", value[1]))


Where = str | tuple[float, float]


@dataclass(frozen=True)
class SupportSpec:
    at: Where
    type: str


@dataclass(frozen=True)
class JointSpec:
    at: tuple[float, float]
    type: str


@dataclass(frozen=True)
class LoadSpec:
    type: str
    g: tuple[float, float] = (0.0, 0.0)
    at: Where = "end"
    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0
    time: dict = field(default_factory=lambda: {"type": "constant"})


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Units SI; ``path`` is the file it came from."""

    path: Path
    title: str
    curves: tuple[np.ndarray, ...]
    height: float
    width: float
    shear_coefficient: float | None
    E: float
    nu: float
    rho: float
    element: str = "bezier"
    elements: int | None = 8
    max_length: float | None = None
    continuity: str = "C1"
    elastic: str = "structural"
    poisson_split: bool = True
    curvature: str = "mean"
    penalty: float = 1.0
    supports: tuple[SupportSpec, ...] = ()
    loads: tuple[LoadSpec, ...] = ()
    analysis: str = "dynamic"
    t_end: float = 1.0
    dt: float = 1e-3
    integrator: str = "generalized-alpha"
    rho_inf: float = 0.8
    engine: str = "auto"
    steps: int = 10
    count: int = 6
    sensors: tuple[tuple[str, Where], ...] = (("end", "end"),)
    every: int = 10
    vtk: bool = True
    render: bool = False
    energies: bool = False
    curve_names: tuple[str, ...] = ("curve",)
    joints: tuple[JointSpec, ...] = ()

    def with_overrides(self, **changes: Any) -> Scenario:
        """A copy with command-line overrides (``None`` values are ignored), re-checked."""
        changes = {k: v for k, v in changes.items() if v is not None}
        if "elements" in changes:
            changes["max_length"] = None
        out = replace(self, **changes)
        file = str(self.path)
        if out.element == "ancf" and out.continuity == "C0":
            raise InputError(file, "mesh.continuity", "C0 needs element = 'bezier' (ANCF is C1)")
        for key in ("dt", "t_end"):
            if not getattr(out, key) > 0:
                raise InputError(file, f"analysis.{key}", f"must be positive, got {getattr(out, key):g}")
        if out.analysis == "dynamic" and out.dt > out.t_end:
            raise InputError(
                file, "analysis.dt", f"time step {out.dt:g} is longer than t_end = {out.t_end:g}"
            )
        if out.elements is not None and out.elements < 1:
            raise InputError(file, "mesh.elements", f"must be at least 1, got {out.elements}")
        return out

    def problem(self):
        """Build the :class:`bezbeam.solver.problem.Problem` of this scenario.

        Raises ``InputError`` for geometry the solver cannot mesh (e.g. a corner in a
        C1 beam).
        """
        from ..isogeo import GeometryError, as_chain, mesh_chains
        from ..solver.loads import Gravity, PointLoad
        from ..solver.problem import Problem, Support
        from ..solver.section import Material, Section

        file = str(self.path)
        try:
            chains = [as_chain(c) for c in self.curves]
            reference = mesh_chains(
                chains, elements=self.elements, max_length=self.max_length, continuity=self.continuity
            )
        except GeometryError as exc:
            raise InputError(file, "geometry", str(exc)) from None
        section = Section(self.height, self.width, self.shear_coefficient)
        material = Material(self.E, self.nu, self.rho)
        options: dict[str, Any] = {}
        if self.elastic == "structural":
            options = {"curvature": self.curvature, "penalty": self.penalty}
        else:
            options = {"poisson_split": self.poisson_split}
        supports = [Support(reference.nearest_node(s.at), s.type) for s in self.supports]
        loads: list[Any] = []
        for i, ld in enumerate(self.loads):
            time = _time_function(self, i, ld.time)
            if ld.type == "gravity":
                loads.append(Gravity(ld.g, time))
            else:
                loads.append(PointLoad(reference.nearest_node(ld.at), ld.force, ld.moment, time))
        joints = _find_joints(self, reference)
        try:
            problem = Problem(
                reference,
                self.element,
                section,
                material,
                self.elastic,
                options,
                supports,
                loads,
                joints=joints,
            )
        except (GeometryError, ValueError) as exc:  # e.g. contradicting supports, a too thick curved section
            raise InputError(file, "model", str(exc)) from None
        problem.sensors = [problem.sensor(name, at) for name, at in self.sensors]
        return problem


def _find_joints(scenario: Scenario, reference: Any) -> list[tuple[int, int, str]]:
    """Joints between the beams: end nodes that coincide (1e-9 of the structure's size).

    Every such meeting is a rigid joint unless a ``[[joint]]`` there says ``pin``; a
    ``[[joint]]`` that is at no meeting of beams is an error. Several beams meeting at
    one point are all joined to the first.
    """
    file = str(scenario.path)
    positions = reference.node_positions
    size = float(np.ptp(positions, axis=0).max()) or 1.0
    ends, node = [], 0
    for n in reference.beam_elements:
        ends += [node, node + n]
        node += n + 1
    groups: list[list[int]] = []
    for e in ends:
        for g in groups:
            if np.linalg.norm(positions[g[0]] - positions[e]) <= 1e-9 * size:
                g.append(e)
                break
        else:
            groups.append([e])
    groups = [g for g in groups if len(g) > 1]
    kinds = {}
    for i, j in enumerate(scenario.joints):
        hit = [
            k for k, g in enumerate(groups) if np.linalg.norm(positions[g[0]] - np.array(j.at)) <= 1e-6 * size
        ]
        if not hit:
            raise InputError(file, f"joint[{i}].at", f"no two curves meet at {list(j.at)}")
        kinds[hit[0]] = j.type
    return [(g[0], other, kinds.get(k, "rigid")) for k, g in enumerate(groups) for other in g[1:]]


def _time_function(scenario: Scenario, index: int, spec: dict):
    from ..solver import loads

    kind = spec["type"]
    if kind == "constant":
        return loads.constant
    if kind == "ramp":
        return loads.Ramp(spec.get("duration", scenario.t_end if scenario.analysis == "dynamic" else 1.0))
    if kind == "sine":
        return loads.Sine(
            spec["frequency"], spec.get("amplitude", 1.0), spec.get("phase", 0.0), spec.get("offset", 0.0)
        )
    return loads.Table(*_read_table(scenario, index, spec["file"]))


def _read_table(scenario: Scenario, index: int, name: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Two-column CSV ``t,f`` (a header row is allowed) for a tabulated time function."""
    where = f"load[{index}].time.file"
    path = scenario.path.parent / name
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(str(path), where, exc.strerror or "cannot read") from None
    ts: list[float] = []
    fs: list[float] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or row[0].lstrip().startswith("#"):
            continue
        try:
            t, f = (float(x) for x in row)
        except ValueError:
            if lineno == 1 and not ts:
                continue  # header
            raise InputError(str(path), f"line {lineno}", "expected two numbers t,f") from None
        if not (math.isfinite(t) and math.isfinite(f)):
            raise InputError(str(path), f"line {lineno}", "values must be finite")
        if ts and t <= ts[-1]:
            raise InputError(str(path), f"line {lineno}", "times must increase")
        ts.append(t)
        fs.append(f)
    if not ts:
        raise InputError(str(path), "", "no rows t,f")
    return tuple(ts), tuple(fs)


def _where(t: _Table, key: str, default: Any = _REQUIRED) -> Where:
    return _location(t, key, t.raw(key, default))


def _location(t: _Table, key: str, value: Any) -> Where:
    """``"start"``, ``"end"`` or an ``[x, y]`` reference point."""
    if isinstance(value, str):
        if value not in ("start", "end"):
            raise t.error(key, f"must be 'start', 'end' or [x, y], got {value!r}")
        return value
    return _vector(t, key, value)


def _cad_geometry(t: _Table) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """``geometry.file``: the curves of a CAD file, imported as `bezbeam import` does."""
    from .cad import read_cad
    from .cad.convert import import_curves

    name = t.string("file")
    select = t.raw("select", None)
    if select is not None and (not isinstance(select, list) or not all(isinstance(v, str) for v in select)):
        raise t.error("select", "must be a list of curve or layer names")
    tolerance = t.number("tolerance", None, positive=True)
    scale = t.number("scale", None, positive=True)
    t.finish()
    path = Path(t.file).parent / name
    result = import_curves(str(path), read_cad(path), tolerance=tolerance, scale=scale, select=select)
    return tuple(c.points for c in result.curves), tuple(c.name for c in result.curves)


def _geometry(t: _Table) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """The curves of ``[geometry]`` (control points, scaled) and their names."""
    given = [k for k in ("line", "bezier", "file", "curve") if t.has(k)]
    if len(given) != 1:
        raise InputError(
            t.file,
            "geometry",
            "give exactly one of line, bezier, file or [[geometry.curve]]"
            + (f" (found {', '.join(given)})" if given else ""),
        )
    kind = given[0]
    if kind != "file":
        for key in ("select", "tolerance"):
            if t.has(key):
                t.raw(key)
                raise t.error(key, "applies to a CAD file (geometry.file) only")
    if kind == "line":
        line = t.table("line")
        start, end = line.vector("start"), line.vector("end")
        line.finish()
        if start == end:
            raise line.error("end", "line start and end coincide")
        a, b = np.array(start), np.array(end)
        points = a + np.outer([0.0, 1 / 3, 2 / 3, 1.0], b - a)
    elif kind == "bezier":
        points = t.points("bezier")
    elif kind == "curve":
        curves = t.tables("curve")
        if not curves:
            raise t.error("curve", "give at least one [[geometry.curve]] table")
        names, chains = [], []
        for i, c in enumerate(curves):
            names.append(c.string("name", f"curve{i}"))
            pts = c.points("bezier")
            c.finish()
            if len(pts) < 4 or (len(pts) - 1) % 3:
                raise c.error(
                    "bezier", f"a chain of cubic segments needs 3n+1 control points, got {len(pts)}"
                )
            chains.append(pts)
        if len(set(names)) != len(names):
            raise t.error("curve", "curve names must be unique")
        scale = t.number("scale", 1.0, positive=True)
        t.finish()
        return tuple(c * scale for c in chains), tuple(names)
    else:
        return _cad_geometry(t)
    if len(points) < 4 or (len(points) - 1) % 3:
        raise t.error(kind, f"a chain of cubic segments needs 3n+1 control points, got {len(points)}")
    scale = t.number("scale", 1.0, positive=True)
    t.finish()
    return (points * scale,), ("curve",)


def _time_spec(t: _Table) -> dict:
    kind = t.choice("type", TIME_TYPES)
    spec: dict[str, Any] = {"type": kind}
    if kind == "ramp":
        if t.has("duration"):
            spec["duration"] = t.number("duration", positive=True)
    elif kind == "sine":
        spec["frequency"] = t.number("frequency", positive=True)
        for key in ("amplitude", "phase", "offset"):
            if t.has(key):
                spec[key] = t.number(key)
    elif kind == "table":
        spec["file"] = t.string("file")
    t.finish()
    return spec


def _load(t: _Table) -> LoadSpec:
    kind = t.choice("type", ("gravity", "point"))
    time: dict = {"type": "constant"}
    if t.has("ramp") and t.has("time"):
        raise t.error("ramp", "give either ramp or time, not both")
    if t.has("ramp"):
        t.choice("ramp", ("linear",))
        time = {"type": "ramp"}
    if t.has("time"):
        time = _time_spec(t.table("time"))
    if kind == "gravity":
        for key in ("at", "force", "moment"):
            if t.has(key):
                raise t.error(key, "a gravity load acts everywhere: it takes only g (and a time function)")
        spec = LoadSpec("gravity", g=t.vector("g", (0.0, -9.81)), time=time)
    else:
        force = t.vector("force", (0.0, 0.0))
        moment = t.number("moment", 0.0)
        if force == (0.0, 0.0) and moment == 0.0 and not (t.has("force") or t.has("moment")):
            raise InputError(t.file, t.where, "a point load needs force = [fx, fy] or moment = m")
        spec = LoadSpec("point", at=_where(t, "at"), force=force, moment=moment, time=time)
    t.finish()
    return spec


def parse_scenario(file: str, data: dict) -> Scenario:
    """Validate a parsed TOML document; ``file`` names it in errors."""
    top = _Table(file, "", data)
    title = top.string("title", "")
    curves, names = _geometry(top.table("geometry"))
    joints = []
    for joint in top.tables("joint"):
        joints.append(
            JointSpec(_vector(joint, "at", joint.raw("at")), joint.choice("type", JOINT_TYPES, "rigid"))
        )
        joint.finish()
    sec = top.table("section")
    if (sec.has("height") or sec.has("width")) and (sec.has("area") or sec.has("inertia")):
        raise InputError(file, "section", "give either height and width, or area and inertia")
    if sec.has("height") or sec.has("width"):
        height, width = sec.number("height", positive=True), sec.number("width", positive=True)
    else:
        area, inertia = sec.number("area", positive=True), sec.number("inertia", positive=True)
        height = math.sqrt(12.0 * inertia / area)
        width = area / height
    shear = sec.number("shear_coefficient", None, positive=True)
    sec.finish()
    mat = top.table("material")
    E = mat.number("E", positive=True)
    nu = mat.number("nu", 0.3, low=-1.0, high=0.5)
    rho = mat.number("rho", positive=True)
    mat.finish()
    mesh = top.table("mesh", {})
    element = mesh.choice("element", ELEMENTS, "bezier")
    if mesh.has("elements") and mesh.has("max_length"):
        raise InputError(file, "mesh", "give either elements or max_length, not both")
    elements = mesh.integer("elements", None if mesh.has("max_length") else 8)
    max_length = mesh.number("max_length", None, positive=True)
    continuity = mesh.choice("continuity", CONTINUITIES, "C1")
    if element == "ancf" and continuity == "C0":
        raise mesh.error("continuity", "C0 needs element = 'bezier' (ANCF is C1)")
    mesh.finish()
    model = top.table("model", {})
    elastic = model.choice("elastic", MODELS, "structural")
    poisson_split = model.boolean("poisson_split", True)
    curvature = model.choice("curvature", ("mean", "gauss"), "mean")
    penalty = model.number("penalty", 1.0, positive=True)
    model.finish()
    supports = []
    for s in top.tables("support"):
        supports.append(SupportSpec(_where(s, "at"), s.choice("type", SUPPORT_TYPES)))
        s.finish()
    loads = tuple(_load(t) for t in top.tables("load"))
    an = top.table("analysis", {})
    analysis = an.choice("type", ANALYSES, "dynamic")
    t_end = an.number("t_end", 1.0, positive=True)
    dt = an.number("dt", 1e-3, positive=True)
    if dt > t_end:
        raise an.error("dt", f"time step {dt:g} is longer than t_end = {t_end:g}")
    integrator = an.choice("integrator", INTEGRATORS, "generalized-alpha")
    rho_inf = an.number("rho_inf", 0.8)
    if not 0.0 <= rho_inf <= 1.0:
        raise an.error("rho_inf", f"must lie in [0, 1], got {rho_inf:g}")
    engine = an.choice("engine", ENGINES, "auto")
    steps = an.integer("steps", 10)
    count = an.integer("count", 6)
    an.finish()
    out = top.table("output", {})
    raw_sensors = out.raw("sensors", ["end"])
    if not isinstance(raw_sensors, list):
        raise out.error("sensors", "must be a list of 'start', 'end' or [x, y]")
    sensors = []
    for i, s in enumerate(raw_sensors):
        where = _location(out, f"sensors[{i}]", s)
        name = where if isinstance(where, str) else f"p{i}"
        sensors.append((name, where))
    every = out.integer("every", 10)
    vtk = out.boolean("vtk", True)
    render = out.boolean("render", False)
    energies = out.boolean("energies", False)
    out.finish()
    top.finish()
    if not supports and analysis == "static":
        raise InputError(file, "support", "a static analysis needs at least one [[support]]")
    return Scenario(
        path=Path(file),
        title=title,
        curves=curves,
        curve_names=names,
        joints=tuple(joints),
        height=height,
        width=width,
        shear_coefficient=shear,
        E=E,
        nu=nu,
        rho=rho,
        element=element,
        elements=elements,
        max_length=max_length,
        continuity=continuity,
        elastic=elastic,
        poisson_split=poisson_split,
        curvature=curvature,
        penalty=penalty,
        supports=tuple(supports),
        loads=loads,
        analysis=analysis,
        t_end=t_end,
        dt=dt,
        integrator=integrator,
        rho_inf=rho_inf,
        engine=engine,
        steps=steps,
        count=count,
        sensors=tuple(sensors),
        every=every,
        vtk=vtk,
        render=render,
        energies=energies,
    )


def read_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file."""
    file = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise InputError(file, "", exc.strerror or "cannot read") from None
    try:
        document = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(file, f"byte {exc.start}", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(file, "", f"TOML syntax: {exc}") from None
    return parse_scenario(file, document)
