"""The compiled engine's set-up by index arithmetic against the SciPy construction it
replaces, bit for bit.

The reference functions below are the sparse-matrix construction the engine used before
(``Z[rows]``, ``multiply``, ``M[perm][:, perm]``, ``tocoo`` and ``np.add.at``, ``Z.T.tocsr() @ b``,
``A @ B``): every array the engine hands to the kernels must be equal to theirs in dtype,
shape and bytes, on the samples' problems (one beam, several beams, joints, drives,
rigid bodies) and on random matrices with explicit zeros, repeated and unsorted columns;
and an engine on the reference arrays takes the same states bit for bit.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from bezbeam.io.scenario import read_scenario
from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
from bezbeam.solver.dynamics.compiled import kernels, layout, stepper
from bezbeam.solver.dynamics.compiled.kernels import plain
from bezbeam.study.build import build_problem

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
CASES = [
    ("pendulum", 8),
    ("pendulum", 16),
    ("pendulum_ancf", None),
    ("four_bar", None),
    ("spinup", None),
    ("slider_crank", None),
    ("linkage", None),
]


def problem_of(name, elements):
    scenario = read_scenario(SAMPLES / f"{name}.toml")
    if elements is not None:
        scenario = scenario.with_overrides(elements=elements)
    return build_problem(scenario)


# -- the SciPy construction (as the engine built its arrays before) ------------------------


def ref_split_gather(E):
    coo = sp.coo_matrix(E)
    keep = coo.data != 0
    row, col, val = coo.row[keep], coo.col[keep], coo.data[keep]
    n = E.shape[0] // 12
    element, point, comp = row // 12, (row % 12) // 2, row % 2
    pairs, slot_of = np.unique(element * E.shape[1] + col // 2, return_inverse=True)
    pair_element = pairs // E.shape[1]
    counts = np.bincount(pair_element, minlength=n)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(pairs.size) - first[pair_element]
    index = np.zeros((n, 6), dtype=np.int64)
    index[:, :] = (pairs % E.shape[1])[first][:, None]
    index[pair_element, slot] = pairs % E.shape[1]
    G = np.zeros((2, n, 6, 6))
    G[comp, element, point, slot[slot_of]] = val
    return index, G[0]


def ref_band_layout(problem, index):
    dofs = layout.element_dofs(index)
    Z = problem.elimination.Z.tocsr()
    Zel = Z[dofs.ravel()].tocsr()
    Zel.eliminate_zeros()
    n = dofs.shape[0]
    owner = sp.csr_matrix(
        (np.ones(12 * n), (np.repeat(np.arange(n), 12), np.arange(12 * n))), shape=(n, 12 * n)
    )
    incidence = (owner @ abs(Zel)).tocsr()
    pattern = (incidence.T @ incidence + abs(problem.M_free)).tocsr()
    for extra in layout.body_couplings(problem):
        pattern = (pattern + abs(extra)).tocsr()
    pattern.data[:] = 1.0

    def width(p):
        c = (pattern if p is None else pattern[p][:, p]).tocoo()
        return int(np.abs(c.row - c.col).max(initial=0))

    identity = np.arange(Z.shape[1])
    w0 = width(None)
    neighbours = int(np.diff(pattern.indptr).max(initial=1)) - 1
    clique = int(np.diff(incidence.indptr).max(initial=1))
    if w0 <= max((neighbours + 1) // 2, clique - 1):
        perm, w = identity, w0
    else:
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        rcm = np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.int64)
        w1 = width(rcm)
        perm, w = (identity, w0) if w0 <= w1 else (rcm, w1)
    pos = np.empty_like(perm)
    pos[perm] = np.arange(perm.size)
    return Zel, perm, pos, w


def ref_element_map(Zel, pos, fixed, moved):
    counts = np.diff(Zel.indptr)
    first = Zel.data[np.minimum(Zel.indptr[:-1], Zel.nnz - 1)] if Zel.nnz else np.zeros(counts.size)
    single = (counts == 1) & (first == 1.0) & (fixed == 0.0) & ~moved
    simple = np.where(counts == 0, -1, -2)
    simple[single] = pos[Zel.indices[Zel.indptr[:-1][single]]]
    coupled = sp.csr_matrix(Zel.multiply((simple == -2)[:, None]))
    coupled.eliminate_zeros()
    return (
        simple.astype(np.int64),
        fixed.copy(),
        coupled.indptr.astype(np.int64),
        pos[coupled.indices].astype(np.int64),
        coupled.data.copy(),
        np.zeros_like(fixed),
    )


def ref_mass(M_free, perm, width):
    M = M_free.tocsr()[perm][:, perm].tocsr()
    Mc = M.tocoo()
    band = np.zeros((M.shape[0], width + 1))
    low = Mc.row >= Mc.col
    np.add.at(band, (Mc.col[low], Mc.row[low] - Mc.col[low]), Mc.data[low])
    return (M.indptr.astype(np.int64), M.indices.astype(np.int64), M.data.astype(float)), band


def ref_csr(A):
    return A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data.astype(float)


def same(a, b, where=""):
    """Equal in type, dtype, shape and bytes (tuples item by item)."""
    if isinstance(a, tuple) or isinstance(b, tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
        return
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype, a.shape, b.shape)
    assert a.tobytes() == b.tobytes(), where


def reference_arrays(problem):
    """The engine's arrays as the SciPy construction gives them."""
    index, G = ref_split_gather(problem.mesh.E)
    Zel, perm, pos, width = ref_band_layout(problem, index)
    dofs = layout.element_dofs(index).ravel()
    elim = problem.elimination
    fixed = elim.q_p[dofs]
    moved = np.isin(dofs, problem.drive.dofs)
    mass, band = ref_mass(problem.M_free, perm, width)
    Zt = elim.Z.T.tocsr()
    P = problem.drive.P.tocsr()
    emap_moved = np.nonzero(np.isin(dofs, problem.drive.dofs))[0]
    quad_rows = elim.Z.tocsr()[np.asarray(stepper.quadratic_arrays(problem, pos, 1).tdof)].tocsr()
    quad_rows.eliminate_zeros()
    return {
        "plan": (index, G, perm, pos, width),
        "Zel": (Zel.indptr.astype(np.int64), Zel.indices.astype(np.int64), Zel.data),
        "map": ref_element_map(Zel, pos, fixed, moved),
        "mass": (mass, band),
        "nets": ref_csr((problem.newton_map @ elim.Z).tocsr()[:, perm].tocsr()),
        "expansion_Z": ref_csr(elim.Z.tocsr()),
        "loads": tuple(Zt @ vec for vec, _ in problem.loads.applied),
        "pressure_P": ref_csr(sp.csr_matrix((0, elim.n_free))),
        "P_moved": P[problem.drive.dofs].toarray(),
        "P_emap": P[dofs[emap_moved]].toarray(),
        "quad_rows": (
            quad_rows.indptr.astype(np.int64),
            pos[quad_rows.indices].astype(np.int64),
            quad_rows.data.astype(float),
        ),
    }


