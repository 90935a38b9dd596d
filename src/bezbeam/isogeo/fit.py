"""Curves as few cubic Bézier segments as a tolerance allows.

* :func:`approximate`: any curve given by its value and first derivative, on a
  parameter range. Each piece is the cubic through the curve's ends along the curve's
  end tangents whose handle lengths put the cubic's midpoint on the curve's (for a
  circular arc: the standard ``4/3 tan(angle/4)`` handles), or, where that fails (a
  straight or closed piece, an inflection), the cubic Hermite interpolant of the
  parametric derivatives, whichever lies closer. The deviation is geometric: the
  distance of dense curve samples from the cubic (the closest point by Newton's
  method). A piece farther than the tolerance is halved.
* :func:`to_cubic_chain`: a B-spline or NURBS. Polynomial of degree <= 3: exact
  (Bézier extraction and degree elevation). Otherwise every stretch between knots of
  multiplicity >= degree (where the curve is only C0 in its parameter: the joins of a
  polyline's lines and arcs, corners) is approximated on its own, the spans of the
  stretch evaluated exactly as rational Bézier segments (one-sided at the stretch's
  ends, so a join never looks like a kink to the fit).

Axis convention: control points ``(n, dim)``; a chain of cubic segments
``(segments, 4, dim)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from math import comb

import numpy as np

from ..errors import GeometryError
from . import sets
from .bspline import (
    bezier_extraction,
    bezier_point,
    check_spline,
    check_weights,
    extract_bezier,
    sub_spline,
    to_cubic,
)

Curve = Callable[[np.ndarray], np.ndarray]

# power-basis coefficients of a cubic Bézier: [c0, c1, c2, c3] = _POWER @ [Q0, Q1, Q2, Q3]
_POWER = np.array([[1.0, 0, 0, 0], [-3.0, 3, 0, 0], [3.0, -6, 3, 0], [-1.0, 3, -3, 1]])


@dataclass(frozen=True)
class CubicChain:
    """Cubic segments ``(n, 4, dim)``, the curve parameter range of each, and the
    largest deviation from the source curve measured on dense samples (0 if exact)."""

    segments: np.ndarray
    ranges: np.ndarray
    deviation: float
    exact: bool


def distance_to_cubic(segment: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of every point ``(k, dim)`` from the cubic ``segment`` ``(4, dim)``: the
    nearest of 33 samples, refined by Newton's method on ``(B(u) - p) . B'(u) = 0``."""
    return closest_on_cubic(segment, points)[1]


