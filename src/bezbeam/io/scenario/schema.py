"""The scenario schema: every table's known keys, and typed getters that name the key.

:class:`Table` wraps one TOML table being validated: its getters check type and range
and raise :class:`~bezbeam.errors.InputError` with the key path (``material.E``,
``load[2].force``); keys not in :data:`KNOWN_KEYS` get a did-you-mean. The scenario
parser and the sweep reader both validate through here.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from ...errors import InputError
from ...vocabulary import MAX_NUMBER, MAX_STRING

REQUIRED = object()
"""Marks a key without default."""


class Table:
    """A TOML table being validated: typed getters, and unknown keys reported at the end."""

    def __init__(self, file: str, where: str, data: Any) -> None:
        if not isinstance(data, dict):
            raise InputError(file, where, f"must be a table, got {type_name(data)}")
        self.file, self.where, self.data, self.used = file, where, data, set()
        known = KNOWN_KEYS.get(schema_name(where))
        for key in data if known is not None else ():
            if key not in known:  # report a misspelt key before the missing one it hides
                raise self.error(key, f"unknown key{did_you_mean(key, known)}")

    def path(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, what: str) -> InputError:
        return InputError(self.file, self.path(key), what)

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = REQUIRED) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is REQUIRED:
                raise InputError(self.file, self.where or "top level", f"missing key '{key}'")
            return default
        return self.data[key]

    def number(
        self,
        key: str,
        default: Any = REQUIRED,
        *,
        positive: bool = False,
        low: float | None = None,
        high: float | None = None,
    ) -> float:
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        value = as_number(self, key, value)
        if positive and not value > 0:
            raise self.error(key, f"must be positive, got {value:g}")
        if low is not None and not value > low or high is not None and not value < high:
            raise self.error(key, f"must lie in ({low:g}, {high:g}), got {value:g}")
        return value

    def integer(self, key: str, default: Any = REQUIRED, *, minimum: int = 1) -> int:
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {type_name(value)}")
        if value < minimum:
            raise self.error(key, f"must be at least {minimum}, got {value}")
        return value

    def boolean(self, key: str, default: Any = REQUIRED) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {type_name(value)}")
        return value

    def choice(self, key: str, options: tuple[str, ...], default: Any = REQUIRED) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str) or value not in options:
            hint = did_you_mean(str(value), options) if isinstance(value, str) else ""
            raise self.error(key, f"must be one of {', '.join(options)}, got {value!r}{hint}")
        return value

    def string(self, key: str, default: Any = REQUIRED) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {type_name(value)}")
        if len(value) > MAX_STRING:
            raise self.error(key, f"{len(value):,} characters, more than the limit of {MAX_STRING:,}")
        return value

    def vector(self, key: str, default: Any = REQUIRED) -> tuple[float, float]:
        value = self.raw(key, default)
        if value is default and default is not REQUIRED:
            return value
        return as_vector(self, key, value)

    def points(self, key: str) -> np.ndarray:
        value = self.raw(key)
        if not isinstance(value, list) or not value:
            raise self.error(key, "must be a non-empty list of [x, y] points")
        return np.array([as_vector(self, f"{key}[{i}]", p) for i, p in enumerate(value)])

    def table(self, key: str, default: Any = REQUIRED) -> Table:
        return Table(self.file, self.path(key), self.raw(key, default))

    def tables(self, key: str) -> list[Table]:
        value = self.raw(key, [])
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, list):
            raise self.error(key, f"must be an array of tables ([[{key}]]), got {type_name(value)}")
        return [Table(self.file, f"{self.path(key)}[{i}]", v) for i, v in enumerate(value)]

    def finish(self) -> None:
        for key in self.data:
            if key not in self.used:
                known = tuple(k for k in KNOWN_KEYS.get(schema_name(self.where), ()) if k != key)
                raise self.error(key, f"unknown key{did_you_mean(key, known)}")


def schema_name(where: str) -> str:
    """``load[2].time`` -> ``load.time``."""
    return re.sub(r"\[\d+\]", "", where)


KNOWN_KEYS: dict[str, tuple[str, ...]] = {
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
        "initial",
        "mass",
        "body",
        "spring",
    ),
    "geometry": ("line", "bezier", "file", "select", "scale", "tolerance", "curve"),
    "geometry.line": ("start", "end"),
    "geometry.curve": ("name", "bezier"),
    "section": ("height", "width", "area", "inertia", "shear_coefficient", "EA", "kGA", "EI", "rhoA", "rhoI"),
    "material": ("E", "nu", "rho", "retardation"),
    "mesh": ("element", "elements", "max_length", "continuity"),
    "model": ("elastic", "poisson_split", "curvature", "axial_strain", "penalty"),
    "support": ("at", "type", "direction", "motion"),
    "support.motion": ("x", "y", "angle"),
    "initial": ("velocity", "angular_velocity", "center", "static"),
    "load": (
        "type",
        "g",
        "at",
        "force",
        "moment",
        "q",
        "pressure",
        "curve",
        "ramp",
        "time",
        "body",
        "torque",
    ),
    "mass": ("at", "mass", "inertia"),
    "load.time": ("type", "duration", "frequency", "amplitude", "phase", "offset", "file", "f"),
    "analysis": ("type", "t_end", "dt", "integrator", "rho_inf", "engine", "steps", "path", "count"),
    "output": ("sensors", "every", "vtk", "render", "energies", "plot"),
    "joint": ("at", "type", "connects", "name", "direction", "angle", "stiffness", "damping"),
    "body": (
        "name",
        "mass",
        "inertia",
        "center",
        "angle",
        "velocity",
        "angular_velocity",
        "outline",
        "radius",
        "from",
        "joints",
    ),
    "spring": ("name", "connects", "at", "stiffness", "damping", "length"),
}


def did_you_mean(word: str, options: tuple[str, ...]) -> str:
    import difflib  # only for a message

    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


def type_name(value: Any) -> str:
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a table",
    }.get(type(value), type(value).__name__)


def as_number(t: Table, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise t.error(key, f"must be a number, got {type_name(value)}")
    if not math.isfinite(value):
        raise t.error(key, f"must be finite, got {value}")
    if abs(value) > MAX_NUMBER:
        raise t.error(key, f"{value:g} is beyond the limit of {MAX_NUMBER:g} in magnitude")
    return float(value)


def as_vector(t: Table, key: str, value: Any) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise t.error(key, "must be a pair [x, y]")
    return (as_number(t, f"{key}[0]", value[0]), as_number(t, f"{key}[1]", value[1]))
