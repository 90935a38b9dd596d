"""Bézier extraction, degree elevation and tolerance-bounded cubic approximation."""

import numpy as np
import pytest
from scipy.interpolate import BSpline

from bezbeam.isogeo import GeometryError
from bezbeam.isogeo.bspline import (
    approximate,
    bezier_point,
    elevate,
    extract_bezier,
    to_cubic,
    to_cubic_chain,
)


def random_spline(rng, degree, n=10, repeat=False):
    inner = np.sort(rng.uniform(0.05, 0.95, n - degree - 1))
    if repeat:  # a knot of multiplicity `degree` (C0 there)
        inner[2 : 2 + degree] = inner[2]
    knots = np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])
    return knots, rng.normal(size=(n, 2))


def span_error(degree, knots, points, segments, per_span=50):
    """Largest distance between the extracted segments and scipy's B-spline inside each span."""
    oracle = BSpline(knots, points, degree)
    spans = np.unique(knots[degree : len(knots) - degree])
    s = (np.arange(per_span) + 0.5) / per_span  # interior: no ambiguity at discontinuities
    err = 0.0
    for seg, a, b in zip(segments, spans[:-1], spans[1:]):
        err = max(err, np.abs(bezier_point(seg, s) - oracle(a + (b - a) * s)).max())
    return err, len(spans) - 1


@pytest.mark.parametrize("degree", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("repeat", [False, True], ids=["simple-knots", "repeated-knot"])
def test_extraction_reproduces_the_bspline(rng, degree, repeat):
    knots, points = random_spline(rng, degree, repeat=repeat)
    segments = extract_bezier(degree, knots, points)
    err, spans = span_error(degree, knots, points, segments)
    assert len(segments) == spans
    assert err < 1e-12 * np.abs(points).max()


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_elevation_is_exact(rng, degree):
    seg = rng.normal(size=(degree + 1, 3))
    t = rng.uniform(0, 1, 100)
    up = elevate(seg)
    assert up.shape == (degree + 2, 3)
    assert np.abs(bezier_point(up, t) - bezier_point(seg, t)).max() < 1e-14
    assert np.abs(bezier_point(to_cubic(seg), t) - bezier_point(seg, t)).max() < 1e-14


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_polynomial_splines_become_exact_cubic_chains(rng, degree):
    knots, points = random_spline(rng, degree)
    chain = to_cubic_chain(degree, knots, points)
    assert chain.exact and chain.deviation == 0.0 and chain.segments.shape[1:] == (4, 2)
    err, _ = span_error(degree, knots, points, chain.segments)
    assert err < 1e-12 * np.abs(points).max()


def circle_nurbs(radius=2.0, centre=(1.0, -0.5)):
    """The standard 9-point rational quadratic full circle."""
    c = np.array(centre)
    corners = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    w = np.array([1, np.sqrt(0.5)] * 4 + [1])
    knots = np.array([0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], float) / 4
    return knots, c + radius * corners, w, c, radius


@pytest.mark.parametrize("tol", [1e-3, 1e-6, 1e-9])
def test_circle_within_tolerance(tol):
    knots, points, weights, centre, radius = circle_nurbs()
    chain = to_cubic_chain(2, knots, points, weights, tol=tol)
    assert not chain.exact and chain.deviation <= tol
    # Independent check: the distance from the centre on dense samples of every segment.
    t = np.linspace(0, 1, 1001)
    radial = max(
        np.abs(np.linalg.norm(bezier_point(s, t) - centre, axis=1) - radius).max() for s in chain.segments
    )
    assert radial <= tol
    # Closed and joined end to start.
    assert np.abs(chain.segments[1:, 0] - chain.segments[:-1, 3]).max() < 1e-12
    assert np.abs(chain.segments[0, 0] - chain.segments[-1, 3]).max() < 1e-12


def test_analytic_arc_and_reported_deviation_is_measured():
    def value(t):
        return np.stack([np.cos(t), np.sin(t)], -1)

    def derivative(t):
        return np.stack([-np.sin(t), np.cos(t)], -1)

    chain = approximate(value, derivative, 0.0, 3.0, tol=1e-6)
    t = np.linspace(0, 1, 2001)
    radial = max(np.abs(np.linalg.norm(bezier_point(s, t), axis=1) - 1).max() for s in chain.segments)
    assert radial <= chain.deviation * 1.01 <= 1.01e-6
    # Halving the tolerance adds segments (the cubic Hermite error falls like h^4).
    finer = approximate(value, derivative, 0.0, 3.0, tol=1e-6 / 16)
    assert len(chain.segments) < len(finer.segments) <= 2 * len(chain.segments) + 2


@pytest.mark.parametrize(
    "degree, knots, n, message",
    [
        (3, [0, 0, 0, 0, 1, 1, 1], 4, "needs 8 knots"),
        (2, [0, 0, 0, 1, 0.5, 1], 3, "non-decreasing"),
        (2, [0, 0, 0, np.nan, 1, 1], 3, "finite"),
        (0, [0, 1], 1, "degree"),
        (1, [0, 0, 0, 0], 2, "no parameter range"),
    ],
)
def test_bad_splines(degree, knots, n, message):
    with pytest.raises(GeometryError, match=message):
        to_cubic_chain(degree, np.array(knots, float), np.zeros((n, 2)))


def test_bad_weights_and_runaway_tolerance():
    knots, points, weights, _, _ = circle_nurbs()
    with pytest.raises(GeometryError, match="weights"):
        to_cubic_chain(2, knots, points, -weights)
    with pytest.raises(GeometryError, match="more than"):
        approximate(
            lambda t: np.stack([np.sign(t - 0.5), t], -1),
            lambda t: np.stack([0 * t, 1 + 0 * t], -1),
            0.0,
            1.0,
            tol=1e-9,
            max_segments=64,
        )
