"""The consistent initial acceleration ``M_free qdd0 = g`` on the compiled engine: its
banded ``L D L^T`` solve (:meth:`CompiledEngine.solve_mass`) against SuperLU and dense
``numpy.linalg`` on random banded SPD matrices and on the samples' mass matrices, to
a few units of round-off times the condition number; and a pendulum run without
scipy.linalg, scipy.sparse.linalg or scipy.sparse.csgraph."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from bezbeam.errors import SolverError
from bezbeam.io.scenario import read_scenario
from bezbeam.solver.constraints import LinearConstraint
from bezbeam.solver.dynamics import generalized_alpha, initial_acceleration, make_engine
from bezbeam.solver.dynamics.compiled import kernels
from bezbeam.solver.loads import Gravity
from bezbeam.solver.problem import Problem, Support
from bezbeam.study.build import build_problem
from command_process import first_importers

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"
EPS = np.finfo(float).eps
DENSE = ("scipy.linalg", "scipy.sparse.linalg", "scipy.sparse.csgraph")


def lower_band(A: np.ndarray, b: int) -> np.ndarray:
    """The kernels' band of a symmetric ``A``: ``band[j, k] = A[j + k, j]``, C order."""
    n = A.shape[0]
    band = np.zeros((n, b + 1))
    for k in range(min(b + 1, n)):
        band[: n - k, k] = np.diagonal(A, -k)
    return band


def random_spd_band(rng: np.random.Generator, n: int, b: int, spread: float) -> np.ndarray:
    """``D B D``: ``B`` a random symmetric diagonally dominant matrix of half-bandwidth
    ``b`` (well conditioned), ``D`` diagonal from ``10^-spread`` to 1 (coordinates of
    unlike scales, as a beam's positions and directors): SPD, condition up to about
    ``10^(2 spread)``."""
    B = np.tril(np.triu(rng.standard_normal((n, n)), -b))
    B = B + B.T
    B[np.diag_indices(n)] = np.abs(B).sum(axis=1) + 0.1
    d = 10.0 ** rng.uniform(-spread, 0.0, n)
    return d[:, None] * B * d[None, :]


@pytest.mark.parametrize(
    "n, b, spread", [(1, 0, 0.0), (2, 1, 1.0), (7, 3, 2.0), (60, 11, 1.0), (200, 11, 3.0), (300, 30, 4.0)]
)
def test_banded_solve_of_random_spd_matrices_is_the_dense_and_splu_solve(n, b, spread, rng):
    for _ in range(3):
        A = random_spd_band(rng, n, b, spread)
        band = lower_band(A, b)
        assert kernels.ldl_band(band)
        cond = np.linalg.cond(A)
        assert cond < 1e10  # the bound below says something
        for rhs in (rng.standard_normal(n), rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)):
            x = np.empty(n)
            kernels.ldl_solve(band, rhs.copy(), x)
            dense = np.linalg.solve(A, rhs)
            lu = splu(sp.csc_matrix(A)).solve(rhs)
            for ref in (dense, lu):
                error = np.linalg.norm(x - ref) / np.linalg.norm(ref)
                assert error <= 10 * EPS * cond, (error, cond)
            # backward stable: the residual is round-off of |A| |x|, whatever the condition
            residual = np.abs(A @ x - rhs).max() / (np.abs(A) @ np.abs(x)).max()
            assert residual <= 10 * EPS, residual


CASES = [
    ("pendulum", "bezier", 8),
    ("pendulum", "bezier", 64),
    ("pendulum", "ancf", 8),
    ("pendulum", "ancf", 64),
    ("pendulum", "ancf", 512),
    ("spaghetti", None, None),
    ("frame_svg", None, 8),  # two beams joined rigidly
    ("ring", None, None),  # the ends' tangents tied: the free coordinates renumbered for the band
]


