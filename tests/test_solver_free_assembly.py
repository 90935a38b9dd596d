"""The reduced residual and tangent assembled straight into the free coordinates
(:meth:`Problem.static_residual`, :meth:`Assembler.matrix_csc`) against the route it
replaces: the full force and tangent, then ``Z^T (Q - f)`` and ``Z^T K Z``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from bezbeam.io.scenario import read_scenario
from bezbeam.solver.assembly import Assembler
from bezbeam.study.build import build_problem

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def test_matrix_csc_is_the_csr_matrix():
    rng = np.random.default_rng(3)
    E = sp.random(36, 20, density=0.2, random_state=4, format="csr")
    asm = Assembler(E)
    blocks = rng.standard_normal((3, 12, 12))  # not symmetric
    dense = asm.matrix(blocks).toarray()
    K = asm.matrix_csc(blocks)
    assert K.format == "csc"
    np.testing.assert_allclose(K.toarray(), dense, rtol=0, atol=1e-14 * np.abs(dense).max())
    expected = sum(E[12 * e : 12 * e + 12].T @ blocks[e] @ E[12 * e : 12 * e + 12] for e in range(3))
    np.testing.assert_allclose(dense, np.asarray(expected), rtol=0, atol=1e-13 * np.abs(dense).max())


@pytest.mark.parametrize("sample", ["arch", "frame_svg", "column_buckling", "spaghetti", "arch_step"])
def test_static_residual_matches_the_full_assembly(sample):
    problem = build_problem(read_scenario(SAMPLES / f"{sample}.toml"))
    Z = problem.elimination.Z
    u = problem.elimination.reduce(problem.q0)
    u = u + 1e-3 * np.abs(u).max() * np.random.default_rng(1).standard_normal(u.shape)
    r, K, f_norm = problem.static_residual(u, 0.7, 1.0)
    q = problem.expand(u, 1.0, 0.7)
    _, Q, K_full = problem.internal(q)
    f, Kf = problem.loads.force(q, 1.0, 0.7, True)
    if Kf is not None:
        K_full = K_full - Kf
    r_ref, K_ref = Z.T @ (Q - f), (Z.T @ K_full @ Z).toarray()
    np.testing.assert_allclose(r, r_ref, rtol=0, atol=1e-12 * np.abs(r_ref).max())
    np.testing.assert_allclose(K.toarray(), K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
    assert f_norm == pytest.approx(float(np.linalg.norm(Z.T @ f)), rel=1e-14)
    r_only, none, _ = problem.static_residual(u, 0.7, 1.0, tangent=False)
    assert none is None
    np.testing.assert_array_equal(r_only, r)
