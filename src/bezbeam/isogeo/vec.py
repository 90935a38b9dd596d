"""Small 2D vector helpers used across bezbeam (last axis holds x, y)."""

from __future__ import annotations

import numpy as np


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar 2D cross product ``a_x b_y - a_y b_x`` over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def perp(a: np.ndarray) -> np.ndarray:
    """``a`` turned by +90 degrees: ``(-a_y, a_x)``."""
    return np.stack([-a[..., 1], a[..., 0]], axis=-1)
