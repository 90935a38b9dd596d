"""B-splines and NURBS: extraction, elevation, knot operations.

* :func:`bezier_extraction`: the extraction operators of Borden et al. (2011),
  ``P_bezier[e] = C[e] @ P``, one per non-empty knot span.
* :func:`elevate`, :func:`to_cubic`: exact degree elevation of a Bézier segment.
  (Cubic chains of any spline, exact or within a tolerance: :mod:`bezbeam.isogeo.fit`.)
* :func:`bezier_knots`, :func:`bezier_to_spline`: Bézier segments joined end to start
  as one B-spline (the inverse of :func:`extract_bezier` for such knot vectors).
* :func:`insert_knot` (Boehm), :func:`sub_spline` (the curve on a sub-range, exact, by
  knot insertion), :func:`reverse_spline`, :func:`closest_parameter` (Newton on
  :func:`nurbs_functions`): the B-spline operations the CAD readers trim edges with.

Axis convention: control points are ``(n, dim)`` arrays (2D or 3D); a cubic chain is
``(segments, 4, dim)``. Knot vectors are full (``len(knots) = n + degree + 1``).
"""

from __future__ import annotations

from collections.abc import Callable
from math import comb

import numpy as np

from ..errors import GeometryError
from . import sets


def check_spline(degree: int, knots: np.ndarray, n_points: int) -> np.ndarray:
    """Validate a degree / knot vector / control-point count triple; the knots as floats."""
    k = np.asarray(knots, dtype=float)
    if degree < 1:
        raise GeometryError(f"degree must be at least 1, got {degree}")
    if k.ndim != 1 or len(k) != n_points + degree + 1:
        raise GeometryError(
            f"a degree-{degree} spline with {n_points} control points needs {n_points + degree + 1}"
            f" knots, got {k.size}"
        )
    if not np.all(np.isfinite(k)) or np.any(np.diff(k) < 0):
        raise GeometryError("knots must be finite and non-decreasing")
    if k[degree] >= k[-degree - 1]:
        raise GeometryError("the knot vector spans no parameter range")
    return k


