"""CAD curves to planar cubic chains: planarity, units, selection, corners, joints.

:func:`import_curves` turns the curves of a file (a :class:`Drawing`, or a list of
:class:`CadCurve`) into 2D chains of cubic Bézier segments ready for a scenario
(``[[geometry.curve]]`` tables), with a report row per chain. Steps:

1. select curves by name or layer (before anything else: an entity the reader had to
   skip matters only when selected);
2. fit a plane through all control points (SVD); a deviation above the tolerance is an
   error unless a projection plane (``xy``, ``yz``, ``xz``) is named; the plane's
   in-plane axes are reported (``xy`` is kept as is when it is the plane);
3. every B-spline becomes the fewest cubic segments within the tolerance: exact for
   polynomial degree <= 3 (:func:`bezbeam.isogeo.to_cubic_chain`), deviation measured;
4. zero-length segments are dropped; a curve is split where its tangent turns (a
   corner) into smooth pieces;
5. piece ends closer than the tolerance are snapped together, pieces that coincide
   with another are dropped (:mod:`.topology`);
6. pieces are chained through every point where exactly two of them meet: through
   smooth joins, and through corners too with ``kinks`` (the beam is then C0 there);
   elsewhere the chains end and the scenario joins them (rigid joints);
7. the chains fall into connected sets (loops: the outline, a hole, a second part);
8. coordinates are scaled to metres (``scale``, else the file's unit, else 1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ... import vocabulary as V
from ...errors import InputError
from ...isogeo import GeometryError, to_cubic_chain
from ...isogeo.fit import regular
from .curves import CadCurve, Drawing, Skipped, as_drawing
from .topology import (
    Chain,
    Piece,
    chain_pieces,
    collapse,
    duplicates,
    limit_director_turn,
    loops,
    oriented,
    snap,
    split_at_nodes,
    turn,
)

PLANES = {"xy": (0, 1), "yz": (1, 2), "xz": (0, 2)}


@dataclass(frozen=True)
class ImportedCurve:
    """One planar chain: ``points (3n+1, 2)`` in metres, and what it came from.

    ``members`` are the file's entities along it (in order), ``kinks`` the corners inside
    it (continuity C0), ``loop`` the connected set it belongs to (0 is the largest)."""

    name: str
    entity: str
    degree: int
    points: np.ndarray
    exact: bool
    deviation: float
    members: tuple[str, ...] = ()
    closed: bool = False
    kinks: int = 0
    loop: int = 0

    @property
    def segments(self) -> int:
        return (len(self.points) - 1) // 3


@dataclass(frozen=True)
class Import:
    """The result of :func:`import_curves` (lengths in metres)."""

    curves: list[ImportedCurve]
    plane: str
    plane_deviation: float
    scale: float
    unit: str = ""
    tolerance: float = 0.0
    box: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    skipped: tuple[Skipped, ...] = ()
    ignored: dict[str, int] = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    duplicates: tuple[str, ...] = ()
    slivers: tuple[str, ...] = ()
    ends: dict[str, tuple[tuple[float, float], tuple[float, float]]] = field(default_factory=dict)

    @property
    def segments(self) -> int:
        return sum(c.segments for c in self.curves)

    def refit(self, budget: int) -> Import:
        """The chains re-fitted to ``budget`` segments in all (the fewest elements a mesh
        then needs), spread by length; each chain keeps its ends and kinks (a smooth run
        between kinks gets at least one segment). The deviation of each curve grows by
        the measured distance of the old curve from the new."""
        from ...isogeo.fit import refit

        runs = []  # (curve index, segments of a smooth run)
        for i, c in enumerate(self.curves):
            segs = np.stack([c.points[3 * k : 3 * k + 4] for k in range(c.segments)])
            cuts = [k + 1 for k in range(len(segs) - 1) if turn(segs[k : k + 1], segs[k + 1 : k + 2]) > 1e-6]
            runs += [(i, part) for part in np.split(segs, cuts)]
        if budget < len(runs):
            raise ValueError(
                f"{budget} segments cannot hold the {len(runs)} smooth runs between kinks and ends"
            )
        from ...isogeo.bezier import allocate_elements, chain_lengths

        counts = allocate_elements(np.array([chain_lengths(r).sum() for _, r in runs]), elements=budget)
        fitted: dict[int, list[np.ndarray]] = {}
        worst: dict[int, float] = {}
        for (i, run), n in zip(runs, counts):
            segs, dev = refit(run, min(int(n), len(run))) if n < len(run) else (run, 0.0)
            fitted.setdefault(i, []).append(segs)
            worst[i] = max(worst.get(i, 0.0), dev)
        curves = []
        for i, c in enumerate(self.curves):
            segs = np.concatenate(fitted[i])
            points = np.concatenate([segs[0, :1], segs[:, 1:].reshape(-1, 2)])
            curves.append(
                replace(c, points=points, exact=c.exact and worst[i] == 0.0, deviation=c.deviation + worst[i])
            )
        return replace(self, curves=curves)

    @property
    def loops(self) -> int:
        return 1 + max((c.loop for c in self.curves), default=-1)

    def point(self, name: str, where: str) -> tuple[float, float]:
        """``start``, ``end`` or ``mid`` of one of the file's entities (its first or last
        point; a chain is named after its first entity), else of a chain; raises
        ``KeyError`` for an unknown name."""
        if name not in self.ends:
            for c in self.curves:
                if c.name == name:
                    if where == "mid":
                        return _midpoint(c.points)
                    return tuple(c.points[0 if where == "start" else -1].tolist())
        start, end = self.ends[name]
        if where == "mid":
            for c in self.curves:
                if name in c.members:
                    mid = 0.5 * (np.asarray(start) + np.asarray(end))
                    return _nearest_on(c.points, mid)
        return start if where == "start" else end


def _midpoint(points: np.ndarray) -> tuple[float, float]:
    """The segment end in the middle of a chain."""
    n = (len(points) - 1) // 3
    return (
        tuple(points[3 * (n // 2)].tolist())
        if n > 1
        else tuple((0.125 * (points[0] + 3 * points[1] + 3 * points[2] + points[3])).tolist())
    )


def _nearest_on(points: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """The point of the chain nearest to ``p``."""
    from ...isogeo.bezier import as_chain, closest_point, evaluate

    segs = as_chain(points)
    k, t, _ = closest_point(segs, p)
    return tuple(evaluate(segs[k], t).tolist())


def _select(
    file: str, drawing: Drawing, select: list[str] | None
) -> tuple[list[CadCurve], tuple[Skipped, ...]]:
    curves, skipped = drawing.curves, drawing.skipped
    if not select:  # construction lines (centre, hidden: a broken linetype) only when selected
        return [c for c in curves if not c.info.get("linetype")], skipped

    def chosen(name: str, layer: str) -> bool:
        return (
            name in select
            or bool(layer and layer in select)
            or any(
                name.startswith(f"{s}.")
                for s in select  # the pieces of a selected element
            )
        )

    picked = [c for c in curves if chosen(c.name, c.layer)]
    for s in select:
        if not any(s in (c.name, c.layer) or c.name.startswith(f"{s}.") for c in curves):
            bad = [k for k in skipped if s in (k.name, k.layer) or k.name.endswith(f" {s}")]
            if bad:
                raise InputError(file, bad[0].name, f"selected, but it cannot be read: {bad[0].reason}")
            raise InputError(file, "select", f"no curve or layer named {s!r}")
    left = tuple(
        k for k in skipped if chosen(k.name, k.layer) or any(k.name.endswith(f" {s}") for s in select)
    )
    return picked, left


def _construction(drawing: Drawing, select: list[str] | None) -> dict[str, int]:
    """The curves left out as construction lines, by linetype (the report's ``ignored``)."""
    out: dict[str, int] = {}
    if not select:
        for c in drawing.curves:
            if c.info.get("linetype"):
                key = (
                    f"curves drawn {c.info['linetype']} (construction or hidden lines; --select to keep them)"
                )
                out[key] = out.get(key, 0) + 1
    return out


def _plane(
    file: str, curves: list[CadCurve], tol: float, plane: str | None
) -> tuple[Callable[[np.ndarray], np.ndarray], str, float]:
    pts = np.concatenate([c.points for c in curves])
    if plane is not None:
        if plane not in PLANES:
            raise InputError(file, "plane", f"unknown plane {plane!r}; use one of {', '.join(PLANES)}")
        i, j = PLANES[plane]
        return (
            (lambda p: p[..., [i, j]]),
            plane,
            float(np.abs(np.delete(pts, [i, j], axis=1)).max(initial=0.0)),
        )
    if np.abs(pts[:, 2]).max(initial=0.0) <= tol:
        return (lambda p: p[..., :2]), "xy", float(np.abs(pts[:, 2]).max(initial=0.0))
    centre = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - centre)
    normal = vt[2]
    deviation = float(np.abs((pts - centre) @ normal).max())
    if deviation > tol:
        raise InputError(
            file,
            "",
            f"the curves are not planar: {deviation:.3g} (file units) out of the best plane;"
            " name a projection plane (xy, yz or xz) to import them anyway",
        )
    for axis, (i, j) in ((2, (0, 1)), (0, (1, 2)), (1, (0, 2))):
        if abs(abs(normal[axis]) - 1.0) < 1e-12:  # parallel to a coordinate plane: keep its axes
            level = float(np.mean(pts[:, axis]))
            name = f"{'xyz'[i]}{'xyz'[j]} at {'xyz'[axis]} = {level:.6g}"
            return (lambda p, i=i, j=j: p[..., [i, j]]), name, deviation
    u = vt[0]
    v = np.cross(normal, u)
    name = f"plane through {np.round(centre, 6).tolist()} with normal {np.round(normal, 6).tolist()}"
    return (lambda p: np.stack([(p - centre) @ u, (p - centre) @ v], axis=-1)), name, deviation


