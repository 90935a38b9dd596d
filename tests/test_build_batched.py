"""The batched build (every element at once) against the per-element code it replaced.

The reference mesh, the split of a chain, the element maps and the DOF maps are built
with numpy over all elements at once. Each must equal the per-element code bit for bit
(``tobytes``: signed zeros included), since the problem's arrays (``q0``, ``M``, the
element maps) feed the solver: the per-element functions below are the code the batched
one replaced, kept here as the reference, and the scalar ``evaluate``, ``unit_normal``,
``sub_segment``, ``element_map*`` of the package are their building blocks.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from bezbeam.io.scenario import read_scenario
from bezbeam.isogeo import bezier, transform
from bezbeam.isogeo.bezier import (
    allocate_elements,
    as_chain,
    chain_lengths,
    evaluate,
    evaluate_each,
    parameters_at_lengths,
    sub_segment,
    sub_segments,
    unit_normal,
    unit_normals,
)
from bezbeam.isogeo.reference import ReferenceMesh, mesh_chains, reference_mesh
from bezbeam.isogeo.transform import (
    _beam_of,
    element_map,
    element_map_inverse,
    element_map_inverse_scalar,
    element_map_scalar,
    element_maps,
    element_maps_inverse,
    element_maps_inverse_scalar,
    element_maps_scalar,
)
from bezbeam.isogeo.vec import cross2, dot2
from bezbeam.solver.assembly import Assembler
from bezbeam.solver.mesh import build_mesh

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
NAMES = ["pendulum", "pendulum_ancf", "arch", "frame_svg", "hook_dxf", "four_bar", "spinup", "slider_crank"]


def same(a: np.ndarray, b: np.ndarray) -> bool:
    """Bit for bit: shape, dtype and bytes (so ``-0.0 != 0.0``)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def same_sparse(a: sp.spmatrix, b: sp.spmatrix) -> bool:
    a, b = sp.csr_matrix(a), sp.csr_matrix(b)
    return a.shape == b.shape and all(
        same(x, y) for x, y in zip((a.data, a.indices, a.indptr), (b.data, b.indices, b.indptr))
    )


# --- the per-element code the batched one replaced (the reference) --------------------


def split_chain_loop(chain, elements=None, max_length=None):
    chain = np.asarray(chain, dtype=float)
    lengths = chain_lengths(chain)
    counts = allocate_elements(lengths, elements, max_length)
    pieces, owner = [], []
    for k, (seg, length, count) in enumerate(zip(chain, lengths, counts)):
        inner = parameters_at_lengths(seg, length * np.arange(1, count) / count, length)
        ts = [0.0, *inner.tolist(), 1.0]
        for t0, t1 in zip(ts[:-1], ts[1:]):
            pieces.append(sub_segment(seg, t0, t1))
            owner.append((k, t0, t1))
    return np.array(pieces), np.array(owner)


def reference_mesh_loop(pieces, continuity="C1"):
    pieces = np.asarray(pieces, dtype=float)
    n = len(pieces)
    arc = chain_lengths(pieces)
    n_start = np.array([unit_normal(p, 0.0) for p in pieces])
    n_end = np.array([unit_normal(p, 1.0) for p in pieces])
    jump = np.abs(np.arctan2(cross2(n_end[:-1], n_start[1:]), dot2(n_end[:-1], n_start[1:])))
    assert continuity == "C0" or not np.any(jump > 1e-6)
    if continuity == "C1":
        lengths = np.ones(n)
        for e in range(n - 1):
            out_speed = np.linalg.norm(evaluate(pieces[e], 1.0, 1))
            in_speed = np.linalg.norm(evaluate(pieces[e + 1], 0.0, 1))
            ratio = in_speed / out_speed if out_speed > 0 and in_speed > 0 else arc[e + 1] / arc[e]
            lengths[e + 1] = lengths[e] * ratio
        lengths *= arc.sum() / lengths.sum()
    else:
        lengths = arc.copy()
    directors = np.empty((n + 1, 2))
    directors[0], directors[n] = n_start[0], n_end[-1]
    for k in range(1, n):
        v = n_end[k - 1] + n_start[k]
        directors[k] = v / np.linalg.norm(v)
    nets = np.empty((n, 6, 2))
    nets[:, 1:4] = pieces[:, 0:3]
    nets[:, 5] = pieces[:, 3]
    nets[:, 0] = pieces[:, 0] + lengths[:, None] * directors[:-1]
    nets[:, 4] = pieces[:, 3] + lengths[:, None] * directors[1:]
    if continuity == "C1":
        e = np.einsum("eij,ejc->eic", np.stack([element_map_inverse_scalar(li) for li in lengths]), nets)
        nodes = np.concatenate([e[:1, :3], 0.5 * (e[1:, :3] + e[:-1, 3:]), e[-1:, 3:]])
        T = np.stack([element_map_scalar(li) for li in lengths])
        nets = np.einsum("eij,ejc->eic", T, np.concatenate([nodes[:-1], nodes[1:]], axis=1))
        pieces = nets[:, [1, 2, 3, 5]]
    return ReferenceMesh(nets=nets, lengths=lengths, continuity=continuity, pieces=pieces)


