"""The area, centroid and polar moment of a region bounded by a closed chain of cubic
Bézier segments (a rigid body drawn as a contour: ``[[body]] from = "<curve>"``).

By Green's theorem the area integrals are contour integrals,

    A = ∮ x dy,   ∫ x dA = ∮ x²/2 dy,   ∫ y dA = -∮ y²/2 dx,
    ∫ x² dA = ∮ x³/3 dy,   ∫ y² dA = -∮ y³/3 dx,

whose integrands along a cubic are polynomials of degree at most 11 in the parameter:
eight Gauss-Legendre points per segment integrate them exactly (to round-off). The
region is taken counter-clockwise whichever way the chain runs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError
from .bezier import as_chain, bernstein
from .gauss import leggauss


@dataclass(frozen=True)
class AreaProperties:
    """``area`` (m^2), ``centroid`` (m) and ``polar`` the polar second moment of area
    about the centroid (m^4): a plate of areal density ``rho w`` has mass ``rho w area``
    and rotary inertia ``rho w polar``."""

    area: float
    centroid: tuple[float, float]
    polar: float


def is_closed(chain: np.ndarray, tol: float = 1e-9) -> bool:
    """The chain ends where it starts (within ``tol`` of its size)."""
    pts = np.asarray(chain, dtype=float)
    size = float(np.ptp(pts, axis=0).max()) or 1.0
    return bool(np.linalg.norm(pts[-1] - pts[0]) <= tol * size)


def area_properties(points: np.ndarray) -> AreaProperties:
    """Area properties of the region a closed chain (``3n+1`` control points) bounds.

    Raises ``GeometryError`` if the chain is not closed or bounds no area.
    """
    chain = as_chain(np.asarray(points, dtype=float))  # (n, 4, 2)
    if not is_closed(np.asarray(points, dtype=float)):
        raise GeometryError("the curve is not closed (its end is not its start)")
    x_gauss, w_gauss = leggauss(8)
    t = 0.5 * (x_gauss + 1.0)
    w = 0.5 * w_gauss
    r = np.einsum("tj,kjc->ktc", bernstein(t), chain)
    d = np.einsum("tj,kjc->ktc", bernstein(t, 1), chain)
    x, y, dx, dy = r[..., 0], r[..., 1], d[..., 0], d[..., 1]
    # shift to a point of the curve first: the moments then lose no digits far from the origin
    x0, y0 = float(x.mean()), float(y.mean())
    x, y = x - x0, y - y0
    area = float(np.sum(w * x * dy))
    if not abs(area) > 0.0:
        raise GeometryError("the closed curve bounds no area")
    sx = float(np.sum(w * x**2 / 2 * dy))
    sy = float(np.sum(w * -(y**2) / 2 * dx))
    ixx = float(np.sum(w * x**3 / 3 * dy))
    iyy = float(np.sum(w * -(y**3) / 3 * dx))
    cx, cy = sx / area, sy / area
    polar = (ixx + iyy) - area * (cx * cx + cy * cy)
    sign = 1.0 if area > 0 else -1.0
    return AreaProperties(sign * area, (cx + x0, cy + y0), sign * polar)


def outline_points(points: np.ndarray, per_segment: int) -> np.ndarray:
    """A closed polygon through the chain: ``per_segment`` points on each segment, the
    end point (the start again) left out."""
    chain = as_chain(np.asarray(points, dtype=float))
    t = np.arange(per_segment) / per_segment
    return np.einsum("tj,kjc->ktc", bernstein(t), chain).reshape(-1, 2)


def join_loop(pieces: list[np.ndarray], tol: float = 1e-9) -> np.ndarray | None:
    """The chains ``pieces`` (control points each) joined end to start into one closed
    chain, turning pieces round as needed (the order of a drawing's curves, which its
    import split at corners and junctions, is not kept); ``None`` if they do not make
    one closed loop (within ``tol`` of their size)."""
    parts = [np.asarray(p, dtype=float) for p in pieces]
    if not parts:
        return None
    size = float(np.ptp(np.concatenate(parts), axis=0).max()) or 1.0
    gap = tol * size
    loop = [parts.pop(0)]
    while parts:
        end = loop[-1][-1]
        for k, p in enumerate(parts):
            if np.linalg.norm(p[0] - end) <= gap:
                loop.append(parts.pop(k))
                break
            if np.linalg.norm(p[-1] - end) <= gap:
                loop.append(parts.pop(k)[::-1])
                break
        else:
            return None
    chain = np.concatenate([loop[0], *(p[1:] for p in loop[1:])])
    if np.linalg.norm(chain[-1] - chain[0]) > gap:
        return None
    chain[-1] = chain[0]
    return chain