def _limit_turns(segments: np.ndarray, most: float = 0.75 * np.pi) -> np.ndarray:
    """Segments cut in halves (exactly, de Casteljau) until none turns by more than
    ``most``: an element's cross-section follows the normal linearly, and across half a
    turn it would vanish (a U drawn as one cubic)."""
    from ...isogeo.bezier import split

    out: list[np.ndarray] = []
    todo = list(segments[::-1])
    t = np.linspace(0.0, 1.0, 17)[:, None]
    smallest = 1e-6 * float(np.ptp(segments.reshape(-1, segments.shape[-1]), axis=0).max())
    while todo:
        s = todo.pop()
        d = np.diff(s, axis=0)
        tangent = (1 - t) ** 2 * d[0] + 2 * t * (1 - t) * d[1] + t**2 * d[2]
        angle = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))
        big = float(np.ptp(s, axis=0).max()) > smallest  # not a speck: its tangent means nothing
        if big and np.abs(np.diff(angle)).sum() > most and len(out) + len(todo) < 1000:
            left, right = split(s, 0.5)
            todo += [right, left]
        else:
            out.append(s)
    return np.array(out)


def _folds(segments: np.ndarray) -> bool:
    """Whether a segment's speed (nearly) vanishes inside it: a cusp where the curve
    turns back, which no beam can follow."""
    t = np.linspace(0.0, 1.0, 65)[:, None, None]
    d = np.diff(segments, axis=1)  # (n, 3, 2) hodograph / 3
    tangent = (1 - t) ** 2 * d[:, 0] + 2 * t * (1 - t) * d[:, 1] + t**2 * d[:, 2]  # (65, n, 2)
    speed = np.linalg.norm(tangent, axis=-1)
    chord = np.linalg.norm(segments[:, 3] - segments[:, 0], axis=-1)
    scale = np.maximum(np.abs(d).max(axis=(1, 2)), chord)
    back = np.einsum("tnc,tnc->tn", tangent[1:], tangent[:-1]) < 0  # the tangent reverses
    return bool(np.any(speed[1:-1].min(axis=0) <= 1e-6 * scale) or np.any(back))