def bezier_gather_loop(l, continuity, beams=()):
    n = len(l)
    beam = _beam_of(n, beams)
    last = np.r_[beam[1:] != beam[:-1], True]
    rows, cols, vals = [], [], []

    def put(element, point, column, value=1.0):
        rows.append(6 * element + point)
        cols.append(column)
        vals.append(value)

    for e in range(n):
        if continuity == "C1":
            k = 3 * (e + beam[e])
            put(e, 1, k)
            put(e, 2, k + 1)
            put(e, 0, k + 2)
            put(e, 5, k + 3)
            if not last[e]:
                ratio = l[e] / l[e + 1]
                put(e, 3, k + 3, 1.0 + ratio)
                put(e, 3, k + 4, -ratio)
                put(e, 4, k + 3, 1.0 - ratio)
                put(e, 4, k + 5, ratio)
            else:
                put(e, 3, k + 4)
                put(e, 4, k + 5)
        else:
            k = 4 * e + 2 * beam[e]
            put(e, 1, k)
            put(e, 0, k + 1)
            put(e, 2, k + 2)
            put(e, 3, k + 3)
            put(e, 5, k + 4)
            if not last[e]:
                ratio = l[e] / l[e + 1]
                put(e, 4, k + 4, 1.0 - ratio)
                put(e, 4, k + 5, ratio)
            else:
                put(e, 4, k + 5)
    n_points = 3 * (n + beam[-1] + 1) if continuity == "C1" else 4 * n + 2 * (beam[-1] + 1)
    scalar = sp.csr_matrix((vals, (rows, cols)), shape=(6 * n, n_points))
    return transform._scalar_to_vector(scalar)


def bezier_pick_loop(l, continuity, beams=()):
    n = len(l)
    beam = _beam_of(n, beams)
    last = np.r_[beam[1:] != beam[:-1], True]
    rows, cols = [], []
    for e in range(n):
        if continuity == "C1":
            k = 3 * (e + beam[e])
            rows += [k, k + 1, k + 2]
            cols += [6 * e + 1, 6 * e + 2, 6 * e + 0]
            if last[e]:
                rows += [k + 3, k + 4, k + 5]
                cols += [6 * e + 5, 6 * e + 3, 6 * e + 4]
        else:
            k = 4 * e + 2 * beam[e]
            rows += [k, k + 1, k + 2, k + 3]
            cols += [6 * e + 1, 6 * e + 0, 6 * e + 2, 6 * e + 3]
            if last[e]:
                rows += [k + 4, k + 5]
                cols += [6 * e + 5, 6 * e + 4]
    n_points = 3 * (n + beam[-1] + 1) if continuity == "C1" else 4 * n + 2 * (beam[-1] + 1)
    scalar = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_points, 6 * n))
    return transform._scalar_to_vector(scalar)


# --- geometries -----------------------------------------------------------------------


def _corner_chain() -> np.ndarray:
    """A C0 chain with two corners (an L and a kink), segments of unequal speeds."""
    pts = [[0, 0], [0.3, 0.01], [0.7, -0.02], [1.0, 0], [1.0, 0.2], [1.05, 0.6], [1.0, 1.0]]
    pts += [[0.6, 1.3], [0.2, 1.1], [-0.1, 1.4]]
    return as_chain(np.array(pts, dtype=float))


def _random_chain(rng: np.random.Generator, n: int) -> np.ndarray:
    """A smooth (G1, unequal handle lengths) chain far from the origin."""
    start = rng.normal(size=2) * 100.0
    pts = [start]
    direction = rng.normal(size=2)
    for _ in range(n):
        a = pts[-1]
        d1 = direction * rng.uniform(0.2, 2.0)
        end = a + rng.normal(size=2) * 3.0
        direction = rng.normal(size=2)
        pts += [a + d1, end - direction * rng.uniform(0.2, 2.0), end]
    return as_chain(np.array(pts))


def sample_chains(name: str) -> tuple[list[np.ndarray], str]:
    scenario = read_scenario(SAMPLES / f"{name}.toml")
    return [as_chain(c) for c in scenario.curves], scenario.continuity


GEOMETRIES = [*(("sample", name) for name in NAMES), ("corners", "C0"), ("random", "C1")]


