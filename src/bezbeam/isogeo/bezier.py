"""Cubic Bézier segments and chains of them.

Axis convention: a segment is an array ``(4, 2)`` of control points ``Q0..Q3``;
a chain of ``n`` segments is ``(n, 4, 2)``; parameters ``t`` run over ``[0, 1]``
within each segment. Everything here is plain numpy.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import GeometryError
from .gauss import leggauss

_GL_X, _GL_W = leggauss(16)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W

# Bernstein coefficients: B(t) = _POWER @ [1, t, t^2, t^3]
_POWER = np.array(
    [[1.0, -3.0, 3.0, -1.0], [0.0, 3.0, -6.0, 3.0], [0.0, 0.0, 3.0, -3.0], [0.0, 0.0, 0.0, 1.0]]
)


def bernstein(t: np.ndarray | float, derivative: int = 0) -> np.ndarray:
    """Cubic Bernstein polynomials (or a derivative of them) at ``t``.

    Parameters
    ----------
    t
        Parameters, any shape.
    derivative
        Order of the derivative, 0 to 3.

    Returns
    -------
    numpy.ndarray
        Shape ``t.shape + (4,)``.
    """
    t = np.asarray(t, dtype=float)
    ones, zeros = np.ones_like(t), np.zeros_like(t)
    monomials = [
        [ones, t, t * t, t**3],
        [zeros, ones, 2 * t, 3 * t * t],
        [zeros, zeros, 2 * ones, 6 * t],
        [zeros, zeros, zeros, 6 * ones],
    ][derivative]
    return np.stack(monomials, axis=-1) @ _POWER.T


def evaluate(segment: np.ndarray, t: np.ndarray | float, derivative: int = 0) -> np.ndarray:
    """Point (or derivative) of one cubic segment at parameters ``t``; shape ``t.shape + (2,)``."""
    return bernstein(t, derivative) @ np.asarray(segment, dtype=float)


def evaluate_each(segments: np.ndarray, t: float, derivative: int = 0) -> np.ndarray:
    """:func:`evaluate` of every segment ``(n, 4, 2)`` at the one parameter ``t``: ``(n, 2)``.

    Row ``k`` is ``evaluate(segments[k], t, derivative)`` bit for bit: numpy's matmul
    broadcasts the one Bernstein vector over the segments and makes the same
    vector-matrix product for each (``tests/test_build_batched.py``)."""
    return bernstein(float(t), derivative) @ np.asarray(segments, dtype=float)


def split(segment: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau split of a segment at ``t``: the two halves, each ``(4, 2)``."""
    p = np.asarray(segment, dtype=float)
    if not 0.0 < t < 1.0:
        raise GeometryError(f"split parameter {t} is not inside (0, 1)")
    a = (1 - t) * p[:-1] + t * p[1:]
    b = (1 - t) * a[:-1] + t * a[1:]
    c = (1 - t) * b[:-1] + t * b[1:]
    left = np.array([p[0], a[0], b[0], c[0]])
    right = np.array([c[0], b[1], a[2], p[3]])
    return left, right