def check_weights(weights: np.ndarray | None, n_points: int) -> np.ndarray | None:
    """The weights as floats (``None`` for a polynomial spline), checked."""
    if weights is None:
        return None
    w = np.asarray(weights, dtype=float)
    if w.shape != (n_points,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise GeometryError("weights must be positive finite numbers, one per control point")
    return w


def bezier_extraction(degree: int, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extraction operators of every non-empty knot span (Borden et al. 2011, Alg. 1).

    Returns
    -------
    operators
        ``(spans, degree+1, degree+1)``; the Bézier points of span ``e`` are
        ``operators[e] @ P[first[e] : first[e] + degree + 1]``.
    first
        ``(spans,)`` index of the first control point of each span.
    """
    p = int(degree)
    U = np.asarray(knots, dtype=float)
    m = len(U)
    a, b = p + 1, p + 2
    ops = [np.eye(p + 1)]
    firsts = [0]
    alphas = np.zeros(p + 1)
    while b < m:
        C_next = np.eye(p + 1)
        i = b
        while b < m and U[b] == U[b - 1]:
            b += 1
        mult = b - i + 1
        if mult < p:
            numer = U[b - 1] - U[a - 1]
            for j in range(p, mult, -1):
                alphas[j - mult - 1] = numer / (U[a + j - 1] - U[a - 1])
            r = p - mult
            for j in range(1, r + 1):
                save = r - j + 1
                s = mult + j
                C = ops[-1]
                for k in range(p, s - 1, -1):
                    alpha = alphas[k - s]
                    C[:, k] = alpha * C[:, k] + (1.0 - alpha) * C[:, k - 1]
                if b < m:
                    C_next[save - 1 : j + save, save - 1] = C[p - j : p + 1, p]
        if b < m:
            ops.append(C_next)
            firsts.append(b - p - 1)
            a, b = b, b + 1
    # The recurrence builds C^T acting on local points: P_bez = C^T P_local.
    operators = np.array([C.T for C in ops])
    first = np.array(firsts)
    # Drop the trailing operator created by the final knots (it covers no span).
    spans = int(np.sum(np.diff(sets.unique(U[p : m - p])) > 0))
    return operators[:spans], first[:spans]


def extract_bezier(degree: int, knots: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bézier control points ``(spans, degree+1, dim)`` of a polynomial B-spline."""
    P = np.asarray(points, dtype=float)
    check_spline(degree, knots, len(P))
    ops, first = bezier_extraction(degree, knots)
    return np.array([C @ P[f : f + degree + 1] for C, f in zip(ops, first)])


def elevate(segment: np.ndarray) -> np.ndarray:
    """Exact degree elevation of one Bézier segment ``(p+1, dim) -> (p+2, dim)``."""
    P = np.asarray(segment, dtype=float)
    p = len(P) - 1
    Q = np.empty((p + 2, P.shape[1]))
    Q[0], Q[-1] = P[0], P[-1]
    for i in range(1, p + 1):
        Q[i] = i / (p + 1) * P[i - 1] + (1 - i / (p + 1)) * P[i]
    return Q


def to_cubic(segment: np.ndarray) -> np.ndarray:
    """A Bézier segment of degree 1 to 3 as a cubic (exact)."""
    P = np.asarray(segment, dtype=float)
    if not 2 <= len(P) <= 4:
        raise GeometryError(f"only degrees 1 to 3 elevate to a cubic exactly, got degree {len(P) - 1}")
    while len(P) < 4:
        P = elevate(P)
    return P


def bezier_point(segment: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points of a Bézier segment of any degree at parameters ``t`` (Bernstein form)."""
    P = np.asarray(segment, dtype=float)
    p = len(P) - 1
    t = np.asarray(t, dtype=float)[..., None]
    basis = np.stack([comb(p, i) * t[..., 0] ** i * (1 - t[..., 0]) ** (p - i) for i in range(p + 1)], -1)
    return basis @ P


def nurbs_functions(
    degree: int, knots: np.ndarray, points: np.ndarray, weights: np.ndarray | None = None
) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[np.ndarray], np.ndarray]]:
    """Value and first derivative of a (rational) B-spline (scipy ``BSpline`` on
    homogeneous coordinates)."""
    from scipy.interpolate import BSpline

    P = np.asarray(points, dtype=float)
    k = check_spline(degree, knots, len(P))
    checked = check_weights(weights, len(P))
    w = np.ones(len(P)) if checked is None else checked
    H = BSpline(k, np.column_stack([P * w[:, None], w]), degree)
    dH = H.derivative()

    def value(t: np.ndarray) -> np.ndarray:
        h = H(t)
        return h[..., :-1] / h[..., -1:]

    def derivative(t: np.ndarray) -> np.ndarray:
        h, dh = H(t), dH(t)
        return (dh[..., :-1] * h[..., -1:] - h[..., :-1] * dh[..., -1:]) / h[..., -1:] ** 2

    return value, derivative


def bezier_knots(degree: int, count: int) -> np.ndarray:
    """The knot vector of ``count`` Bézier segments of ``degree`` joined end to start:
    segment ``i`` on ``[i, i + 1]``, the joins of multiplicity ``degree`` (C0)."""
    if degree < 1 or count < 1:
        raise GeometryError(f"need a degree and a segment count of at least 1, got {degree} and {count}")
    return np.r_[np.zeros(1), np.repeat(np.arange(count + 1, dtype=float), degree), np.full(1, float(count))]


def bezier_to_spline(segments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bézier segments ``(n, degree+1, dim)`` joined end to start as one B-spline: its
    knots (:func:`bezier_knots`) and control points ``(n * degree + 1, dim)``. Each
    segment's first point is taken to be the previous one's last (it is dropped)."""
    segs = np.asarray(segments, dtype=float)
    if segs.ndim != 3 or len(segs) == 0 or segs.shape[1] < 2:
        raise GeometryError(f"expected Bézier segments (n, degree + 1, dim), got shape {segs.shape}")
    points = np.concatenate([segs[0]] + [s[1:] for s in segs[1:]])
    return bezier_knots(segs.shape[1] - 1, len(segs)), points


def _insert_once(degree: int, knots: np.ndarray, P: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    k = int(np.searchsorted(knots, t, side="right") - 1)
    k = min(max(k, degree), len(knots) - degree - 2)
    Q = np.empty((len(P) + 1, P.shape[1]))
    Q[: k - degree + 1] = P[: k - degree + 1]
    Q[k + 1 :] = P[k:]
    for i in range(k - degree + 1, k + 1):
        den = knots[i + degree] - knots[i]
        a = 0.0 if den == 0 else (t - knots[i]) / den
        Q[i] = a * P[i] + (1 - a) * P[i - 1]
    return np.insert(knots, k + 1, t), Q


def insert_knot(
    degree: int, knots: np.ndarray, points: np.ndarray, t: float, times: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Insert the knot ``t`` ``times`` times (Boehm's algorithm): the same curve with
    ``times`` more knots and control points.

    ``t`` must lie in the parameter range ``knots[degree] .. knots[-degree - 1]`` and
    its multiplicity stay at most ``degree``. For a rational spline pass homogeneous
    control points (``w * x`` and ``w`` as the last column): insertion is linear in the
    control points. Raises ``GeometryError`` otherwise.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2:
        raise GeometryError(f"control points must be an (n, dim) array, got shape {P.shape}")
    K = check_spline(degree, knots, len(P))
    t = float(t)
    lo, hi = K[degree], K[-degree - 1]
    if not lo <= t <= hi:
        raise GeometryError(f"knot {t:g} is outside the parameter range [{lo:g}, {hi:g}]")
    have = int(np.count_nonzero(K == t))
    if times < 0 or (times and have + times > degree):
        raise GeometryError(
            f"inserting knot {t:g} {times} times gives multiplicity {have + times}; at most {degree}"
        )
    for _ in range(times):
        K, P = _insert_once(degree, K, P, t)
    return K, P


def sub_spline(
    degree: int,
    knots: np.ndarray,
    points: np.ndarray,
    t0: float,
    t1: float,
    weights: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The (rational) B-spline on ``[t0, t1]``, part of its parameter range, exactly:
    ``t0`` and ``t1`` inserted to multiplicity ``degree`` (:func:`insert_knot` on the
    homogeneous points) and what lies outside dropped. The result is clamped (``t0`` and
    ``t1`` of multiplicity ``degree + 1``) and keeps the parameter: it is the same
    curve as the input on ``[t0, t1]``.

    Returns ``(knots, points, weights)``; ``weights`` is ``None`` for a polynomial input.
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2:
        raise GeometryError(f"control points must be an (n, dim) array, got shape {P.shape}")
    K = check_spline(degree, knots, len(P))
    w = check_weights(weights, len(P))
    lo, hi = K[degree], K[-degree - 1]
    if not lo <= t0 < t1 <= hi:
        raise GeometryError(
            f"the sub-range [{t0:g}, {t1:g}] is not an increasing part of the parameter range [{lo:g}, {hi:g}]"
        )
    ww = np.ones(len(P)) if w is None else w
    H = np.c_[P * ww[:, None], ww]
    for t in (t0, t1):
        have = int(np.count_nonzero(K == t))
        if have < degree:
            K, H = insert_knot(degree, K, H, t, degree - have)
    last_a = int(np.searchsorted(K, t0, side="right")) - 1
    first_b = int(np.searchsorted(K, t1, side="left"))
    Hn = H[last_a - degree : first_b]
    new_knots = np.r_[np.full(degree + 1, t0), K[last_a + 1 : first_b], np.full(degree + 1, t1)]
    dim = P.shape[1]
    return new_knots, Hn[:, :dim] / Hn[:, dim:], None if w is None else Hn[:, dim].copy()


def reverse_spline(
    knots: np.ndarray, points: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The same B-spline traversed the other way, on the same parameter range:
    ``C_reversed(t) = C(a + b - t)`` for the range ``[a, b]`` of the knot vector's ends."""
    k = np.asarray(knots, dtype=float)
    P = np.asarray(points, dtype=float)
    w = None if weights is None else np.asarray(weights, dtype=float)[::-1].copy()
    return (k[0] + k[-1]) - k[::-1], P[::-1].copy(), w


def closest_parameter(
    degree: int,
    knots: np.ndarray,
    points: np.ndarray,
    point: np.ndarray,
    weights: np.ndarray | None = None,
    end_first: bool = False,
) -> float:
    """The parameter of the point of the (rational) B-spline nearest to ``point``.

    An end of the curve within 1e-9 x its size of ``point`` is taken at once (the start
    first, or the end with ``end_first``: they differ on a closed curve); otherwise the
    nearest of dense samples, refined by Newton's method on the squared distance.
    """
    value, derivative = nurbs_functions(degree, knots, points, weights)
    P = np.asarray(points, dtype=float)
    p = np.asarray(point, dtype=float)
    k = np.asarray(knots, dtype=float)
    lo, hi = k[degree], k[-degree - 1]
    size = float(np.ptp(P, axis=0).max()) or 1.0
    for t in (hi, lo) if end_first else (lo, hi):
        if np.linalg.norm(value(np.array([t]))[0] - p) <= 1e-9 * size:
            return float(t)
    ts = np.linspace(lo, hi, 64 * (len(P) + 1))
    d = np.linalg.norm(value(ts) - p, axis=1)
    t = float(ts[int(np.argmin(d))])
    for _ in range(50):
        r = value(np.array([t]))[0] - p
        dr = derivative(np.array([t]))[0]
        den = dr @ dr
        if not den > 0:
            break
        step = (r @ dr) / den
        t = min(max(t - step, lo), hi)
        if abs(step) < 1e-15 * (hi - lo):
            break
    return t