def _corners(segments: np.ndarray, angle_tol: float) -> list[int]:
    """Indices ``k`` where segment ``k`` ends in a corner with segment ``k + 1``."""
    return [
        k for k in range(len(segments) - 1) if turn(segments[k : k + 1], segments[k + 1 : k + 2]) > angle_tol
    ]


def import_curves(
    file: str,
    curves: Drawing | list[CadCurve],
    tolerance: float | None = None,
    scale: float | None = None,
    select: list[str] | None = None,
    plane: str | None = None,
    angle_tol: float = 1e-6,
    kinks: bool = False,
) -> Import:
    """Planar cubic chains of a drawing's curves (see the module doc).

    ``kinks``: chain through corners (the scenario then needs continuity C0); else a
    chain ends at a corner and the next one is joined to it.
    """
    drawing = curves if isinstance(curves, Drawing) else as_drawing(curves)
    chosen, skipped = _select(file, drawing, select)
    if not chosen:
        raise InputError(file, "", "the file has no curves")
    pts = np.concatenate([c.points for c in chosen])
    size = float(np.linalg.norm(np.ptp(pts, axis=0))) or 1.0
    tol = V.CAD_TOLERANCE * size if tolerance is None else float(tolerance)
    if not tol > 0:
        raise InputError(file, "tolerance", f"must be positive, got {tol}")
    to2d, plane_name, plane_dev = _plane(file, chosen, tol, plane)
    unit = drawing.unit
    if scale is None:
        scale = 1.0 if drawing.unit_to_m is None else float(drawing.unit_to_m)
        if drawing.unit_to_m is None:
            unit = "none in the file: 1 m per file unit assumed (give --scale)"
    else:
        unit = f"--scale {scale:g} m per file unit" + (
            f" (the file says {drawing.unit})" if drawing.unit else ""
        )
    pieces: list[Piece] = []
    folded: list[Skipped] = []
    for c in chosen:
        try:
            fit = to_cubic_chain(c.degree, c.knots, to2d(c.points), c.weights, tol=tol)
        except GeometryError as exc:
            raise InputError(file, c.name, str(exc)) from None
        segs = fit.segments
        keep = np.ptp(segs, axis=1).max(axis=1) > 1e-12 * size
        segs = segs[keep]
        if not len(segs):
            continue  # a degenerate (zero-length) curve
        segs, refit = regular(segs, tol)  # no zero-length end handles: the beam needs a tangent
        segs = _limit_turns(segs)
        if _folds(segs):
            folded.append(
                Skipped(
                    c.name,
                    "it folds back on itself in the plane (its speed vanishes inside:"
                    " a 3D curve seen edge-on?)",
                    c.layer,
                )
            )
            continue
        exact = fit.exact and c.exact and refit == 0.0
        deviation = max(fit.deviation, c.deviation, refit)
        split = np.split(segs, [k + 1 for k in _corners(segs, angle_tol)])
        for i, piece in enumerate(split):
            name = c.name if len(split) == 1 else f"{c.name}.{i + 1}"
            pieces.append(Piece(name, c.name, c.entity, c.degree, piece.copy(), exact, deviation))
    if not pieces:
        raise InputError(file, "", "every curve is degenerate (zero length)")
    ends, nodes = snap(pieces, tol)
    touching = split_at_nodes(pieces, nodes, tol)
    if len(touching) != len(pieces):  # curves touching another's inside now meet it at a node
        pieces = touching
        ends, nodes = snap(pieces, tol)
    ends, nodes, slivers = collapse(pieces, ends, nodes, 10 * tol)
    if slivers:  # ends merged: a piece may now close on itself, its segments turning more
        drop = set(slivers)
        pieces = [
            p if i in drop else replace(p, segments=_limit_turns(p.segments)) for i, p in enumerate(pieces)
        ]
    live = ends.copy()
    live[slivers] = -1
    dropped = duplicates(pieces, live, tol)
    live[dropped] = -1
    chains = chain_pieces(pieces, live, len(nodes), kinks, angle_tol)
    chains = limit_director_turn(pieces, chains, live)
    loop = loops(chains)
    out = [_imported(pieces, ch, int(k), scale) for ch, k in zip(chains, loop)]
    out = _by_extent(out)
    if not out:  # every piece no longer than the slivers collapse() drops
        raise InputError(
            file,
            "tolerance",
            f"every curve is at most {10 * tol:.3g} file units long, 10 times the tolerance {tol:.3g}"
            f" ({V.CAD_TOLERANCE:g} of the drawing's size unless given): nothing is left; a smaller tolerance keeps them",
        )
    box = np.concatenate([c.points for c in out])
    entity_ends: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {}
    for p in pieces:
        a, b = tuple((p.segments[0, 0] * scale).tolist()), tuple((p.segments[-1, 3] * scale).tolist())
        entity_ends[p.source] = (entity_ends.get(p.source, (a, b))[0], b)
        entity_ends[p.name] = (a, b)
    return Import(
        curves=out,
        plane=plane_name,
        plane_deviation=plane_dev,
        scale=scale,
        unit=unit,
        tolerance=tol * scale,
        box=(tuple(box.min(axis=0).tolist()), tuple(box.max(axis=0).tolist())),
        skipped=skipped + tuple(folded),
        ignored={**drawing.ignored, **_construction(drawing, select)},
        notes=drawing.notes,
        duplicates=tuple(pieces[i].name for i in dropped),
        slivers=tuple(pieces[i].name for i in slivers),
        ends=entity_ends,
    )