def sub_segment(segment: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """Control points of the piece ``t0 <= t <= t1`` of a segment (exact reparametrisation)."""
    p = np.asarray(segment, dtype=float)
    if not 0.0 <= t0 < t1 <= 1.0:
        raise GeometryError(f"bad sub-segment range [{t0}, {t1}]")

    # Blossom of the cubic at (u, v, w) gives every control point of the piece.
    def blossom(u: float, v: float, w: float) -> np.ndarray:
        a = (1 - u) * p[:-1] + u * p[1:]
        b = (1 - v) * a[:-1] + v * a[1:]
        return (1 - w) * b[0] + w * b[1]

    return np.array([blossom(t0, t0, t0), blossom(t0, t0, t1), blossom(t0, t1, t1), blossom(t1, t1, t1)])


def _speed(hodograph: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``|Q'(t)|`` from the hodograph's control points ``3 (Q[i+1] - Q[i])``: a quadratic
    Bézier with non-negative weights, so no cancellation against the segment's position."""
    s = 1.0 - t
    d = (
        (s * s)[..., None] * hodograph[0]
        + (2 * s * t)[..., None] * hodograph[1]
        + (t * t)[..., None] * hodograph[2]
    )
    return np.linalg.norm(d, axis=-1)


def arc_length(
    segment: np.ndarray, t0: float = 0.0, t1: float = 1.0, rtol: float = 1e-13, max_intervals: int = 4096
) -> float:
    """Arc length of a segment between ``t0`` and ``t1`` by adaptive 16-point Gauss-Legendre.

    An interval is accepted when its two halves agree with it to ``rtol`` of their value,
    or to round-off on the segment's own scale (``64 eps`` times the largest hodograph
    point over the interval): a short segment far from the origin converges as a long one
    near it. The work is bounded: at most ``max_intervals`` intervals, 30 halvings.
    """
    p = np.asarray(segment, dtype=float)
    if t1 <= t0:
        return 0.0
    hodograph = 3.0 * np.diff(p, axis=0)
    floor = 64 * np.finfo(float).eps * float(np.abs(hodograph).max(initial=0.0))

    def gl(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        t = a[:, None] + (b - a)[:, None] * _GL_X
        return (b - a) * (_speed(hodograph, t) @ _GL_W)

    a, b = np.array([float(t0)]), np.array([float(t1)])
    whole = gl(a, b)
    total = 0.0
    for depth in range(31):
        m = 0.5 * (a + b)
        left, right = gl(a, m), gl(m, b)
        both = left + right
        done = np.abs(both - whole) <= np.maximum(rtol * np.abs(both), floor * (b - a))
        if depth == 30 or 2 * np.count_nonzero(~done) > max_intervals:
            done[:] = True
        total += float(both[done].sum())
        keep = ~done
        if not keep.any():
            break
        a, m, b = a[keep], m[keep], b[keep]
        a, b = np.r_[a, m], np.r_[m, b]
        whole = np.r_[left[keep], right[keep]]
    return total


def parameter_at_length(segment: np.ndarray, s: float, total: float | None = None) -> float:
    """Parameter ``t`` where the arc length from ``t = 0`` equals ``s`` (Newton, safeguarded)."""
    p = np.asarray(segment, dtype=float)
    total = arc_length(p) if total is None else total
    if s <= 0.0:
        return 0.0
    if s >= total:
        return 1.0
    lo, hi, t = 0.0, 1.0, s / total
    for _ in range(100):
        f = arc_length(p, 0.0, t) - s
        if abs(f) <= 1e-14 * total:
            break
        if f > 0:
            hi = t
        else:
            lo = t
        speed = float(np.linalg.norm(evaluate(p, t, 1)))
        step = t - f / speed if speed > 0 else 0.5 * (lo + hi)
        t = step if lo < step < hi else 0.5 * (lo + hi)
    return t


def parameters_at_lengths(segment: np.ndarray, lengths: np.ndarray, total: float) -> np.ndarray:
    """:func:`parameter_at_length` for many arc lengths at once (``0 < s < total``).

    The segment's arc length is tabulated on ``max(64, 4 m)`` equal parameter intervals
    (16-point Gauss-Legendre each); every target is found in its interval by Newton with
    bisection, all together. Where the table does not match ``total`` to 1e-12 (a cusp,
    a speed near zero) or Newton does not settle, :func:`parameter_at_length` is used: so
    the work is linear in the number of targets, about 20 vectorised passes."""
    p = np.asarray(segment, dtype=float)
    s = np.asarray(lengths, dtype=float)
    if len(s) < 4:  # (one element a segment: nothing to find)
        return np.array([parameter_at_length(p, float(x), total) for x in s])
    hodograph = 3.0 * np.diff(p, axis=0)
    n = max(64, 4 * len(s))
    knots = np.linspace(0.0, 1.0, n + 1)

    def gl(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        t = a[:, None] + (b - a)[:, None] * _GL_X
        return (b - a) * (_speed(hodograph, t) @ _GL_W)

    table = np.r_[0.0, np.cumsum(gl(knots[:-1], knots[1:]))]
    if not abs(table[-1] - total) <= 1e-12 * total:
        return np.array([parameter_at_length(p, float(x), total) for x in s])
    j = np.clip(np.searchsorted(table, s, side="right") - 1, 0, n - 1)
    base, lo, hi = knots[j], knots[j].copy(), knots[j + 1].copy()
    width = table[j + 1] - table[j]
    t = base + (hi - lo) * np.divide(s - table[j], width, out=np.full_like(s, 0.5), where=width > 0)
    f = np.full_like(s, np.inf)
    for _ in range(30):
        f = table[j] + gl(base, t) - s
        if np.all(np.abs(f) <= 1e-14 * total):
            break
        hi = np.where(f > 0, t, hi)
        lo = np.where(f <= 0, t, lo)
        speed = _speed(hodograph, t)
        step = np.where(speed > 0, t - f / np.where(speed > 0, speed, 1.0), 0.5 * (lo + hi))
        t = np.where((lo < step) & (step < hi), step, 0.5 * (lo + hi))
    bad = np.nonzero(~(np.abs(f) <= 1e-14 * total))[0]
    for i in bad:
        t[i] = parameter_at_length(p, float(s[i]), total)
    return t


def as_chain(points: np.ndarray) -> np.ndarray:
    """Control points ``(3n+1, 2)`` of ``n`` end-to-start cubic segments as a chain ``(n, 4, 2)``."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise GeometryError(f"control points must be a list of [x, y] pairs, got shape {pts.shape}")
    if len(pts) < 4 or (len(pts) - 1) % 3:
        raise GeometryError(f"a chain of cubic segments needs 3n+1 control points, got {len(pts)}")
    if not np.all(np.isfinite(pts)):
        raise GeometryError("control points must be finite numbers")
    n = (len(pts) - 1) // 3
    return np.stack([pts[3 * i : 3 * i + 4] for i in range(n)])


def chain_from_line(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """A straight line as one cubic segment with evenly spaced (uniform-speed) control points."""
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    if np.linalg.norm(b - a) == 0.0:
        raise GeometryError("line start and end coincide")
    return (a + np.outer([0.0, 1 / 3, 2 / 3, 1.0], b - a))[None]


def chain_lengths(chain: np.ndarray) -> np.ndarray:
    """Arc length of every segment of a chain, shape ``(n,)``: 16-point Gauss-Legendre on
    each segment and on its halves at once; the segments where the two disagree (by more
    than :func:`arc_length`'s tolerance) by :func:`arc_length`."""
    segs = np.asarray(chain, dtype=float)
    if not len(segs):
        return np.zeros(0)
    hodo = 3.0 * np.diff(segs, axis=1)  # (n, 3, 2)

    def gl(a: float, b: float) -> np.ndarray:
        t = a + (b - a) * _GL_X
        s = 1.0 - t
        d = (s * s)[None, :, None] * hodo[:, None, 0] + (2 * s * t)[None, :, None] * hodo[:, None, 1]
        d = d + (t * t)[None, :, None] * hodo[:, None, 2]
        return (b - a) * (np.linalg.norm(d, axis=-1) @ _GL_W)

    whole, halves = gl(0.0, 1.0), gl(0.0, 0.5) + gl(0.5, 1.0)
    floor = 64 * np.finfo(float).eps * np.abs(hodo).max(axis=(1, 2))
    ok = np.abs(halves - whole) <= np.maximum(1e-13 * np.abs(halves), floor)
    out = halves.copy()
    for i in np.nonzero(~ok)[0]:
        out[i] = arc_length(segs[i])
    return out


def allocate_elements(
    lengths: np.ndarray, elements: int | None = None, max_length: float | None = None
) -> np.ndarray:
    """Elements per segment: ``elements`` spread by arc length, or enough for ``max_length``.

    Segment ends are always element ends (one cubic element cannot span two segments),
    so every segment gets at least one element.
    """
    lengths = np.asarray(lengths, dtype=float)
    n_seg = len(lengths)
    bad = np.nonzero(~(np.isfinite(lengths) & (lengths > 0.0)))[0]
    if len(bad):  # (a NaN share would make the rounding below loop for ever)
        raise GeometryError(f"segment {int(bad[0])} of the curve has zero or no finite length")
    if (elements is None) == (max_length is None):
        raise GeometryError("give exactly one of elements or max_length")
    if max_length is not None:
        if not max_length > 0:
            raise GeometryError(f"max_length must be positive, got {max_length}")
        return np.maximum(1, np.ceil(lengths / max_length - 1e-12)).astype(int)
    assert elements is not None
    if elements < n_seg:
        raise GeometryError(f"{elements} elements cannot cover {n_seg} curve segments")
    share = lengths / lengths.sum() * elements
    counts = np.maximum(1, np.floor(share)).astype(int)
    # Largest remainder until the total is met (and take away where rounding overshot).
    while counts.sum() < elements:
        counts[np.argmax(share - counts)] += 1
    while counts.sum() > elements:
        idx = np.where(counts > 1)[0]
        counts[idx[np.argmin((share - counts)[idx])]] -= 1
    return counts


def split_chain(
    chain: np.ndarray, elements: int | None = None, max_length: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Split a chain into elements of equal arc length within each segment.

    Returns
    -------
    pieces
        ``(n_elements, 4, 2)`` cubic control points, one segment per element.
    owner
        ``(n_elements, 3)``: segment index, ``t0``, ``t1`` of each element in its segment.
    """
    chain = np.asarray(chain, dtype=float)
    lengths = chain_lengths(chain)
    if np.any(lengths <= 0.0):
        raise GeometryError(f"segment {int(np.argmin(lengths))} of the curve has zero length")
    counts = allocate_elements(lengths, elements, max_length)
    pieces, owner = [], []
    for k, (seg, length, count) in enumerate(zip(chain, lengths, counts)):
        inner = parameters_at_lengths(seg, length * np.arange(1, count) / count, length)
        # every piece of the segment at once (:func:`sub_segments`: each is sub_segment's)
        ts = np.concatenate([[0.0], inner, [1.0]])
        pieces.append(sub_segments(seg, ts[:-1], ts[1:]))
        owner.append(np.column_stack([np.full(count, float(k)), ts[:-1], ts[1:]]))
    if not pieces:  # (a chain of no segments)
        return np.array([]), np.array([])
    return np.concatenate(pieces), np.concatenate(owner)


def sub_segments(segment: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> np.ndarray:
    """:func:`sub_segment` for many ranges ``t0[i] <= t <= t1[i]`` of one segment at once:
    ``(m, 4, 2)``, each the scalar one bit for bit (the same blossom, elementwise)."""
    p = np.asarray(segment, dtype=float)
    t0, t1 = np.asarray(t0, dtype=float), np.asarray(t1, dtype=float)
    if not np.all((0.0 <= t0) & (t0 < t1) & (t1 <= 1.0)):
        i = int(np.argmin((0.0 <= t0) & (t0 < t1) & (t1 <= 1.0)))
        raise GeometryError(f"bad sub-segment range [{t0[i]}, {t1[i]}]")

    def blossom(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        u, v, w = u[:, None, None], v[:, None, None], w[:, None, None]
        a = (1 - u) * p[:-1] + u * p[1:]
        b = (1 - v) * a[:, :-1] + v * a[:, 1:]
        return (1 - w[:, 0]) * b[:, 0] + w[:, 0] * b[:, 1]

    return np.stack(
        [blossom(t0, t0, t0), blossom(t0, t0, t1), blossom(t0, t1, t1), blossom(t1, t1, t1)], axis=1
    )


def unit_normal(segment: np.ndarray, t: float) -> np.ndarray:
    """Unit normal (the unit tangent turned by +90 degrees) of a segment at ``t``."""
    d = evaluate(segment, t, 1)
    norm = math.hypot(d[0], d[1])
    if norm == 0.0:
        # Degenerate handle: the tangent is the direction of the second derivative (or the chord).
        d = evaluate(segment, t, 2) * (1 if t < 0.5 else -1)
        norm = math.hypot(d[0], d[1])
        if norm == 0.0:
            raise GeometryError("degenerate segment has no tangent")
    return np.array([-d[1], d[0]]) / norm


def unit_normals(segments: np.ndarray, t: float) -> np.ndarray:
    """:func:`unit_normal` of every segment ``(n, 4, 2)`` at ``t``: ``(n, 2)``, each row
    the scalar one bit for bit (the same :func:`evaluate_each`, ``math.hypot`` and
    division; a degenerate handle goes through :func:`unit_normal`)."""
    segs = np.asarray(segments, dtype=float)
    d = evaluate_each(segs, t, 1)
    norm = np.array([math.hypot(x, y) for x, y in d.tolist()])
    out = np.stack([-d[:, 1], d[:, 0]], axis=-1) / np.where(norm == 0.0, 1.0, norm)[:, None]
    for k in np.nonzero(norm == 0.0)[0]:
        out[k] = unit_normal(segs[k], t)
    return out


def closest_point(pieces: np.ndarray, point: np.ndarray) -> tuple[int, float, float]:
    """Closest point of a chain of cubic pieces to ``point``: piece index, ``t``, distance."""
    pieces = np.asarray(pieces, dtype=float)
    p = np.asarray(point, dtype=float)
    ts = np.linspace(0.0, 1.0, 65)
    samples = np.einsum("tj,kjc->ktc", bernstein(ts), pieces)  # every piece at once
    dist = np.linalg.norm(samples - p, axis=-1)
    nearest = dist.min(axis=1)
    # refine only the pieces that can hold the closest point: between samples a piece
    # comes at most its largest sample spacing nearer than its nearest sample
    spacing = np.linalg.norm(np.diff(samples, axis=1), axis=-1).max(axis=1)
    best = (0, 0.0, np.inf)
    for k in np.nonzero(nearest - spacing <= nearest.min())[0]:
        seg = pieces[k]
        d = dist[k]
        i = int(np.argmin(d))
        t = ts[i]
        for _ in range(30):  # Newton on (r - p) . r' = 0
            r, r1, r2 = evaluate(seg, t) - p, evaluate(seg, t, 1), evaluate(seg, t, 2)
            denom = r1 @ r1 + r @ r2
            if denom <= 0:
                break
            t_new = min(1.0, max(0.0, t - (r @ r1) / denom))
            if abs(t_new - t) < 1e-15:
                break
            t = t_new
        gap = float(np.linalg.norm(evaluate(seg, t) - p))
        if gap < best[2]:
            best = (int(k), float(t), gap)
    return best
