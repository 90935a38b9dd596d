import numpy as np
import pytest

from bezbeam.isogeo import as_chain, mesh_chain


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def quarter_circle_chain(radius: float = 1.0, segments: int = 2) -> np.ndarray:
    """A quarter circle as ``segments`` standard cubic arcs (G1 and C1 in arc length)."""
    angles = np.linspace(0.0, np.pi / 2, segments + 1)
    k = 4.0 / 3.0 * np.tan((angles[1] - angles[0]) / 4.0)
    pts = []
    for a, b in zip(angles[:-1], angles[1:]):
        p0 = radius * np.array([np.cos(a), np.sin(a)])
        p3 = radius * np.array([np.cos(b), np.sin(b)])
        t0 = np.array([-np.sin(a), np.cos(a)])
        t3 = np.array([-np.sin(b), np.cos(b)])
        seg = [p0, p0 + k * radius * t0, p3 - k * radius * t3, p3]
        pts += seg if not pts else seg[1:]
    return as_chain(np.array(pts))


@pytest.fixture
def quarter_circle():
    return quarter_circle_chain


def random_lengths(rng, n, ratio=7.0):
    """Element lengths spread over 1 : ratio (both extremes present)."""
    l = rng.uniform(1.0, ratio, n)
    l[0], l[-1] = 1.0, ratio
    return rng.permutation(l) * 0.1


@pytest.fixture
def lengths_factory():
    return random_lengths


@pytest.fixture
def curved_mesh():
    return mesh_chain(quarter_circle_chain(1.0, 2), elements=6)