def geometry(kind: str, name: str) -> tuple[list[np.ndarray], str]:
    if kind == "sample":
        return sample_chains(name)
    if kind == "corners":
        return [_corner_chain()], "C0"
    rng = np.random.default_rng(7)
    return [_random_chain(rng, 5), _random_chain(rng, 3)], "C1"


@pytest.mark.parametrize(("kind", "name"), GEOMETRIES)
@pytest.mark.parametrize("elements", [None, 37, 256])
def test_split_and_reference_equal_the_per_element_code(kind: str, name: str, elements: int | None) -> None:
    chains, continuity = geometry(kind, name)
    count = elements if elements is not None else 8 * len(chains)
    counts = bezier.allocate_elements(
        np.concatenate([chain_lengths(c) for c in chains]), max(count, sum(len(c) for c in chains))
    )
    start = 0
    refs = []
    for chain in chains:
        n = int(counts[start : start + len(chain)].sum())
        start += len(chain)
        pieces, owner = bezier.split_chain(chain, elements=n)
        old_pieces, old_owner = split_chain_loop(chain, elements=n)
        assert same(pieces, old_pieces) and same(owner, old_owner)
        for c in ("C0", "C1") if continuity == "C1" else ("C0",):
            new, old = reference_mesh(pieces, continuity=c), reference_mesh_loop(pieces, continuity=c)
            for field in ("nets", "lengths", "pieces"):
                assert same(getattr(new, field), getattr(old, field)), (name, c, field)
            refs.append((c, new))
    # the DOF maps of the whole mesh, every beam, both continuities (C0 on a smooth curve too)
    for c in ("C0", "C1") if continuity == "C1" else ("C0",):
        reference = mesh_chains(chains, elements=max(count, sum(len(x) for x in chains)), continuity=c)
        check_maps(reference)
    # split by a largest element length
    longest = max(float(chain_lengths(x).sum()) for x in chains)
    for chain in chains:
        pieces, owner = bezier.split_chain(chain, max_length=longest / 19.0)
        old_pieces, old_owner = split_chain_loop(chain, max_length=longest / 19.0)
        assert same(pieces, old_pieces) and same(owner, old_owner)


def check_maps(reference: ReferenceMesh) -> None:
    """The Bézier DOF maps, the ANCF element maps and the meshes' q0, e0 and nets map as
    the per-element code builds them."""
    continuity = reference.continuity
    beams = reference.beam_elements
    l = reference.lengths
    assert same_sparse(
        transform.bezier_gather(l, continuity, beams), bezier_gather_loop(l, continuity, beams)
    )
    assert same_sparse(transform.bezier_pick(l, continuity, beams), bezier_pick_loop(l, continuity, beams))
    for element in ("bezier", "ancf") if continuity == "C1" else ("bezier",):
        mesh = build_mesh(reference, element)
        if element == "ancf":
            tinv = np.stack([element_map_inverse(li) for li in l])
            e0 = np.einsum("eij,ej->ei", tinv, reference.nets.reshape(-1, 12)).reshape(-1, 6, 2)
            assert same(mesh.e0, e0)
            blocks, start = [], 0
            for n in beams:
                t = transform.block_diagonal(np.stack([element_map(x) for x in l[start : start + n]]))
                blocks.append((t @ transform.ancf_gather(n)).tocsr())
                start += n
            assert same_sparse(mesh.nets_map, sp.block_diag(blocks, format="csr"))
        else:
            q0 = bezier_pick_loop(l, continuity, beams) @ reference.nets.reshape(-1)
            assert same(mesh.q0, q0)


def test_batched_evaluation_equals_the_scalar_one() -> None:
    """``evaluate_each`` / ``unit_normals`` / ``sub_segments`` row by row = the scalar
    functions, on random segments of many scales, at the ends and inside."""
    rng = np.random.default_rng(3)
    segs = rng.normal(size=(3000, 4, 2)) * rng.uniform(1e-3, 1e3, size=(3000, 1, 1))
    segs += rng.normal(size=(3000, 1, 2)) * 1e2
    for t in (0.0, 1.0, 0.25, 0.7310585786300049):
        for d in (0, 1, 2, 3):
            assert same(evaluate_each(segs, t, d), np.array([evaluate(s, t, d) for s in segs]))
        if t in (0.0, 1.0):
            assert same(unit_normals(segs, t), np.array([unit_normal(s, t) for s in segs]))
    # a degenerate handle (Q1 = Q0): the fallback of the scalar function, row by row
    segs[5, 1] = segs[5, 0]
    segs[9, 2] = segs[9, 3]
    for t in (0.0, 1.0):
        assert same(unit_normals(segs, t), np.array([unit_normal(s, t) for s in segs]))
    ts = np.sort(rng.uniform(size=40))
    ts = np.r_[0.0, ts, 1.0]
    seg = segs[11]
    new = sub_segments(seg, ts[:-1], ts[1:])
    assert same(new, np.array([sub_segment(seg, a, b) for a, b in zip(ts[:-1].tolist(), ts[1:].tolist())]))