@pytest.mark.parametrize(("name", "elements"), CASES)
def test_the_engine_arrays_equal_the_scipy_construction_bit_for_bit(name, elements):
    problem = problem_of(name, elements)
    ref = reference_arrays(problem)
    found = layout.plan(problem)
    assert not isinstance(found, str)
    lay = found.layout
    same(
        (found.nodes, found.G, lay.perm, lay.pos, np.int64(lay.width)),
        ref["plan"][:4] + (np.int64(ref["plan"][4]),),
        "plan",
    )
    same((lay.Zel.indptr, lay.Zel.indices, lay.Zel.data), ref["Zel"], "Zel")
    engine = make_engine(problem, "compiled", AlphaParameters.from_rho(0.8))
    same(tuple(engine.map), ref["map"], "map")
    same((tuple(engine.mass.M), engine.mass.band), ref["mass"], "mass")
    same(tuple(engine.nets), ref["nets"], "nets")
    same(tuple(engine.expansion.Z), ref["expansion_Z"], "expansion")
    same(tuple(vec for vec, _ in engine.loads[: len(problem.loads.applied)]), ref["loads"], "loads")
    if not problem.loads.pressures:
        same(tuple(engine.pressure.P), ref["pressure_P"], "pressure")
    same(engine._P_moved, ref["P_moved"], "P_moved")
    same(engine._P_emap, ref["P_emap"], "P_emap")
    same((engine.quad.tptr, engine.quad.tidx, engine.quad.tw), ref["quad_rows"], "quadratic rows")
    # the packed quadratic arrays (without rows: the cached empty ones)
    packed = kernels.pack_quadratic(stepper.quadratic_arrays(problem, engine.expansion.pos, engine.run_steps))
    same(engine.factors.state[2:].view(np.int64), packed, "packed quadratic")


@pytest.mark.parametrize(("name", "elements"), [("pendulum", 8), ("four_bar", None), ("slider_crank", None)])
def test_an_engine_on_the_scipy_arrays_takes_the_same_states(name, elements):
    """The states of the engine as built, and of one whose arrays are the reference's."""
    problem = problem_of(name, elements)
    ref = reference_arrays(problem)
    par = AlphaParameters.from_rho(0.8)
    built = make_engine(problem, "compiled", par)
    other = make_engine(problem, "compiled", par)
    kernels_csr = type(other.nets)
    other.map = type(other.map)(*ref["map"])
    other.mass = type(other.mass)(kernels_csr(*ref["mass"][0]), ref["mass"][1])
    other.nets = kernels_csr(*ref["nets"])
    other.expansion = other.expansion._replace(Z=kernels_csr(*ref["expansion_Z"]))
    other._fixed = plain(
        (
            other.alpha,
            other.model,
            other.moments,
            other.pressure,
            other.springs,
            other.map,
            other.mass,
            other.nets,
            other.factors,
            other.work,
        )
    )
    other._expansion = plain(other.expansion)
    a = [s.q for s in generalized_alpha(problem, 0.03, 1e-3, 0.8, engine=built)]
    b = [s.q for s in generalized_alpha(problem, 0.03, 1e-3, 0.8, engine=other)]
    assert len(a) == len(b) == 31
    same(tuple(a), tuple(b), "states")


