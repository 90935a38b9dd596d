"""Scenario files (TOML): the public contract of docs/scenario.md, every key validated.

:func:`read_scenario` parses and checks a file and returns a :class:`Scenario`
(plain validated values; :func:`bezbeam.study.build.build_problem` turns it into a
solver problem). Every error is an :class:`~bezbeam.errors.InputError` naming the
file, the key path (e.g. ``material.E`` or ``load[2].force``) and what is wrong;
unknown keys get a did-you-mean. :meth:`Scenario.with_overrides` changes keys of the
parsed document and validates it again through the same parser.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ... import vocabulary as V
from ...errors import GeometryError, InputError
from ...isogeo.bezier import as_chain, chain_from_line
from .joints import parse_curve_joint, split_joints
from .limits import check_cad_file, check_limits, check_nesting, read_table_text, read_toml_bytes
from .motion import InitialSpec, SupportSpec, Where, _formula, initial_spec, support_spec
from .schema import REQUIRED, Table, as_vector, did_you_mean, type_name

if TYPE_CHECKING:  # .bodies is imported by the scenarios with bodies, body joints, springs
    from .bodies import BodyJointSpec, BodySpec, SpringSpec
    from .parts import JointSpec, MassSpec, Resultants  # by those with these parts


@dataclass(frozen=True)
class LoadSpec:
    """A load; ``time`` is the time function: ``{"type": ...}`` with its parameters (a
    tabulated one carries its rows as ``t`` and ``f``, an expression its text as ``f``
    and the parsed :class:`~bezbeam.formula.Formula` as ``formula``). A distributed load
    has ``q`` (N/m of reference length), ``pressure`` (N/m, follower) and ``curve`` (a
    curve's name; ``None``: every curve). A torque load has ``body`` (its name) and
    ``torque`` (N m, counter-clockwise)."""

    type: str
    g: tuple[float, float] = V.GRAVITY
    at: Where = "end"
    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0
    time: dict = field(default_factory=lambda: {"type": "constant"})
    q: tuple[float, float] = (0.0, 0.0)
    pressure: float = 0.0
    curve: str | None = None
    body: str | None = None
    torque: float = 0.0


OVERRIDES = {
    "element": "mesh.element",
    "elements": "mesh.elements",
    "max_length": "mesh.max_length",
    "continuity": "mesh.continuity",
    "elastic": "model.elastic",
    "poisson_split": "model.poisson_split",
    "curvature": "model.curvature",
    "axial_strain": "model.axial_strain",
    "penalty": "model.penalty",
    "analysis": "analysis.type",
    "t_end": "analysis.t_end",
    "dt": "analysis.dt",
    "integrator": "analysis.integrator",
    "rho_inf": "analysis.rho_inf",
    "engine": "analysis.engine",
    "steps": "analysis.steps",
    "path_following": "analysis.path",
    "count": "analysis.count",
    "every": "output.every",
    "vtk": "output.vtk",
    "render": "output.render",
    "energies": "output.energies",
    "plot": "output.plot",
}
"""The fields :meth:`Scenario.with_overrides` takes, and the key each one sets."""

APPLIES = {
    "dynamic": ("t_end", "dt", "integrator", "rho_inf", "engine"),
    "static": ("steps",),
    "modes": ("count",),
}
"""Overrides that mean something for one analysis only: given for another, an error."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Units SI; ``path`` is the file it came from, ``document``
    the parsed TOML it was validated from.

    The section is a rectangle ``height x width`` or an ``area`` + ``inertia`` pair of
    the material ``E, nu, rho``, or, with ``resultants``, the section resultants; then
    ``height`` is the drawn height (``None``: the solver's default) and ``width``, ``E``
    and ``rho`` are ``None``. The solver's :class:`~bezbeam.solver.section.Section` is
    made of these by :func:`bezbeam.study.build.scenario_section`.
    """

    path: Path
    title: str
    curves: tuple[np.ndarray, ...]
    height: float | None
    width: float | None
    shear_coefficient: float | None
    E: float | None
    nu: float
    rho: float | None
    element: str = V.ELEMENT
    elements: int | None = V.ELEMENT_COUNT
    max_length: float | None = None
    continuity: str = V.CONTINUITY
    elastic: str = V.MODEL
    poisson_split: bool = V.POISSON_SPLIT
    curvature: str = V.CURVATURE
    axial_strain: str = V.AXIAL_STRAIN
    penalty: float = V.PENALTY
    supports: tuple[SupportSpec, ...] = ()
    loads: tuple[LoadSpec, ...] = ()
    initial: InitialSpec = field(default_factory=InitialSpec)
    analysis: str = V.ANALYSIS
    t_end: float = V.T_END
    dt: float = V.DT
    integrator: str = V.INTEGRATOR
    rho_inf: float = V.RHO_INF
    engine: str = V.ENGINE
    steps: int = V.STATIC_STEPS
    path_following: str = V.STATIC_PATH
    """``analysis.path``: ``"load"`` (load steps) or ``"arc-length"`` (continuation)."""
    count: int = V.MODE_COUNT
    sensors: tuple[tuple[str, Where], ...] = tuple((s, s) for s in V.SENSORS)
    every: int = V.EVERY
    vtk: bool = V.VTK
    render: bool = V.RENDER
    energies: bool = V.ENERGIES
    plot: bool = V.PLOT
    curve_names: tuple[str, ...] = ("curve",)
    joints: tuple[JointSpec, ...] = ()
    resultants: Resultants | None = None
    area: float | None = None
    inertia: float | None = None
    masses: tuple[MassSpec, ...] = ()
    retardation: float = V.RETARDATION
    """``[material] retardation`` (s): Kelvin-Voigt material damping (0: none)."""
    bodies: tuple[BodySpec, ...] = ()
    body_joints: tuple[BodyJointSpec, ...] = ()
    """The ``[[joint]]`` tables with ``connects`` (``joints``: those between curves)."""
    springs: tuple[SpringSpec, ...] = ()
    drawn: tuple = field(default=(), repr=False, compare=False)
    """The geometry's curves and names before ``from`` bodies took theirs (for overrides)."""
    document: dict = field(default_factory=dict, repr=False, compare=False)

    def with_overrides(self, **changes: Any) -> Scenario:
        """A copy with some keys changed (``None`` values are ignored; names in
        :data:`OVERRIDES`), validated again by :func:`parse_scenario`.

        ``elements`` replaces a ``max_length`` and the other way round. An override that
        does not apply to the analysis (``t_end`` for a static one, ...) is an error.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        unknown = sorted(set(changes) - set(OVERRIDES))
        if unknown:
            raise TypeError(f"with_overrides() got unknown fields {unknown}; use {sorted(OVERRIDES)}")
        if not changes:
            return self
        doc = copy.deepcopy(self.document)
        for name, value in changes.items():
            table, key = OVERRIDES[name].split(".")
            section = doc.setdefault(table, {})
            if not isinstance(section, dict):
                raise InputError(str(self.path), table, "must be a table")
            section[key] = value
            if name in ("elements", "max_length"):
                section.pop("max_length" if name == "elements" else "elements", None)
        result = parse_scenario(str(self.path), doc, reuse=self)
        for analysis, names in APPLIES.items():
            for name in names:
                if name in changes and result.analysis != analysis:
                    raise InputError(
                        str(self.path),
                        OVERRIDES[name],
                        f"applies to a {analysis} analysis, and this one is {result.analysis}"
                        f" (set analysis = {analysis!r} too: --analysis {analysis})",
                    )
        return result


def _time_table(t: Table, key: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Two-column CSV ``t,f`` (a header row is allowed) of a tabulated time function,
    named relative to the scenario file."""
    import csv

    name = t.string(key)
    where = t.path(key)
    path = Path(t.file).parent / name
    text = read_table_text(t.file, where, path)
    ts: list[float] = []
    fs: list[float] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if len(ts) >= V.MAX_TABLE_ROWS:
            raise InputError(str(path), f"line {lineno}", f"more than the limit of {V.MAX_TABLE_ROWS:,} rows")
        if not row or row[0].lstrip().startswith("#"):
            continue
        try:
            time, f = (float(x) for x in row)
        except ValueError:
            if lineno == 1 and not ts:
                continue  # header
            raise InputError(str(path), f"line {lineno}", "expected two numbers t,f") from None
        if not (math.isfinite(time) and math.isfinite(f)):
            raise InputError(str(path), f"line {lineno}", "values must be finite")
        if ts and time <= ts[-1]:
            raise InputError(str(path), f"line {lineno}", "times must increase")
        ts.append(time)
        fs.append(f)
    if not ts:
        raise InputError(str(path), "", "no rows t,f")
    return tuple(ts), tuple(fs)


def _where(t: Table, key: str, default: Any = REQUIRED) -> Where:
    return _location(t, key, t.raw(key, default))


def _location(t: Table, key: str, value: Any) -> Where:
    """``"start"``, ``"end"`` or an ``[x, y]`` reference point."""
    if isinstance(value, str):
        if value not in V.LOCATIONS:
            raise t.error(key, f"must be 'start', 'end' or [x, y], got {value!r}")
        return value
    return as_vector(t, key, value)


def _cad_geometry(t: Table, kinks: bool) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
    """``geometry.file``: the curves of a CAD file, imported as `bezbeam import` does
    (chained through corners when the mesh is C0, ``kinks``)."""
    from ..cad import read_drawing
    from ..cad.chains import import_curves

    name = t.string("file")
    select = t.raw("select", None)
    if select is not None and (not isinstance(select, list) or not all(isinstance(v, str) for v in select)):
        raise t.error("select", "must be a list of curve or layer names")
    tolerance = t.number("tolerance", None, positive=True)
    scale = t.number("scale", None, positive=True)
    t.finish()
    path = Path(t.file).parent / name
    check_cad_file(t.file, t.path("file"), path)
    result = import_curves(
        str(path), read_drawing(path), tolerance=tolerance, scale=scale, select=select, kinks=kinks
    )
    return tuple(c.points for c in result.curves), tuple(c.name for c in result.curves)


def _chain_points(t: Table, key: str, points: np.ndarray) -> np.ndarray:
    """``points`` checked as the control points of a chain of cubic segments."""
    try:
        as_chain(points)
    except GeometryError as exc:
        raise t.error(key, str(exc)) from None
    return points


def _geometry(t: Table, kinks: bool = False) -> tuple[tuple[np.ndarray, ...], tuple[str, ...]]:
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
        try:
            points = chain_from_line(np.array(start), np.array(end))[0]
        except GeometryError as exc:
            raise line.error("end", str(exc)) from None
    elif kind == "bezier":
        points = t.points("bezier")
    elif kind == "curve":
        curves = t.tables("curve")
        if not curves:
            raise t.error("curve", "give at least one [[geometry.curve]] table")
        names, chains = [], []
        for i, c in enumerate(curves):
            names.append(c.string("name", f"curve{i}"))
            pts = _chain_points(c, "bezier", c.points("bezier"))
            c.finish()
            chains.append(pts)
        if len(set(names)) != len(names):
            raise t.error("curve", "curve names must be unique")
        scale = t.number("scale", 1.0, positive=True)
        t.finish()
        return tuple(c * scale for c in chains), tuple(names)
    else:
        return _cad_geometry(t, kinks)
    points = _chain_points(t, kind, points)
    scale = t.number("scale", 1.0, positive=True)
    t.finish()
    return (points * scale,), ("curve",)


RECTANGLE_KEYS = ("width", "area", "inertia", "shear_coefficient")
"""Section keys that do not go with the resultants (``height`` does: the drawn height)."""


def _section(sec: Table) -> dict[str, Any]:
    """``[section]``: the Scenario fields ``height, width, area, inertia,
    shear_coefficient, resultants``.

    Three forms: ``height`` and ``width``; ``area`` and ``inertia``; or the five
    resultants with an optional drawn ``height`` (default: the solver's).
    """
    out: dict[str, Any] = dict.fromkeys(
        ("height", "width", "area", "inertia", "shear_coefficient", "resultants")
    )
    names = V.SECTION_RESULTANTS
    if any(sec.has(k) for k in names):
        for key in RECTANGLE_KEYS:
            if sec.has(key):
                sec.raw(key)
                why = (
                    "kGA includes the shear coefficient"
                    if key == "shear_coefficient"
                    else ("only height (the drawn body) goes with them")
                )
                raise sec.error(
                    key,
                    f"does not go with the section resultants ({', '.join(names)}): {why}; give either "
                    "the resultants, or height and width, or area and inertia",
                )
        missing = [k for k in names if not sec.has(k)]
        if missing:
            raise InputError(
                sec.file,
                sec.where,
                f"missing key '{missing[0]}' (the resultants {', '.join(names)} go together)",
            )
        from .parts import Resultants

        values = {k: sec.number(k, positive=True) for k in names}
        out["resultants"] = Resultants(**values)
        out["height"] = sec.number("height", None, positive=True)
        sec.finish()
        return out
    if (sec.has("height") or sec.has("width")) and (sec.has("area") or sec.has("inertia")):
        raise InputError(sec.file, sec.where, "give either height and width, or area and inertia")
    if sec.has("height") or sec.has("width"):
        out["height"], out["width"] = sec.number("height", positive=True), sec.number("width", positive=True)
    else:
        out["area"], out["inertia"] = sec.number("area", positive=True), sec.number("inertia", positive=True)
    out["shear_coefficient"] = sec.number("shear_coefficient", None, positive=True)
    sec.finish()
    return out


def _not_negative(t: Table, key: str, default: float) -> float:
    value = t.number(key, default)
    if not value >= 0.0:
        raise t.error(key, f"must not be negative, got {value:g}")
    return value


def _time_spec(t: Table) -> dict:
    kind = t.choice("type", V.TIME_TYPES)
    spec: dict[str, Any] = {"type": kind}
    if kind == "expression":
        formula = _formula(t, "f", t.raw("f"))
        spec["f"], spec["formula"] = formula.text, formula
    elif kind == "ramp":
        if t.has("duration"):
            spec["duration"] = t.number("duration", positive=True)
    elif kind == "sine":
        spec["frequency"] = t.number("frequency", positive=True)
        for key in ("amplitude", "phase", "offset"):
            if t.has(key):
                spec[key] = t.number(key)
    elif kind == "table":
        spec["file"] = t.string("file")
        spec["t"], spec["f"] = _time_table(t, "file")
    t.finish()
    return spec


def _load(t: Table, names: tuple[str, ...], bodies: tuple[str, ...] = ()) -> LoadSpec:
    kind = t.choice("type", V.LOAD_TYPES)
    time: dict = {"type": "constant"}
    if t.has("ramp") and t.has("time"):
        raise t.error("ramp", "give either ramp or time, not both")
    if t.has("ramp"):
        t.choice("ramp", ("linear",))
        time = {"type": "ramp"}
    raw_time = t.raw("time", None)
    if isinstance(raw_time, str):  # a bare formula
        formula = _formula(t, "time", raw_time)
        time = {"type": "expression", "f": formula.text, "formula": formula}
    elif isinstance(raw_time, dict):
        time = _time_spec(t.table("time"))
    elif raw_time is not None:
        raise t.error(
            "time",
            f"must be a table ({{ type = ... }}) or a formula in t (a string), got {type_name(raw_time)}",
        )
    if kind == "torque":
        from .bodies import parse_torque

        body, torque = parse_torque(t, bodies)
        spec = LoadSpec("torque", body=body, torque=torque, time=time)
    elif kind == "gravity":
        for key in ("at", "force", "moment", "q", "pressure", "curve", "body", "torque"):
            if t.has(key):
                raise t.error(key, "a gravity load acts everywhere: it takes only g (and a time function)")
        spec = LoadSpec("gravity", g=t.vector("g", V.GRAVITY), time=time)
    elif kind == "distributed":
        for key in ("at", "force", "moment", "g", "body", "torque"):
            if t.has(key):
                raise t.error(
                    key, "a distributed load takes q = [qx, qy] and/or pressure = p, and optionally curve"
                )
        if not (t.has("q") or t.has("pressure")):
            raise InputError(
                t.file, t.where, "a distributed load needs q = [qx, qy] (N/m) and/or pressure = p (N/m)"
            )
        curve = t.string("curve") if t.has("curve") else None
        if curve is not None and curve not in names:
            raise t.error("curve", f"no curve named {curve!r}{did_you_mean(curve, names)}")
        spec = LoadSpec(
            "distributed",
            q=t.vector("q", (0.0, 0.0)),
            pressure=t.number("pressure", 0.0),
            curve=curve,
            time=time,
        )
    else:
        for key in ("q", "pressure", "curve", "body", "torque"):
            if t.has(key):
                kind = "torque" if key in ("body", "torque") else "distributed"
                raise t.error(key, f"belongs to a {kind} load (type = {kind!r})")
        force = t.vector("force", (0.0, 0.0))
        moment = t.number("moment", 0.0)
        if force == (0.0, 0.0) and moment == 0.0 and not (t.has("force") or t.has("moment")):
            raise InputError(t.file, t.where, "a point load needs force = [fx, fy] or moment = m")
        spec = LoadSpec("point", at=_where(t, "at"), force=force, moment=moment, time=time)
    t.finish()
    return spec


def parse_scenario(file: str, data: dict, *, reuse: Scenario | None = None) -> Scenario:
    """Validate a parsed TOML document; ``file`` names it in errors.

    ``reuse``: a scenario whose curves are taken as they are when the ``[geometry]``
    table is the same (a CAD file is not imported again for an override).
    """
    top = Table(file, "", data)
    title = top.string("title", "")
    if reuse is not None and data.get("geometry") == reuse.document.get("geometry"):
        top.raw("geometry")
        curves, names = reuse.drawn or (reuse.curves, reuse.curve_names)
    else:
        mesh_raw = data.get("mesh")
        kinks = isinstance(mesh_raw, dict) and mesh_raw.get("continuity") == "C0"
        curves, names = _geometry(top.table("geometry"), kinks)
    curve_joints, connecting = split_joints(top)
    joints: list[JointSpec] = []
    if curve_joints:
        from .parts import JointSpec

        joints = [JointSpec(*parse_curve_joint(joint), key=joint.where) for joint in curve_joints]
    section = _section(top.table("section"))
    resultants = section["resultants"]
    E: float | None = None
    rho: float | None = None
    nu = V.NU
    retardation = V.RETARDATION
    if resultants is not None:
        if top.has("material"):
            mat = top.table("material")
            for key in ("E", "nu", "rho"):
                if mat.has(key):
                    mat.raw(key)
                    raise mat.error(
                        key,
                        f"not used with the section resultants ({', '.join(V.SECTION_RESULTANTS)} give the "
                        "stiffness and the mass): [material] holds only retardation then",
                    )
            retardation = _not_negative(mat, "retardation", V.RETARDATION)
            mat.finish()
    else:
        mat = top.table("material")
        E = mat.number("E", positive=True)
        nu = mat.number("nu", V.NU, low=-1.0, high=0.5)
        rho = mat.number("rho", positive=True)
        retardation = _not_negative(mat, "retardation", V.RETARDATION)
        mat.finish()
    mesh = top.table("mesh", {})
    element = mesh.choice("element", V.ELEMENTS, V.ELEMENT)
    if mesh.has("elements") and mesh.has("max_length"):
        raise InputError(file, "mesh", "give either elements or max_length, not both")
    elements = mesh.integer("elements", None if mesh.has("max_length") else V.ELEMENT_COUNT)
    max_length = mesh.number("max_length", None, positive=True)
    continuity = mesh.choice("continuity", V.CONTINUITIES, V.CONTINUITY)
    if element == "ancf" and continuity == "C0":
        raise mesh.error("continuity", "C0 needs element = 'bezier' (ANCF is C1)")
    mesh.finish()
    model = top.table("model", {})
    elastic = model.choice("elastic", V.MODELS, V.MODEL)
    poisson_split = model.boolean("poisson_split", V.POISSON_SPLIT)
    curvature = model.choice("curvature", V.CURVATURES, V.CURVATURE)
    axial_strain = model.choice("axial_strain", V.AXIAL_STRAINS, V.AXIAL_STRAIN)
    penalty = model.number("penalty", V.PENALTY, positive=True)
    if elastic == "continuum" and resultants is not None:
        raise model.error(
            "elastic",
            "the continuum model needs E and nu ([material]) and a section of height and width "
            f"(or area and inertia); the section resultants ({', '.join(V.SECTION_RESULTANTS)}) "
            "describe the structural model only",
        )
    if elastic == "continuum" and retardation > 0.0:
        raise model.error(
            "elastic",
            "material.retardation (Kelvin-Voigt damping) is implemented for the structural model only",
        )
    model.finish()
    drawn = (curves, names)
    bodies: tuple[BodySpec, ...] = ()
    body_joints: tuple[BodyJointSpec, ...] = ()
    springs: tuple[SpringSpec, ...] = ()
    if top.has("body") or top.has("spring") or connecting:
        from .bodies import parse_mechanism

        bodies, curves, names, body_joints, springs = parse_mechanism(
            top, connecting, curves, names, section["width"], rho
        )
    else:
        curves, names = tuple(curves), tuple(names)
    supports = [support_spec(s, _where(s, "at")) for s in top.tables("support")]
    initial = initial_spec(top.table("initial", {}))
    loads = tuple(_load(t, names, tuple(b.name for b in bodies)) for t in top.tables("load"))
    masses = []
    for m in top.tables("mass"):
        from .parts import MassSpec

        masses.append(
            MassSpec(
                _where(m, "at"), m.number("mass", positive=True), _not_negative(m, "inertia", V.MASS_INERTIA)
            )
        )
        m.finish()
    an = top.table("analysis", {})
    analysis = an.choice("type", V.ANALYSES, V.ANALYSIS)
    t_end = an.number("t_end", V.T_END, positive=True)
    dt = an.number("dt", V.DT, positive=True)
    if dt > t_end:
        raise an.error("dt", f"time step {dt:g} is longer than t_end = {t_end:g}")
    integrator = an.choice("integrator", V.INTEGRATORS, V.INTEGRATOR)
    rho_inf = an.number("rho_inf", V.RHO_INF)
    if not 0.0 <= rho_inf <= 1.0:
        raise an.error("rho_inf", f"must lie in [0, 1], got {rho_inf:g}")
    engine = an.choice("engine", V.ENGINES, V.ENGINE)
    steps = an.integer("steps", V.STATIC_STEPS)
    path_following = an.choice("path", V.STATIC_PATHS, V.STATIC_PATH)
    count = an.integer("count", V.MODE_COUNT)
    an.finish()
    out = top.table("output", {})
    raw_sensors = out.raw("sensors", list(V.SENSORS))
    if not isinstance(raw_sensors, list):
        raise out.error("sensors", "must be a list of 'start', 'end' or [x, y]")
    sensors = []
    for i, s in enumerate(raw_sensors):
        where = _location(out, f"sensors[{i}]", s)
        name = where if isinstance(where, str) else f"p{i}"
        sensors.append((name, where))
    every = out.integer("every", V.EVERY)
    vtk = out.boolean("vtk", V.VTK)
    render = out.boolean("render", V.RENDER)
    energies = out.boolean("energies", V.ENERGIES)
    plot = out.boolean("plot", V.PLOT)
    out.finish()
    top.finish()
    if not supports and analysis in ("static", "buckling"):
        raise InputError(file, "support", f"a {analysis} analysis needs at least one [[support]]")
    scenario = Scenario(
        path=Path(file),
        title=title,
        curves=curves,
        curve_names=names,
        joints=tuple(joints),
        **section,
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
        axial_strain=axial_strain,
        penalty=penalty,
        supports=tuple(supports),
        loads=loads,
        initial=initial,
        analysis=analysis,
        t_end=t_end,
        dt=dt,
        integrator=integrator,
        rho_inf=rho_inf,
        engine=engine,
        steps=steps,
        path_following=path_following,
        count=count,
        sensors=tuple(sensors),
        every=every,
        vtk=vtk,
        render=render,
        energies=energies,
        plot=plot,
        masses=tuple(masses),
        retardation=retardation,
        bodies=bodies,
        body_joints=body_joints,
        springs=springs,
        drawn=drawn,
        document=copy.deepcopy(data),
    )
    check_limits(scenario)
    return scenario


def read_document(path: str | os.PathLike[str], *, named: str | None = None, where: str = "") -> dict:
    """Parse a TOML file (a scenario, or a sweep) into a document.

    A file that cannot be read is reported as ``named: where: cannot read PATH`` when
    ``named`` (the file that refers to it) is given, else as ``PATH: ...``; syntax and
    encoding errors name the file itself.
    """
    file = str(path)
    data = read_toml_bytes(path, named, where)
    try:
        text = data.decode("utf-8")
        check_nesting(text, file)
        return tomllib.loads(text)
    except UnicodeDecodeError as exc:
        raise InputError(file, f"byte {exc.start}", "not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(file, "", f"TOML syntax: {exc}") from None
    except RecursionError:
        raise InputError(file, "", f"nested too deeply (limit {V.MAX_NESTING})") from None


def read_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file."""
    return parse_scenario(str(path), read_document(path))