def closest_on_cubic(segment: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parameter and distance of the point of the cubic nearest to every point (see
    :func:`distance_to_cubic`)."""
    seg = np.asarray(segment, dtype=float)
    p = np.asarray(points, dtype=float)
    c = _POWER @ seg  # B(u) = c0 + c1 u + c2 u^2 + c3 u^3
    us = np.linspace(0.0, 1.0, 33)
    d = np.linalg.norm(
        (((c[3] * us[:, None] + c[2]) * us[:, None] + c[1]) * us[:, None] + c[0])[None] - p[:, None], axis=-1
    )
    u = us[np.argmin(d, axis=1)][:, None]
    for _ in range(5):
        r = ((c[3] * u + c[2]) * u + c[1]) * u + c[0] - p
        r1 = (3 * c[3] * u + 2 * c[2]) * u + c[1]
        r2 = 6 * c[3] * u + 2 * c[2]
        den = np.einsum("ij,ij->i", r1, r1) + np.einsum("ij,ij->i", r, r2)
        step = np.where(den > 0, np.einsum("ij,ij->i", r, r1) / np.where(den > 0, den, 1.0), 0.0)
        u = np.clip(u - step[:, None], 0.0, 1.0)
    at = ((c[3] * u + c[2]) * u + c[1]) * u + c[0]
    refined = np.linalg.norm(at - p, axis=-1)
    sampled = d.min(axis=1)
    better = refined <= sampled
    return np.where(better, u[:, 0], us[np.argmin(d, axis=1)]), np.where(better, refined, sampled)


def _distance_to_curve(
    value: Curve, derivative: Curve, a: float, b: float, t: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """Distance of ``points`` from the curve on ``[a, b]``, each from the curve parameter
    ``t`` on by Gauss-Newton steps (the cubic's points lie near their own parameter)."""
    t = np.array(t, dtype=float)
    for _ in range(3):
        r = value(t) - points
        d = derivative(t)
        den = np.einsum("ij,ij->i", d, d)
        t = np.clip(t - np.einsum("ij,ij->i", r, d) / np.where(den > 0, den, np.inf), a, b)
    return np.linalg.norm(value(t) - points, axis=-1)


def _middle(
    value: Curve, derivative: Curve, pa: np.ndarray, pb: np.ndarray, t: np.ndarray, points: np.ndarray
) -> np.ndarray:
    """The curve point whose tangent is parallel to the chord (the middle of a circular
    arc and of its affine images, whatever the parametrisation): the root of
    ``C'(t) . n``, ``n`` the chord's normal toward the curve, bracketed among the samples
    ``points`` at ``t`` and refined by the secant method."""
    chord = pb - pa
    off = points - pa
    off = off - np.outer(off @ chord, chord) / max(float(chord @ chord), 1e-300)
    k = int(np.argmax(np.linalg.norm(off, axis=1)))
    n = off[k]
    if not np.linalg.norm(n) > 0:
        return points[len(points) // 2]
    g = derivative(t) @ n
    change = np.nonzero(np.diff(np.sign(g)) != 0)[0]
    if not change.size:
        return points[k]
    i = int(change[np.argmin(np.abs(change - k))])
    lo, hi, glo, ghi = float(t[i]), float(t[i + 1]), float(g[i]), float(g[i + 1])
    for _ in range(4):
        u = lo - glo * (hi - lo) / (ghi - glo) if ghi != glo else 0.5 * (lo + hi)
        gu = float(derivative(np.array([u]))[0] @ n)
        if (gu > 0) == (glo > 0):
            lo, glo = u, gu
        else:
            hi, ghi = u, gu
    return value(np.array([u]))[0]


def _g1_midpoint(
    pa: np.ndarray, pb: np.ndarray, da: np.ndarray, db: np.ndarray, mid: np.ndarray
) -> np.ndarray | None:
    """The cubic from ``pa`` to ``pb`` along the unit tangents of ``da``/``db`` whose
    midpoint is ``mid``; ``None`` when the handles are not positive and sane."""
    na, nb = np.linalg.norm(da), np.linalg.norm(db)
    chord = float(np.linalg.norm(pb - pa))
    if not (na > 0 and nb > 0 and chord > 0):
        return None
    ta, tb = da / na, db / nb
    # B(1/2) = (pa + pb) / 2 + 3/8 (alpha ta - beta tb) = mid, least squares in 3D
    A = np.column_stack([ta, -tb])
    rhs = 8.0 / 3.0 * (mid - 0.5 * (pa + pb))
    if abs(np.linalg.det(A.T @ A)) < 1e-12:
        return None
    alpha, beta = np.linalg.solve(A.T @ A, A.T @ rhs)
    if not (0 < alpha <= 2 * chord and 0 < beta <= 2 * chord):
        return None
    return np.array([pa, pa + alpha * ta, pb - beta * tb, pb])


def approximate(
    value: Curve,
    derivative: Curve,
    t0: float,
    t1: float,
    tol: float,
    samples: int = 32,
    max_segments: int = 4096,
    breaks: np.ndarray | None = None,
) -> CubicChain:
    """Cubic pieces within ``tol`` of a curve on ``[t0, t1]`` (see the module doc).

    ``breaks`` (e.g. knots) are always piece ends. Raises ``GeometryError`` when
    ``max_segments`` would be exceeded.
    """
    if not tol > 0:
        raise GeometryError(f"tolerance must be positive, got {tol}")
    cuts = sets.unique(np.concatenate([[t0, t1], [] if breaks is None else np.asarray(breaks, float)]))
    cuts = cuts[(cuts >= t0) & (cuts <= t1)]
    todo = list(zip(cuts[:-1], cuts[1:]))[::-1]
    out: list[tuple[float, float, np.ndarray, float]] = []
    s = (np.arange(1, samples + 1) - 0.5) / samples
    while todo:
        a, b = todo.pop()
        pa, pb = value(np.array([a, b]))
        da, db = derivative(np.array([a, b])) * (b - a)
        chord = float(np.linalg.norm(pb - pa))
        for d, end, sign in ((da, pa, 1.0), (db, pb, -1.0)):
            if np.linalg.norm(d) <= 1e-6 * chord:  # a stationary end: the tangent from nearby
                for frac in (1e-4, 1e-2):
                    step = value(np.array([b - frac * (b - a) if sign < 0 else a + frac * (b - a)]))[0] - end
                    if np.linalg.norm(step) > 1e-9 * chord:
                        d[:] = sign * step / np.linalg.norm(step) * chord
                        break
        ts = a + (b - a) * s
        curve = value(ts)
        candidates = [
            seg
            for seg in (
                _g1_midpoint(pa, pb, da, db, _middle(value, derivative, pa, pb, ts, curve)),
                np.array([pa, pa + da / 3, pb - db / 3, pb]),
            )
            if seg is not None and np.all(np.isfinite(seg))
        ]
        # a vanishing handle leaves a beam no tangent there: only if nothing else fits
        sane = [
            s_
            for s_ in candidates
            if min(np.linalg.norm(s_[1] - s_[0]), np.linalg.norm(s_[3] - s_[2])) > 1e-6 * chord
        ]
        best, dev = None, np.inf
        for seg in sane or candidates:
            d = float(distance_to_cubic(seg, curve).max())
            if d < dev:
                d = max(d, float(_distance_to_curve(value, derivative, a, b, ts, bezier_point(seg, s)).max()))
            if d < dev:
                best, dev = seg, d
        if best is None:
            raise GeometryError(f"the curve has non-finite points or tangents on [{a:g}, {b:g}]")
        if dev > tol and b - a > 1e-12 * (t1 - t0):
            if len(out) + len(todo) + 2 > max_segments:
                raise GeometryError(f"more than {max_segments} cubic segments needed for tolerance {tol:g}")
            m = 0.5 * (a + b)
            todo += [(m, b), (a, m)]
            continue
        out.append((a, b, best, dev))
    return CubicChain(
        segments=np.array([o[2] for o in out]),
        ranges=np.array([(o[0], o[1]) for o in out]),
        deviation=max(o[3] for o in out),
        exact=False,
    )


def _stretch_functions(
    degree: int, breaks: np.ndarray, spans: np.ndarray, first: int, last: int
) -> tuple[Curve, Curve]:
    """Value and derivative of the rational Bézier spans ``first..last`` (homogeneous
    control points ``spans (n, degree + 1, dim + 1)`` on ``breaks``), each span used up
    to and including its own ends."""
    p = degree
    bern = np.array([comb(p, i) for i in range(p + 1)], dtype=float)
    bern1 = np.array([comb(p - 1, i) for i in range(p)], dtype=float)
    diffs = p * np.diff(spans, axis=1)

    def locate(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = np.asarray(t, dtype=float).reshape(-1)
        j = np.clip(np.searchsorted(breaks, t, side="right") - 1, first, last)
        h = breaks[j + 1] - breaks[j]
        return j, (t - breaks[j]) / h, h

    def basis(u: np.ndarray, coeff: np.ndarray) -> np.ndarray:
        n = len(coeff) - 1
        i = np.arange(n + 1)
        return coeff * u[:, None] ** i * (1 - u[:, None]) ** (n - i)

    def homogeneous(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        j, u, h = locate(t)
        H = np.einsum("ki,kid->kd", basis(u, bern), spans[j])
        dH = np.einsum("ki,kid->kd", basis(u, bern1), diffs[j]) / h[:, None]
        return H, dH

    def value(t: np.ndarray) -> np.ndarray:
        H, _ = homogeneous(t)
        return H[:, :-1] / H[:, -1:]

    def derivative(t: np.ndarray) -> np.ndarray:
        H, dH = homogeneous(t)
        return (dH[:, :-1] * H[:, -1:] - H[:, :-1] * dH[:, -1:]) / H[:, -1:] ** 2

    return value, derivative


def regular(segments: np.ndarray, tol: float) -> tuple[np.ndarray, float]:
    """Cubic segments without a zero-length end handle (``Q1 = Q0`` or ``Q2 = Q3``:
    the beam's tangent vanishes there): each such segment re-fitted within ``tol`` along
    its geometric end tangents. Returns the segments and the largest deviation."""
    segs = np.asarray(segments, dtype=float)
    out, deviation = [], 0.0
    for s in segs:
        size = float(np.linalg.norm(s[3] - s[0])) or float(np.ptp(s, axis=0).max())
        if min(np.linalg.norm(s[1] - s[0]), np.linalg.norm(s[3] - s[2])) > 1e-9 * size:
            out.append(s[None])
            continue
        part = approximate(
            partial(bezier_point, s), partial(bezier_point, 3.0 * np.diff(s, axis=0)), 0.0, 1.0, tol
        )
        out.append(part.segments)
        deviation = max(deviation, part.deviation)
    return np.concatenate(out), deviation


def _circular(span: np.ndarray) -> tuple[np.ndarray, float, float, float] | None:
    """A rational quadratic Bézier span (homogeneous ``(3, 3)``, 2D) that is a circular
    arc: its centre, radius, start angle and signed sweep; else ``None``. (The control
    triangle is isosceles and the normalised middle weight is the cosine of half the
    sweep.)"""
    w = span[:, -1]
    P = span[:, :-1] / w[:, None]
    if P.shape[1] != 2 or not np.all(w > 0):
        return None
    wm = w[1] / np.sqrt(w[0] * w[2])
    a, b, chord = P[1] - P[0], P[2] - P[1], P[2] - P[0]
    la, lb, lc = np.linalg.norm(a), np.linalg.norm(b), np.linalg.norm(chord)
    if not (la > 0 and lc > 0) or abs(la - lb) > 1e-9 * la or not 0 < wm < 1:
        return None
    if abs(float(a @ chord) / (la * lc) - wm) > 1e-9:
        return None
    half = float(np.arccos(wm))
    sign = 1.0 if a[0] * chord[1] - a[1] * chord[0] > 0 else -1.0
    radius = lc / (2.0 * np.sin(half))
    normal = sign * np.array([-a[1], a[0]]) / la
    centre = P[0] + radius * normal
    start = float(np.arctan2(P[0, 1] - centre[1], P[0, 0] - centre[0]))
    return centre, float(radius), start, sign * 2.0 * half


def _arc_stretch(spans: np.ndarray, breaks: np.ndarray, tol: float) -> CubicChain | None:
    """A stretch of rational quadratic spans on one circle as equal pieces with the
    standard handles ``4/3 tan(angle/4)``, as few as ``tol`` allows (the radial error of
    such a piece measured on dense samples); ``None`` when it is not one circle."""
    arcs = [_circular(s) for s in spans]
    if any(a is None for a in arcs):
        return None
    centre, radius, start, _ = arcs[0]  # type: ignore[misc]
    sweeps = np.array([a[3] for a in arcs])  # type: ignore[index]
    for c, r, _, sw in arcs:  # type: ignore[misc]
        if (
            np.linalg.norm(c - centre) > 1e-9 * radius
            or abs(r - radius) > 1e-9 * radius
            or sw * sweeps[0] <= 0
        ):
            return None
    total = float(sweeps.sum())
    t = np.linspace(0.0, 1.0, 65)[:, None]
    for m in range(max(1, int(np.ceil(abs(total) / (np.pi / 2) - 1e-9))), 4097):
        phi = total / m
        k = 4.0 / 3.0 * np.tan(phi / 4.0)
        unit = np.array(
            [
                [1.0, 0.0],
                [1.0, k],
                [np.cos(phi) + k * np.sin(phi), np.sin(phi) - k * np.cos(phi)],
                [np.cos(phi), np.sin(phi)],
            ]
        )
        pts = (
            (1 - t) ** 3 * unit[0]
            + 3 * t * (1 - t) ** 2 * unit[1]
            + 3 * t**2 * (1 - t) * unit[2]
            + t**3 * unit[3]
        )
        deviation = radius * float(np.abs(np.linalg.norm(pts, axis=1) - 1.0).max())
        if deviation <= tol:
            break
    else:
        return None
    segs, ranges = [], []
    ends = np.r_[0.0, np.cumsum(sweeps)]
    for i in range(m):
        a0 = start + i * phi
        rot = np.array([[np.cos(a0), -np.sin(a0)], [np.sin(a0), np.cos(a0)]])
        segs.append(centre + radius * unit @ rot.T)
        ranges.append(
            [
                _arc_parameter(ends, breaks, sweeps, i * phi),
                _arc_parameter(ends, breaks, sweeps, (i + 1) * phi),
            ]
        )
    out = np.array(segs)
    first = spans[0, 0, :-1] / spans[0, 0, -1]
    last = spans[-1, -1, :-1] / spans[-1, -1, -1]
    out[0, 0], out[-1, 3] = first, last  # the stretch's own ends, to the last bit
    return CubicChain(out, np.array(ranges), deviation, False)


def _arc_parameter(ends: np.ndarray, breaks: np.ndarray, sweeps: np.ndarray, angle: float) -> float:
    """The spline parameter at ``angle`` (from the stretch's start) on circular spans: in a
    span of sweep ``s``, ``tan(psi / 2) = tan(s / 4) (2u - 1)`` from the span's middle."""
    j = int(np.clip(np.searchsorted(np.abs(ends), abs(angle), side="right") - 1, 0, len(sweeps) - 1))
    s = float(sweeps[j])
    psi = angle - float(ends[j]) - 0.5 * s
    u = 0.5 * (np.tan(0.5 * psi) / np.tan(0.25 * s) + 1.0)
    return float(breaks[j] + (breaks[j + 1] - breaks[j]) * min(max(u, 0.0), 1.0))


def to_cubic_chain(
    degree: int,
    knots: np.ndarray,
    points: np.ndarray,
    weights: np.ndarray | None = None,
    tol: float = 1e-6,
) -> CubicChain:
    """A B-spline / NURBS as cubic Bézier segments (see the module doc); ``tol`` is the
    largest allowed deviation (absolute, in the curve's units)."""
    P = np.asarray(points, dtype=float)
    k = check_spline(degree, knots, len(P))
    w = check_weights(weights, len(P))
    if np.ptp(k[: degree + 1]) > 0 or np.ptp(k[-degree - 1 :]) > 0:  # unclamped: clamp it, exactly
        k, P, w = sub_spline(degree, k, P, k[degree], k[-degree - 1], w)
    rational = w is not None and np.ptp(w) > 0
    breaks = sets.unique(k[degree : len(k) - degree])
    if not rational and degree <= 3:
        segs = np.array([to_cubic(s) for s in extract_bezier(degree, k, P)])
        return CubicChain(segs, np.column_stack([breaks[:-1], breaks[1:]]), 0.0, True)
    ww = np.ones(len(P)) if w is None else w
    H = np.c_[P * ww[:, None], ww]
    ops, firsts = bezier_extraction(degree, k)
    spans = np.array([C @ H[f : f + degree + 1] for C, f in zip(ops, firsts)])
    inner = breaks[1:-1]
    joins = [i + 1 for i, t in enumerate(inner) if np.count_nonzero(k == t) >= degree]
    cuts = [0, *joins, len(breaks) - 1]
    pieces: list[np.ndarray] = []
    ranges: list[np.ndarray] = []
    deviation = 0.0
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        part = _arc_stretch(spans[lo:hi], breaks[lo : hi + 1], tol) if degree == 2 else None
        if part is None:
            value, derivative = _stretch_functions(degree, breaks, spans, lo, hi - 1)
            part = approximate(value, derivative, breaks[lo], breaks[hi], tol)
        if pieces:
            part.segments[0, 0] = pieces[-1][-1, 3]  # the same point, from the other span
        pieces.append(part.segments)
        ranges.append(part.ranges)
        deviation = max(deviation, part.deviation)
    return CubicChain(np.concatenate(pieces), np.concatenate(ranges), deviation, False)


def refit(segments: np.ndarray, count: int, samples: int = 64) -> tuple[np.ndarray, float]:
    """A smooth run of cubic segments ``(n, 4, dim)`` re-fitted as ``count`` segments:
    a least-squares cubic spline (C2) on knots uniform in arc length, through the run's
    two ends exactly; returns the segments and the largest distance of the run's points
    (``samples`` per segment) from them."""
    from scipy.interpolate import make_lsq_spline

    from .bezier import chain_lengths

    segs = np.asarray(segments, dtype=float)
    count = max(int(count), 1)
    t = np.linspace(0.0, 1.0, samples + 1)[:-1]
    pts = np.concatenate([bezier_point(s, t) for s in segs] + [segs[-1, -1:]])
    lengths = chain_lengths(segs)
    # arc length of every sample (each segment's samples spread by parameter: close enough)
    s = np.concatenate(
        [c0 + lk * t for c0, lk in zip(np.r_[0, np.cumsum(lengths)[:-1]], lengths)] + [[lengths.sum()]]
    )
    s = s / s[-1]
    inner = np.linspace(0.0, 1.0, count + 1)[1:-1]
    knots = np.r_[np.zeros(4), inner, np.ones(4)]
    weights = np.ones(len(s))
    weights[[0, -1]] = 1e6  # the ends stay where they are
    spline = make_lsq_spline(s, pts, knots, k=3, w=weights)
    out = extract_bezier(3, spline.t, spline.c)
    out[0, 0], out[-1, -1] = pts[0], pts[-1]
    deviation = max(float(distance_to_cubic(seg, pts[(s >= a - 1e-12) & (s <= b + 1e-12)]).max(initial=0.0))
                    for seg, a, b in zip(out, np.r_[0.0, inner], np.r_[inner, 1.0]))  # fmt: skip
    return out, deviation