def _imported(pieces: list[Piece], ch: Chain, loop: int, scale: float) -> ImportedCurve:
    """A chain as a curve of the scenario, in metres."""
    members = [pieces[i] for i, _ in ch.pieces]
    segs = np.concatenate([oriented(pieces[i], rev) for i, rev in ch.pieces])
    points = np.concatenate([segs[0, :1], segs[:, 1:].reshape(-1, 2)]) * scale
    kinds = sorted({p.entity for p in members})
    return ImportedCurve(
        name=members[0].name,
        entity=kinds[0] if len(kinds) == 1 else " + ".join(kinds),
        degree=max(p.degree for p in members),
        points=points,
        exact=all(p.exact for p in members),
        deviation=max(p.deviation for p in members) * scale,
        members=tuple(p.name for p in members),
        closed=ch.closed,
        kinks=ch.kinks,
        loop=loop,
    )


def _by_extent(curves: list[ImportedCurve]) -> list[ImportedCurve]:
    """Loops renumbered by extent (bounding-box diagonal), largest first; curves in file
    order within a loop, loops in that order."""
    extent: dict[int, float] = {}
    for k in {c.loop for c in curves}:
        p = np.concatenate([c.points for c in curves if c.loop == k])
        extent[k] = float(np.linalg.norm(np.ptp(p, axis=0)))
    order = sorted(extent, key=lambda k: (-extent[k], k))
    rank = {k: r for r, k in enumerate(order)}
    return sorted((replace(c, loop=rank[c.loop]) for c in curves), key=lambda c: rank[c.loop])


