"""Gauss-Legendre rules on the unit interval."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..isogeo.gauss import leggauss


@lru_cache(maxsize=32)
def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


def gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points and weights of the ``n``-point Gauss rule on ``[0, 1]`` (weights sum to 1)."""
    if n < 1:
        raise ValueError(f"a Gauss rule needs at least one point, got {n}")
    return _gauss(int(n))


def gauss_2d(nx: int, ny: int, height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tensor rule over ``xi in [0, 1]``, ``y in [-h/2, h/2]``: ``xi``, ``y``, weights (sum ``h``)."""
    xg, wx = gauss(nx)
    yg, wy = gauss(ny)
    xi = np.repeat(xg, ny)
    y = np.tile((yg - 0.5) * height, nx)
    w = np.repeat(wx, ny) * np.tile(wy, nx) * height
    return xi, y, w