def test_stacked_element_maps_equal_the_scalar_ones() -> None:
    l = np.r_[np.random.default_rng(5).uniform(1e-4, 1e3, size=500), 1.0, 3.0, 0.1]
    assert same(element_maps_scalar(l), np.stack([element_map_scalar(x) for x in l]))
    assert same(element_maps_inverse_scalar(l), np.stack([element_map_inverse_scalar(x) for x in l]))
    assert same(element_maps(l), np.stack([element_map(x) for x in l]))
    assert same(element_maps_inverse(l), np.stack([element_map_inverse(x) for x in l]))


def test_row_norms_equal_numpy_norm_of_each_row() -> None:
    from bezbeam.isogeo.reference import _norms

    v = np.random.default_rng(2).normal(size=(5000, 2)) * 10.0 ** np.random.default_rng(4).uniform(
        -8, 8, (5000, 1)
    )
    assert same(_norms(v), np.array([np.linalg.norm(x) for x in v]))
    assert same(_norms(v), np.array([math.sqrt(float(x @ x)) for x in v]))


class AssemblerLoop:
    """The assembler's pattern and map as built before (one key per product, np.unique)."""

    def __init__(self, E: sp.spmatrix) -> None:
        E = sp.csr_matrix(E)
        E.sum_duplicates()
        n, ndof = E.shape[0] // 12, E.shape[1]
        counts = np.diff(E.indptr)
        m = int(counts.max())
        idx = np.full((E.shape[0], m), 0, dtype=np.int64)
        val = np.zeros((E.shape[0], m))
        for j in range(m):
            has = counts > j
            idx[has, j] = E.indices[E.indptr[:-1][has] + j]
            val[has, j] = E.data[E.indptr[:-1][has] + j]
        rows = (12 * np.arange(n)[:, None, None] + np.arange(12)[None, :, None]) + 0 * np.arange(12)
        cols = (12 * np.arange(n)[:, None, None] + np.arange(12)[None, None, :]) + 0 * rows
        rows, cols = rows.ravel(), cols.ravel()
        I = np.broadcast_to(idx[rows][:, :, None], (rows.size, m, m))
        J = np.broadcast_to(idx[cols][:, None, :], (rows.size, m, m))
        W = val[rows][:, :, None] * val[cols][:, None, :]
        K = np.broadcast_to(np.arange(rows.size)[:, None, None], (rows.size, m, m))
        keep = W != 0
        unique, inverse = np.unique(I[keep] * ndof + J[keep], return_inverse=True)
        self._indices = (unique % ndof).astype(np.int32)
        row_of = unique // ndof
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(row_of, minlength=ndof))]).astype(np.int32)
        self._map = sp.csr_matrix((W[keep], (inverse, K[keep])), shape=(unique.size, rows.size))


@pytest.mark.parametrize(("kind", "name"), GEOMETRIES)
def test_assembler_equals_the_per_product_code(kind: str, name: str) -> None:
    """The assembler's pattern and block map, and so the mass matrix assembled through
    it, bit for bit as before, for both elements, one beam and several."""
    from bezbeam.solver.mass import mass_blocks
    from bezbeam.solver.section import Material, Section

    chains, continuity = geometry(kind, name)
    section = Section.rectangle(0.01, 0.02, Material(2e11, 0.3, 7800.0))
    count = max(40, sum(len(c) for c in chains))
    cases = [("C1", "bezier"), ("C1", "ancf"), ("C0", "bezier")] if continuity == "C1" else [("C0", "bezier")]
    for c, element in cases:
        mesh = build_mesh(mesh_chains(chains, elements=count, continuity=c), element)
        new, old = Assembler(mesh.E), AssemblerLoop(mesh.E)
        assert same(new._indices, old._indices) and same(new._indptr, old._indptr)
        assert same_sparse(new._map, old._map)
        blocks = mass_blocks(mesh, section)
        assert same(new._map @ blocks.reshape(-1), old._map @ blocks.reshape(-1))
    # a map with an entry of weight zero and rows of one nonzero only
    E = sp.random(48, 30, density=0.1, random_state=np.random.default_rng(1), format="csr")
    E.data[::7] = 0.0
    new, old = Assembler(E), AssemblerLoop(E)
    assert same(new._indices, old._indices) and same(new._indptr, old._indptr)
    assert same_sparse(new._map, old._map)
