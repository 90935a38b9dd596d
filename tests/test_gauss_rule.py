"""bezbeam.isogeo.gauss.leggauss is numpy's leggauss: its table, bit for bit, and every
other order numpy's own; the Gauss rules on [0, 1] integrate polynomials exactly."""

from __future__ import annotations

import numpy as np
import pytest

from bezbeam.isogeo import gauss
from bezbeam.solver.quadrature import gauss as unit_rule


@pytest.mark.parametrize("n", [*gauss.TABULATED, 1, 2, 4, 7, 24])
def test_the_rule_is_numpys_leggauss_bit_for_bit(n):
    x, w = gauss.leggauss(n)
    x0, w0 = np.polynomial.legendre.leggauss(n)
    for ours, numpys in ((x, x0), (w, w0)):
        assert ours.dtype == numpys.dtype == np.float64
        assert ours.shape == numpys.shape == (n,)
        assert ours.tobytes() == numpys.tobytes()


def test_the_tabulated_orders_are_those_a_run_uses():
    assert set(gauss.TABULATED) == {3, 5, 8, 16}  # elements (3, 5), plates (8), arc lengths (16)


def test_each_call_gives_new_arrays():
    x, w = gauss.leggauss(3)
    x[:] = 0.0
    assert gauss.leggauss(3)[0][0] != 0.0


@pytest.mark.parametrize("n", gauss.TABULATED)
def test_the_rules_on_the_unit_interval_integrate_polynomials_of_degree_2n_minus_1(n):
    x, w = unit_rule(n)
    for k in range(2 * n):
        assert w @ x**k == pytest.approx(1.0 / (k + 1), rel=1e-14, abs=1e-15)
