"""The arc-strain series of the structural model against a direct computation.

The oracle: for an arc of bend angle phi (length 1), the Hermite cubic through the end
points with end tangents along the arc, of the length that makes the mean axial
strain zero, and the director interpolated linearly between the end normals; its
shifted-Legendre strain coefficients from a 12-point Gauss sum.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from bezbeam.solver.elastic import StructuralModel

XQ, WQ = np.polynomial.legendre.leggauss(12)
XQ, WQ = 0.5 * (XQ + 1), 0.5 * WQ
P1, P2 = 2 * XQ - 1, 1 - 6 * XQ + 6 * XQ**2


def arc_state_strains(phi: float, m: float, t: np.ndarray = XQ) -> tuple[np.ndarray, np.ndarray]:
    """Axial and shear strain at the Gauss points of the arc state (counter-clockwise)."""
    R = 1.0 / phi
    th = np.array([-np.pi / 2 - phi / 2, -np.pi / 2 + phi / 2])  # centre above the chord
    A, B = (R * np.array([np.cos(t), np.sin(t)]) for t in th)
    tA, tB = (np.array([-np.sin(t), np.cos(t)]) for t in th)
    nA, nB = (np.array([-v[1], v[0]]) for v in (tA, tB))
    rx = (
        np.outer(6 * t * t - 6 * t, A)
        + np.outer(1 - 4 * t + 3 * t * t, m * tA)
        + np.outer(6 * t - 6 * t * t, B)
        + np.outer(3 * t * t - 2 * t, m * tB)
    )
    d = np.outer(1 - t, nA) + np.outer(t, nB)
    d /= np.linalg.norm(d, axis=1)[:, None]
    t1 = np.stack([d[:, 1], -d[:, 0]], axis=1)
    return np.sum(t1 * rx, axis=1) - 1.0, np.sum(d * rx, axis=1)


def exact_coefficients(phi: float) -> tuple[float, float]:
    """(axial P2, shear P1) coefficients of the arc state with zero mean axial strain."""
    m = brentq(lambda m: WQ @ arc_state_strains(phi, m)[0], 0.5, 2.0)
    g1, g2 = arc_state_strains(phi, m)
    return (WQ @ (g1 * P2)) / (WQ @ (P2 * P2)), (WQ @ (g2 * P1)) / (WQ @ (P1 * P1))


@pytest.mark.parametrize("phi", [0.05, 0.2, 0.4, 0.6, 0.8, -0.5])
def test_series_match_the_arc_state(phi):
    exact = (
        exact_coefficients(phi)
        if phi > 0
        else tuple(s * c for s, c in zip((1, -1), exact_coefficients(-phi)))
    )
    series = StructuralModel.arc_strains(np.array(phi))[0]
    assert series[0] == pytest.approx(exact[0], rel=2e-3)
    assert series[1] == pytest.approx(exact[1], rel=2e-3)


def test_series_derivatives_match_finite_differences():
    phi, h = 0.37, 1e-6
    p, dp, ddp = StructuralModel.arc_strains(np.array([phi]))
    plus, minus = (
        StructuralModel.arc_strains(np.array([phi + h]))[0],
        StructuralModel.arc_strains(np.array([phi - h]))[0],
    )
    assert np.allclose(dp, (plus - minus) / (2 * h), rtol=1e-8)
    dplus, dminus = (
        StructuralModel.arc_strains(np.array([phi + h]))[1],
        StructuralModel.arc_strains(np.array([phi - h]))[1],
    )
    assert np.allclose(ddp, (dplus - dminus) / (2 * h), rtol=1e-7)


def test_corrected_strains_vanish_on_the_arc_state():
    # At the element's 3 Gauss points the corrected axial and shear strains of the arc
    # state are orders of magnitude below the uncorrected ones.
    phi = 0.4
    m = brentq(lambda m: WQ @ arc_state_strains(phi, m)[0], 0.5, 2.0)
    xg = np.polynomial.legendre.leggauss(3)[0] * 0.5 + 0.5
    g1, g2 = arc_state_strains(phi, m, xg)
    c = StructuralModel.arc_strains(np.array(phi))[0]
    r1, r2 = g1 - c[0] * (1 - 6 * xg + 6 * xg**2), g2 - c[1] * (2 * xg - 1)
    print(
        f"\narc phi={phi}: axial {np.abs(g1).max():.2e} -> {np.abs(r1).max():.2e}, "
        f"shear {np.abs(g2).max():.2e} -> {np.abs(r2).max():.2e}"
    )
    assert np.abs(r1).max() < 2e-2 * np.abs(g1).max()
    assert np.abs(r2).max() < 2e-2 * np.abs(g2).max()
