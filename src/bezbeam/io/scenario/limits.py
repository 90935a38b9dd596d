"""The limits of a scenario (:mod:`bezbeam.vocabulary`), checked before any work.

:func:`check_nesting` looks at a TOML text before the parser does (deeply nested arrays
would exhaust its recursion); :func:`check_limits` looks at a parsed
:class:`~bezbeam.io.scenario.Scenario`: sizes that set the work (segments, elements,
steps, sensors, modes, ...) and the physical ranges outside which a run can only give
overflow, a singular matrix or NaN. Every refusal is one
:class:`~bezbeam.errors.InputError` naming the file, the key and the limit.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ... import vocabulary as V
from ...errors import InputError


def check_nesting(text: str, file: str, limit: int = V.MAX_NESTING) -> None:
    """Refuse arrays and inline tables nested deeper than ``limit`` (strings and comments
    are skipped; table headers ``[a]``, ``[[a]]`` count as nothing)."""
    depth, line, i, n = 0, 1, 0, len(text)
    at_value = False  # after '=' on this logical line, or inside a value
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            if depth == 0:
                at_value = False
        elif c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        elif c in "\"'":
            quote = text[i : i + 3] if text[i : i + 3] in ('"""', "'''") else c
            j = i + len(quote)
            while j < n:
                if quote[0] == '"' and text[j] == "\\":
                    j += 2
                    continue
                if text.startswith(quote, j):
                    break
                if text[j] == "\n":
                    line += 1
                j += 1
            i = j + len(quote)
            continue
        elif c == "=":
            at_value = True
        elif c in "[{" and (at_value or depth):
            depth += 1
            if depth > limit:
                raise InputError(
                    file, f"line {line}", f"arrays or tables nested deeper than the limit of {limit}"
                )
        elif c in "]}" and depth:
            depth -= 1
        i += 1


def _refuse(file: str, key: str, what: str) -> InputError:
    return InputError(file, key, what)


def _at_most(file: str, key: str, value: float, limit: float, what: str) -> None:
    if value > limit:
        raise _refuse(file, key, f"{value:,.0f} {what}, more than the limit of {limit:,.0f}")


def _in_range(file: str, key: str, value: float | None, name: str) -> None:
    if value is None:
        return
    low, high = V.RANGES[name]
    if not low <= value <= high:
        raise _refuse(
            file, key, f"{value:g} lies outside the range [{low:g}, {high:g}] this program can solve"
        )


def check_limits(sc: Any) -> None:
    """Refuse a parsed scenario beyond the limits of :mod:`bezbeam.vocabulary`."""
    file = str(sc.path)
    if len(sc.title) > V.MAX_STRING:
        _at_most(file, "title", len(sc.title), V.MAX_STRING, "characters")
    if "\n" in sc.title or "\r" in sc.title:
        raise _refuse(file, "title", "must be one line")
    segments = sum((len(c) - 1) // 3 for c in sc.curves)
    _at_most(file, "geometry", segments, V.MAX_SEGMENTS, "curve segments")
    points = np.concatenate([np.asarray(c, dtype=float) for c in sc.curves])
    with np.errstate(all="ignore"):
        size = float(np.linalg.norm(np.ptp(points / V.RANGES["size"][1], axis=0))) * V.RANGES["size"][1]
    if not math.isfinite(size) or not V.RANGES["size"][0] <= size <= V.RANGES["size"][1]:
        low, high = V.RANGES["size"]
        raise _refuse(
            file,
            "geometry",
            f"the structure's size (its bounding box's diagonal) {size:g} m lies outside [{low:g}, {high:g}] m",
        )
    if sc.elements is not None:
        _at_most(file, "mesh.elements", sc.elements, V.MAX_ELEMENTS, "elements")
    if sc.max_length is not None:
        with np.errstate(all="ignore"):
            polygon = sum(float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()) for c in sc.curves)
        estimate = segments + polygon / sc.max_length  # at least as many as the mesh gets
        if estimate > V.MAX_ELEMENTS:
            raise _refuse(
                file,
                "mesh.max_length",
                f"{sc.max_length:g} gives up to {estimate:,.0f} elements, more than the limit of"
                f" {V.MAX_ELEMENTS:,}",
            )
    for key in ("height", "width", "area", "inertia", "E", "rho", "penalty"):
        table = {"E": "material", "rho": "material", "penalty": "model"}.get(key, "section")
        _in_range(file, f"{table}.{key}", getattr(sc, key, None), key)
    if sc.resultants is not None:
        for key in V.SECTION_RESULTANTS:
            _in_range(file, f"section.{key}", getattr(sc.resultants, key), key)
    for key, items, limit in (
        ("support", sc.supports, V.MAX_SUPPORTS),
        ("mass", getattr(sc, "masses", ()), V.MAX_SUPPORTS),
        ("load", sc.loads, V.MAX_LOADS),
        ("joint", (*sc.joints, *getattr(sc, "body_joints", ())), V.MAX_JOINTS),
        ("output.sensors", sc.sensors, V.MAX_SENSORS),
        ("body", getattr(sc, "bodies", ()), V.MAX_BODIES),
        ("spring", getattr(sc, "springs", ()), V.MAX_BODIES),
    ):
        _at_most(file, key, len(items), limit, "entries")
    if sc.analysis == "dynamic":
        if sc.dt < V.MIN_DT:
            raise _refuse(file, "analysis.dt", f"{sc.dt:g} s is shorter than the limit of {V.MIN_DT:g} s")
        _at_most(file, "analysis.dt", sc.t_end / sc.dt, V.MAX_TIME_STEPS, "time steps (t_end / dt)")
    if sc.analysis == "static":
        _at_most(file, "analysis.steps", sc.steps, V.MAX_STATIC_STEPS, "load steps")
    if sc.analysis in ("modes", "buckling"):
        _at_most(file, "analysis.count", sc.count, V.MAX_MODES, "modes")


# -- the files a scenario reads, size-bounded and never blocking -------------------


def read_table_text(file: str, where: str, path: Path) -> str:
    """A time table's text: a regular file of at most ``MAX_TABLE_BYTES``, UTF-8."""
    from ..files import read_bounded

    try:
        return read_bounded(path, V.MAX_TABLE_BYTES, file=file, where=where).decode()
    except UnicodeDecodeError:
        raise InputError(str(path), where, "not UTF-8 text") from None


def check_cad_file(file: str, where: str, path: Path) -> None:
    """``geometry.file`` is a regular file within ``MAX_CAD_BYTES`` (checked before a reader
    opens it: a directory, FIFO or device is named for what it is)."""
    from ..files import check_readable

    if path.exists() or path.is_symlink():
        check_readable(path, V.MAX_CAD_BYTES, file=file, where=where)


def read_toml_bytes(path: str | os.PathLike[str], named: str | None, where: str) -> bytes:
    """A TOML file's bytes, size-bounded (:data:`~bezbeam.vocabulary.MAX_SCENARIO_BYTES`)
    and never blocking on a FIFO or device; errors name ``named`` when given."""
    from ..files import read_bounded

    return read_bounded(
        path,
        V.MAX_SCENARIO_BYTES,
        file=named if named is not None else str(path),
        where=where if named is not None else "",
    )