def problem_of(sample: str, element: str | None, elements: int | None):
    if sample == "ring":  # the pendulum with r_x . e_y equal at both ends
        base = problem_of("pendulum", "bezier", 8)
        a, b = base.mesh.node_dofs(0, ("tangent",)), base.mesh.node_dofs(-1, ("tangent",))
        tie = LinearConstraint((int(a[1]), int(b[1])), (1.0, -1.0), 0.0)
        supports, loads = [Support(0, "pin")], [Gravity((0.0, -9.81))]
        return Problem(
            base.reference, "bezier", base.section, "structural", {}, supports, loads, constraints=[tie]
        )
    sc = read_scenario(SAMPLES / f"{sample}.toml")
    overrides: dict = {"analysis": "dynamic"} if sample == "frame_svg" else {}
    if element:
        overrides["element"] = element
    if elements:
        overrides["elements"] = elements
    return build_problem(sc.with_overrides(**overrides) if overrides else sc)


@pytest.mark.parametrize("sample, element, elements", CASES)
def test_compiled_mass_solve_is_superlus_on_the_samples(sample, element, elements, rng):
    """The engine's solve in the free coordinates' order (through its band numbering)
    against SuperLU and, where the matrix is small enough, the dense solve; the
    initial acceleration of a run (both engines through system.initial_acceleration)."""
    problem = problem_of(sample, element, elements)
    engine = make_engine(problem, "compiled")
    assert engine.name == "compiled"
    assert engine.expansion.permuted == (sample == "ring")
    M = problem.M_free.tocsc()
    n = M.shape[0]
    g = rng.standard_normal(n)
    x = engine.solve_mass(g)
    ref = splu(M).solve(g)
    numpy_engine = make_engine(problem, "numpy")
    assert np.array_equal(numpy_engine.solve_mass(g), ref)  # the NumPy engine keeps SuperLU
    if n <= 1200:
        dense = M.toarray()
        cond = np.linalg.cond(dense)
        error = max(np.linalg.norm(x - y) / np.linalg.norm(y) for y in (ref, np.linalg.solve(dense, g)))
        print(f"\n{sample} {element} {elements}: n {n}, cond {cond:.1e}, relative error {error:.1e}")
        assert error <= 10 * EPS * cond
    residual = np.abs(M @ x - g).max() / (abs(M) @ np.abs(x)).max()
    assert residual <= 100 * EPS
    u = problem.elimination.reduce(problem.q0)
    v = problem.elimination.reduce(problem.v0)
    a = initial_acceleration(problem, u, 0.0, v, engine.solve_mass)
    b = initial_acceleration(problem, u, 0.0, v)  # SuperLU, the default
    assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()
    first = next(generalized_alpha(problem, 1e-3, 1e-3, engine=engine))
    assert np.array_equal(first.qdd, problem.elimination.Z @ a + problem.drive.rates(0.0)[2])


def test_a_singular_mass_matrix_is_a_solver_error():
    problem = problem_of("pendulum", "bezier", 4)
    engine = make_engine(problem, "compiled")
    engine.mass.band[3, :] = 0.0  # a coordinate without mass
    with pytest.raises(SolverError, match="mass matrix"):
        engine.solve_mass(np.ones(engine.n_free))


@pytest.mark.parametrize("sample", ["pendulum", "pendulum_ancf"])
def test_a_pendulum_run_imports_no_dense_scipy(sample, tmp_path):
    """``bezbeam run`` of the pendulum (compiled engine, sensors, energies, the plot)
    imports none of scipy.linalg, scipy.sparse.linalg, scipy.sparse.csgraph itself."""
    args = ["run", str(SAMPLES / f"{sample}.toml"), "--elements", "8", "--t-end", "0.02", "-q"]
    args += ["--no-vtk", "-o", str(tmp_path / "out")]
    # an import inside SciPy on bezbeam's behalf is bezbeam's (numba, which the JIT kernels
    # import, imports scipy.linalg itself; an installation's ahead-of-time kernels import
    # no numba: tests/test_aot.py)
    done, seen = first_importers(args, tmp_path, DENSE, skip=("importlib", "<frozen", "/scipy/"))
    assert done.returncode == 0, done.stderr
    assert sorted(m for m, who in seen.items() if "bezbeam" in who) == []
