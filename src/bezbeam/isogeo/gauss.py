"""Gauss-Legendre rules on ``[-1, 1]``: numpy's ``numpy.polynomial.legendre.leggauss``.

The orders that bezbeam's runs use by default (3 and 5 points along an element, 8 over a
plate's edge, 16 for arc lengths at import) come from a table of leggauss's own float64
values (the same bits: tests/test_gauss_rule.py), so that a run need not execute
numpy.polynomial (3.5-5 ms at import on this machine; :data:`bezbeam.cli.UNUSED_MODULES`); any
other order is numpy's.
"""

from __future__ import annotations

import numpy as np

_TABLE: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {
    3: (
        (
            -0.7745966692414834,
            0.0,
            0.7745966692414834,
        ),
        (
            0.5555555555555557,
            0.8888888888888888,
            0.5555555555555557,
        ),
    ),
    5: (
        (
            -0.906179845938664,
            -0.5384693101056831,
            0.0,
            0.5384693101056831,
            0.906179845938664,
        ),
        (
            0.23692688505618928,
            0.4786286704993663,
            0.5688888888888887,
            0.4786286704993663,
            0.23692688505618928,
        ),
    ),
    8: (
        (
            -0.9602898564975362,
            -0.7966664774136267,
            -0.525532409916329,
            -0.18343464249564978,
            0.18343464249564978,
            0.525532409916329,
            0.7966664774136267,
            0.9602898564975362,
        ),
        (
            0.10122853629037706,
            0.22238103445337443,
            0.3137066458778869,
            0.36268378337836166,
            0.36268378337836166,
            0.3137066458778869,
            0.22238103445337443,
            0.10122853629037706,
        ),
    ),
    16: (
        (
            -0.9894009349916499,
            -0.9445750230732326,
            -0.8656312023878318,
            -0.755404408355003,
            -0.6178762444026438,
            -0.45801677765722737,
            -0.2816035507792589,
            -0.09501250983763744,
            0.09501250983763744,
            0.2816035507792589,
            0.45801677765722737,
            0.6178762444026438,
            0.755404408355003,
            0.8656312023878318,
            0.9445750230732326,
            0.9894009349916499,
        ),
        (
            0.027152459411754176,
            0.062253523938647456,
            0.0951585116824926,
            0.12462897125553407,
            0.1495959888165767,
            0.16915651939500265,
            0.18260341504492364,
            0.18945061045506864,
            0.18945061045506864,
            0.18260341504492364,
            0.16915651939500265,
            0.1495959888165767,
            0.12462897125553407,
            0.0951585116824926,
            0.062253523938647456,
            0.027152459411754176,
        ),
    ),
}
"""Points and weights of numpy's ``leggauss(n)`` (its float64 values, as ``repr`` writes
them: each literal reads back to the same bits)."""

TABULATED = tuple(_TABLE)


def leggauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.polynomial.legendre.leggauss(n)``: ``n`` points and weights on ``[-1, 1]``,
    new arrays (float64)."""
    if n in _TABLE:
        x, w = _TABLE[n]
        return np.array(x), np.array(w)
    from numpy.polynomial.legendre import leggauss as numpys

    return numpys(n)