def random_csr(rng, rows, cols, density, canonical):
    """A random CSR matrix with explicit zeros; not ``canonical``: repeated and unsorted columns."""
    A = sp.random(rows, cols, density=density, format="csr", random_state=rng, dtype=float)
    A.data[rng.random(A.nnz) < 0.2] = 0.0  # explicit zeros
    if canonical:
        assert A.has_canonical_format
        return A
    coo = A.tocoo()
    extra = rng.integers(0, coo.nnz, size=max(1, coo.nnz // 4))
    row = np.concatenate([coo.row, coo.row[extra]])
    col = np.concatenate([coo.col, coo.col[extra]])
    val = np.concatenate([coo.data, rng.standard_normal(extra.size)])
    order = rng.permutation(row.size)
    row, col, val = row[order], col[order], val[order]
    by_row = np.argsort(row, kind="stable")
    indptr = np.concatenate([[0], np.cumsum(np.bincount(row, minlength=rows))])
    B = sp.csr_matrix((val[by_row], col[by_row], indptr), shape=(rows, cols))
    assert not B.has_canonical_format
    return B


@pytest.mark.parametrize("canonical", [True, False])
def test_rows_of_is_scipy_row_indexing_without_zeros(rng, canonical):
    A = random_csr(rng, 40, 30, 0.15, canonical)
    rows = rng.integers(0, 40, size=70)
    got = layout.rows_of(A, rows)
    ref = A[rows].tocsr()
    ref.eliminate_zeros()
    same((got.indptr, got.indices, got.data), ref_csr(ref)[:2] + (ref.data,))
    assert got.canonical == A.has_canonical_format
    empty = layout.rows_of(A, np.zeros(0, dtype=np.int64))
    same(
        (empty.indptr, empty.indices, empty.data), (np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0))
    )


@pytest.mark.parametrize("canonical", [True, False])
def test_element_map_equals_the_scipy_construction(rng, canonical):
    Z = random_csr(rng, 48, 20, 0.08, canonical)
    Z.data[rng.random(Z.nnz) < 0.3] = 1.0  # rows that are a single coordinate with weight 1
    rows = np.arange(48)
    Zel = Z[rows].tocsr()
    Zel.eliminate_zeros()
    pos = rng.permutation(20)
    fixed = np.where(rng.random(48) < 0.2, rng.standard_normal(48), 0.0)
    moved = rng.random(48) < 0.1
    lay = layout.Layout(layout.rows_of(Z, rows), np.argsort(pos), pos, 5)
    same(tuple(stepper.element_map(lay, fixed, moved)), ref_element_map(Zel, pos, fixed, moved))


@pytest.mark.parametrize("fmt", ["csc", "csr"])
@pytest.mark.parametrize("permuted", [False, True])
def test_mass_band_equals_the_scipy_construction(rng, fmt, permuted):
    n, w = 30, 4
    B = sp.random(n, n, density=0.3, random_state=rng, format="coo")
    keep = np.abs(B.row - B.col) <= w
    S = sp.coo_matrix((B.data[keep], (B.row[keep], B.col[keep])), shape=(n, n))
    M = (S + S.T + sp.eye(n)).asformat(fmt)
    M.data[:5] = 0.0
    M.data[5] = -0.0  # a negative zero: 0 + (-0) is 0 in both
    perm = rng.permutation(n) if permuted else np.arange(n)
    width = n - 1 if permuted else w
    got_M, got_band = stepper.mass_band(M, perm, width, not permuted)
    ref_M, ref_band = ref_mass(M, perm, width)
    same((tuple(got_M), got_band), (ref_M, ref_band))


@pytest.mark.parametrize("canonical", [True, False])
def test_transposed_product_sums_as_the_transposed_matrix(rng, canonical):
    Z = random_csr(rng, 50, 20, 0.2, canonical)
    b = rng.standard_normal(50)
    same(stepper.transposed_product(Z)(b), Z.T.tocsr() @ b)


@pytest.mark.parametrize("fmt", ["csr", "csc", "coo"])
def test_entry_width_counts_nonzero_entries_only(rng, fmt):
    A = random_csr(rng, 30, 30, 0.1, True)
    dense = A.toarray()
    i, j = np.nonzero(dense)
    assert layout.entry_width(A.asformat(fmt)) == int(np.abs(i - j).max(initial=0))
    assert np.any(A.data == 0.0)  # stored zeros are not entries
    assert layout.entry_width(sp.csr_matrix((4, 4))) == 0
