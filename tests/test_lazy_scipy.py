"""What a dynamic run on the compiled engine does without SciPy's csgraph and dense
linear algebra: the union-find against ``connected_components``, the QR-free
elimination of a one-coordinate group against the QR path, and the imports."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from bezbeam.isogeo import GeometryError
from bezbeam.solver.constraints import LinearConstraint, _eliminate_group, _eliminate_qr, eliminate
from bezbeam.solver.graph import components

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("n, edges", [(1, 0), (7, 0), (10, 4), (30, 20), (60, 45), (200, 150), (50, 400)])
def test_components_are_scipys(n, edges, rng):
    for _ in range(5):
        a = rng.integers(0, n, size=edges)
        b = rng.integers(0, n, size=edges)  # self loops and repeated edges included
        count, label = components(n, a, b)
        graph = sp.csr_matrix((np.ones(edges), (a, b)), shape=(n, n))
        expected_count, expected = connected_components(graph, directed=False)
        assert count == expected_count
        np.testing.assert_array_equal(label, expected)
        assert label.dtype == expected.dtype


def test_bipartite_components_are_scipys(rng):
    """The constraints' graph: rows, then the columns they touch."""
    n_rows, n_cols = 40, 70
    rr = rng.integers(0, n_rows, size=50)
    cc = rng.integers(0, n_cols, size=50)
    A = sp.csr_matrix((np.ones(len(rr)), (rr, cc)), shape=(n_rows, n_cols))
    expected_count, expected = connected_components(sp.bmat([[None, A], [A.T, None]]), directed=False)
    count, label = components(n_rows + n_cols, rr, n_rows + cc)
    assert count == expected_count
    np.testing.assert_array_equal(label, expected)


@pytest.mark.parametrize("a", [1.0, -1.0, 2.5, -3.7, 1e-3, -7.3e5, 0.1, 1 / 3, -1e-10])
@pytest.mark.parametrize("rhs", [0.0, 1.2, -0.35])
def test_one_coordinate_group_is_the_qr_result_bitwise(a, rhs):
    A, b = np.array([[a]]), np.array([rhs])
    fast = _eliminate_group(A, b, 1e-12)
    qr = _eliminate_qr(A, b, 1e-12)
    for x, y in zip(fast, qr, strict=True):
        assert x.shape == y.shape and x.dtype == y.dtype
        assert x.tobytes() == y.tobytes()


def test_a_zero_coefficient_still_takes_the_qr_path():
    with pytest.raises(GeometryError, match="contradict"):
        _eliminate_group(np.array([[0.0]]), np.array([1.0]), 1e-12)


def test_elimination_of_supports_is_the_qr_elimination_bitwise(monkeypatch, rng):
    rows = [
        LinearConstraint((int(i),), (float(c),), float(r))
        for i, c, r in zip([0, 3, 4, 9], [1.0, -2.0, 0.5, 3.0], rng.normal(size=4), strict=True)
    ]
    rows.append(LinearConstraint((5, 7), (1.0, -2.0), 0.25))  # a group of two coordinates
    fast = eliminate(12, rows)
    import bezbeam.solver.constraints as C

    monkeypatch.setattr(C, "_eliminate_group", C._eliminate_qr)
    slow = eliminate(12, rows)
    assert fast.q_p.tobytes() == slow.q_p.tobytes()
    np.testing.assert_array_equal(fast.free, slow.free)
    for x, y in ((fast.Z, slow.Z), (fast.P, slow.P)):
        assert x.shape == y.shape
        assert (x != y).nnz == 0
        np.testing.assert_array_equal(x.toarray(), y.toarray())


@pytest.mark.parametrize("sample", ["pendulum", "pendulum_ancf", "spaghetti"])
def test_a_compiled_dynamic_set_up_imports_no_dense_scipy(sample):
    """Every module a dynamic run imports, the problem and the compiled engine's plan
    (its band numbering) without scipy.linalg, scipy.sparse.linalg or csgraph (11 MB of
    memory); the run itself neither (its initial acceleration on the engine's banded
    factorisation): tests/test_mass_solve.py."""
    code = (
        "import sys\n"
        "import bezbeam.cli, bezbeam.study.run, bezbeam.study.simulate, bezbeam.solver.dynamics\n"
        "from bezbeam.io.scenario import read_scenario\n"
        "from bezbeam.study.build import build_problem\n"
        "from bezbeam.solver.dynamics.compiled.layout import plan\n"
        f"sc = read_scenario({str(ROOT / 'samples' / (sample + '.toml'))!r})\n"
        "problem = build_problem(sc)\n"
        "assert not isinstance(plan(problem), str)\n"
        "mods = ('scipy.linalg', 'scipy.sparse.linalg', 'scipy.sparse.csgraph')\n"
        "print(sorted(m for m in mods if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT
    ).stdout
    assert out.strip() == "[]"