def report(result: Import) -> str:
    """The table of chains (name, entities, segments, closed, exact or max deviation) and
    the totals: curves, segments (the fewest elements), loops, units, extent, and what
    the file held that was not imported."""
    rows = [("curve", "entity", "members", "segments", "closed", "deviation [m]")]
    for c in result.curves:
        rows.append(
            (
                c.name,
                c.entity,
                str(len(c.members) or 1),
                str(c.segments),
                ("yes" if c.closed else "no") + (f", {_kinks(c.kinks)}" if c.kinks else ""),
                "exact" if c.exact else f"{c.deviation:.2e}",
            )
        )
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    (x0, y0), (x1, y1) = (
        np.where(np.abs(result.box) <= 1e-12 * np.ptp(result.box), 0.0, result.box) + 0.0
    ).tolist()
    lines.append(
        f"{len(result.curves)} curves, {result.segments} segments (at least {result.segments} elements),"
        f" {result.loops} loop{'s' if result.loops != 1 else ''}; plane {result.plane}"
        f" (deviation {result.plane_deviation:.2e} file units)"
    )
    lines.append(f"units: {result.unit}; scale {result.scale:g} m per file unit")
    lines.append(
        f"extent: {x1 - x0:.6g} x {y1 - y0:.6g} m, from ({x0:.6g}, {y0:.6g}) to ({x1:.6g}, {y1:.6g});"
        f" tolerance {result.tolerance:.3g} m"
    )
    if result.slivers:
        lines.append(
            f"{len(result.slivers)} slivers no longer than 10 x the tolerance shrunk to a point: {_names(result.slivers)}"
        )
    if result.duplicates:
        lines.append(
            f"{len(result.duplicates)} duplicate curves dropped (they lie on others): {_names(result.duplicates)}"
        )
    for s in result.skipped:
        lines.append(f"skipped {s.name}: {s.reason}")
    if result.ignored:
        lines.append("ignored: " + ", ".join(f"{k} x {v}" if v > 1 else k for k, v in result.ignored.items()))
    for note in result.notes:
        lines.append(f"note: {note}")
    return "\n".join(lines)


def _kinks(n: int) -> str:
    return f"{n} kink" + ("s" if n != 1 else "")


def _names(names: tuple[str, ...], most: int = 6) -> str:
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")
