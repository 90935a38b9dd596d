import numpy as np
import pytest
import scipy.sparse as sp

from bezbeam.isogeo import (
    GeometryError,
    ancf_to_nets,
    arc_length,
    bezier_dofs,
    bezier_gather,
    bezier_pick,
    element_map,
    element_map_inverse,
    nets_to_ancf,
    reference_mesh,
    split_chain,
)
from bezbeam.isogeo.vec import cross2


def test_element_map_inverse(rng):
    for l in rng.uniform(0.01, 10, 5):
        assert np.abs(element_map(l) @ element_map_inverse(l) - np.eye(12)).max() < 1e-14


def test_element_round_trip(rng):
    for l in rng.uniform(0.05, 5.0, 10):
        e = rng.normal(size=12)
        back = element_map_inverse(l) @ (element_map(l) @ e)
        assert np.abs(back - e).max() / np.abs(e).max() < 1e-13


@pytest.mark.parametrize("n", [1, 2, 9])
def test_mesh_round_trip_c1(rng, lengths_factory, n):
    l = lengths_factory(rng, n) if n > 1 else np.array([0.7])
    q = rng.normal(size=6 * (n + 1))
    nets = ancf_to_nets(l) @ q
    back = nets_to_ancf(nets.reshape(n, 6, 2), l)
    assert np.abs(back - q).max() / np.abs(q).max() < 1e-13
    # Bézier independent DOFs: pick then gather reproduces the nets.
    p = bezier_pick(l, "C1") @ nets
    assert p.size == bezier_dofs(n, "C1")
    assert np.abs(bezier_gather(l, "C1") @ p - nets).max() / np.abs(nets).max() < 1e-13


def test_c1_gather_spans_ancf_space(rng, lengths_factory):
    l = lengths_factory(rng, 6)
    p = rng.normal(size=bezier_dofs(6, "C1"))
    nets = (bezier_gather(l, "C1") @ p).reshape(6, 6, 2)
    q = nets_to_ancf(nets, l)  # raises if not C1
    assert np.abs(ancf_to_nets(l) @ q - nets.ravel()).max() < 1e-12


def test_c0_round_trip_and_kink(rng, lengths_factory):
    l = lengths_factory(rng, 5)
    p = rng.normal(size=bezier_dofs(5, "C0"))
    nets = bezier_gather(l, "C0") @ p
    assert np.abs(bezier_pick(l, "C0") @ nets - p).max() < 1e-14
    # Random free handles make a kinked net: not representable in ANCF.
    with pytest.raises(GeometryError, match="not C1"):
        nets_to_ancf(nets.reshape(5, 6, 2), l)
    # ... but position and director are shared (the body stays closed).
    n = nets.reshape(5, 6, 2)
    assert np.abs(n[1:, 1] - n[:-1, 5]).max() < 1e-14
    ry_left = (n[:-1, 4] - n[:-1, 5]) / l[:-1, None]
    ry_right = (n[1:, 0] - n[1:, 1]) / l[1:, None]
    assert np.abs(ry_left - ry_right).max() < 1e-13


def test_maps_are_sparse():
    l = np.ones(50)
    for m in (ancf_to_nets(l), bezier_gather(l, "C1"), bezier_gather(l, "C0")):
        assert sp.issparse(m) and m.nnz < 4 * m.shape[0]


@pytest.mark.parametrize("bad", [[1.0, 0.0], [1.0, -2.0], [np.nan], []])
def test_bad_lengths(bad):
    with pytest.raises(GeometryError):
        ancf_to_nets(np.array(bad))


def test_curved_reference_directors_are_unit_normals(quarter_circle):
    pieces, _ = split_chain(quarter_circle(2.0, 2), elements=5)
    ref = reference_mesh(pieces, "C1")
    nets, l = ref.nets, ref.lengths
    ry0 = (nets[:, 0] - nets[:, 1]) / l[:, None]
    tangent = nets[:, 2] - nets[:, 1]
    assert np.allclose(np.linalg.norm(ry0, axis=1), 1.0, atol=1e-12)
    assert np.allclose(cross2(tangent, ry0) / np.linalg.norm(tangent, axis=1), 1.0, atol=1e-9)
    # The chain is reproduced exactly (the net's axis is the de Casteljau pieces).
    assert np.abs(nets[:, [1, 2, 3, 5]] - pieces).max() < 1e-12
    assert l.sum() == pytest.approx(sum(arc_length(p) for p in pieces), rel=1e-12)
    ref.ancf()  # C1: converts without complaint


def test_corner_needs_c0():
    pieces = np.array([[[0, 0], [1, 0], [2, 0], [3, 0]], [[3, 0], [3, 1], [3, 2], [3, 3]]], float)
    with pytest.raises(GeometryError, match="corner"):
        reference_mesh(pieces, "C1")
    ref = reference_mesh(pieces, "C0")
    assert ref.lengths == pytest.approx([3.0, 3.0])
