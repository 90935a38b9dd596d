"""Exact maps between ANCF nodal coordinates and Bézier control nets.

Conventions (used everywhere in bezbeam):

* An element DOF vector has 6 points of 2 coordinates, point-major: index
  ``2*i + c`` is coordinate ``c`` of point ``i``. ANCF order is
  ``[rA, rxA, ryA, rB, rxB, ryB]``; Bézier order is ``[P0, P1, P2, P3, P4, P5]``.
* An ANCF mesh vector has per node ``[r, r_x, r_y]`` (6 values); node ``k`` starts at ``6k``.
* Bézier global DOFs (independent control points after the continuity conditions):

  - ``C1``: per node ``[position, handle, director]`` where, for node ``k < n``,
    handle and director are ``P2`` and ``P0`` of element ``k`` and, for the last
    node, ``P3`` and ``P4`` of the last element. Same count as ANCF.
  - ``C0``: per node ``[position, director]``, and after node ``k`` the free tangent
    handles ``[P2, P3]`` of element ``k`` (interleaved, so the matrices stay banded).
    Position and director are shared, so the beam body stays closed at a kink.

All maps are scipy.sparse matrices acting on flat vectors; ``kron(., I2)`` applies a
scalar map to both coordinates.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import GeometryError
from ..vocabulary import CONTINUITIES


def element_map_scalar(length: float) -> np.ndarray:
    """Scalar ``6 x 6`` map with ``P = T e`` per coordinate (ANCF -> Bézier)."""
    l = float(length)
    return np.array(
        [
            [1, 0, l, 0, 0, 0],  # P0 = rA + l ryA
            [1, 0, 0, 0, 0, 0],  # P1 = rA
            [1, l / 3, 0, 0, 0, 0],  # P2 = rA + l/3 rxA
            [0, 0, 0, 1, -l / 3, 0],  # P3 = rB - l/3 rxB
            [0, 0, 0, 1, 0, l],  # P4 = rB + l ryB
            [0, 0, 0, 1, 0, 0],  # P5 = rB
        ],
        dtype=float,
    )


def element_map_inverse_scalar(length: float) -> np.ndarray:
    """Scalar ``6 x 6`` inverse map, ``e = T^-1 P`` per coordinate (Bézier -> ANCF)."""
    l = float(length)
    return np.array(
        [
            [0, 1, 0, 0, 0, 0],  # rA = P1
            [0, -3 / l, 3 / l, 0, 0, 0],  # rxA = 3 (P2 - P1) / l
            [1 / l, -1 / l, 0, 0, 0, 0],  # ryA = (P0 - P1) / l
            [0, 0, 0, 0, 0, 1],  # rB = P5
            [0, 0, 0, -3 / l, 0, 3 / l],  # rxB = 3 (P5 - P3) / l
            [0, 0, 0, 0, 1 / l, -1 / l],  # ryB = (P4 - P5) / l
        ],
        dtype=float,
    )


def element_maps_scalar(lengths: np.ndarray) -> np.ndarray:
    """:func:`element_map_scalar` of every length at once, ``(n, 6, 6)``: the same entries
    bit for bit (the same divisions, elementwise)."""
    l = np.asarray(lengths, dtype=float).reshape(-1)
    T = np.zeros((len(l), 6, 6))
    T[:, [0, 1, 2], 0] = 1.0
    T[:, 0, 2] = l
    T[:, 2, 1] = l / 3
    T[:, [3, 4, 5], 3] = 1.0
    T[:, 3, 4] = -l / 3
    T[:, 4, 5] = l
    return T


def element_maps_inverse_scalar(lengths: np.ndarray) -> np.ndarray:
    """:func:`element_map_inverse_scalar` of every length at once, ``(n, 6, 6)``: the same
    entries bit for bit."""
    l = np.asarray(lengths, dtype=float).reshape(-1)
    T = np.zeros((len(l), 6, 6))
    T[:, 0, 1] = 1.0
    T[:, 1, 1], T[:, 1, 2] = -3 / l, 3 / l
    T[:, 2, 0], T[:, 2, 1] = 1 / l, -1 / l
    T[:, 3, 5] = 1.0
    T[:, 4, 3], T[:, 4, 5] = -3 / l, 3 / l
    T[:, 5, 4], T[:, 5, 5] = 1 / l, -1 / l
    return T


def _kron_i2(maps: np.ndarray) -> np.ndarray:
    """``np.kron(m, I2)`` of every ``(6, 6)`` map of ``maps`` ``(n, 6, 6)``: ``(n, 12, 12)``,
    the same products as ``np.kron`` (signed zeros included)."""
    n = len(maps)
    return (maps[:, :, None, :, None] * np.eye(2)[None, None, :, None, :]).reshape(n, 12, 12)


def element_maps(lengths: np.ndarray) -> np.ndarray:
    """:func:`element_map` of every length, ``(n, 12, 12)`` (bit for bit)."""
    return _kron_i2(element_maps_scalar(lengths))


def element_maps_inverse(lengths: np.ndarray) -> np.ndarray:
    """:func:`element_map_inverse` of every length, ``(n, 12, 12)`` (bit for bit)."""
    return _kron_i2(element_maps_inverse_scalar(lengths))


def element_map(length: float) -> np.ndarray:
    """``12 x 12`` element map ``T_e(l)``: Bézier net ``p = T_e e`` from ANCF element vector ``e``."""
    return np.kron(element_map_scalar(length), np.eye(2))


def element_map_inverse(length: float) -> np.ndarray:
    """``12 x 12`` inverse ``T_e(l)^-1``."""
    return np.kron(element_map_inverse_scalar(length), np.eye(2))


def check_lengths(lengths: np.ndarray) -> np.ndarray:
    """Element lengths as a float array; raise on empty, non-finite or non-positive ones."""
    l = np.asarray(lengths, dtype=float).reshape(-1)
    if l.size == 0:
        raise GeometryError("no elements")
    bad = np.where(~(np.isfinite(l) & (l > 0)))[0]
    if bad.size:
        raise GeometryError(f"element {bad[0]}: length must be a positive number, got {l[bad[0]]}")
    return l


def _scalar_to_vector(m: sp.spmatrix) -> sp.csr_matrix:
    """``kron(m, I2)``: every entry acts on x and y alike (built directly: ``sp.kron`` is
    slow for the many small maps of a drawing's beams)."""
    c = sp.coo_matrix(m)
    rows = np.concatenate([2 * c.row, 2 * c.row + 1])
    cols = np.concatenate([2 * c.col, 2 * c.col + 1])
    vals = np.concatenate([c.data, c.data])
    return sp.csr_matrix((vals, (rows, cols)), shape=(2 * m.shape[0], 2 * m.shape[1]))


def block_diagonal(blocks: np.ndarray) -> sp.csr_matrix:
    """Block-diagonal sparse matrix from ``(n, a, b)`` blocks."""
    blocks = np.asarray(blocks, dtype=float)
    n, a, b = blocks.shape
    rows = (np.arange(n)[:, None, None] * a + np.arange(a)[None, :, None]) + 0 * np.arange(b)
    cols = (np.arange(n)[:, None, None] * b + np.arange(b)[None, None, :]) + 0 * rows
    return sp.csr_matrix((blocks.ravel(), (rows.ravel(), cols.ravel())), shape=(n * a, n * b))


def ancf_dofs(n_elements: int) -> int:
    """Number of ANCF mesh coordinates of ``n_elements`` elements in a row."""
    return 6 * (n_elements + 1)


def bezier_dofs(n_elements: int, continuity: str = "C1") -> int:
    """Number of independent Bézier coordinates of a chain of ``n_elements``."""
    if continuity == "C1":
        return 6 * (n_elements + 1)
    if continuity == "C0":
        return 4 * (n_elements + 1) + 4 * n_elements
    raise GeometryError(f"unknown continuity {continuity!r}; use one of {CONTINUITIES}")


def _beam_of(n_elements: int, beams: tuple[int, ...]) -> np.ndarray:
    """Beam index of every element (one beam when ``beams`` is empty)."""
    counts = np.asarray(beams or (n_elements,), dtype=int)
    if counts.sum() != n_elements or np.any(counts < 1):
        raise GeometryError(f"beams {tuple(beams)} do not split {n_elements} elements")
    return np.repeat(np.arange(len(counts)), counts)


def ancf_gather(n_elements: int, beams: tuple[int, ...] = ()) -> sp.csr_matrix:
    """Boolean map from the ANCF mesh vector to the stacked element vectors ``(12n, 6(n+1))``;
    with ``beams`` (elements per beam) each beam has its own end nodes."""
    beam = _beam_of(n_elements, beams)
    rows = np.arange(12 * n_elements)
    e, local = np.divmod(rows, 12)
    cols = 6 * (e + beam[e]) + local
    n_cols = 6 * (n_elements + beam[-1] + 1)
    return sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(12 * n_elements, n_cols))


def ancf_to_nets(lengths: np.ndarray) -> sp.csr_matrix:
    """Map from the ANCF mesh vector to the stacked element Bézier nets ``(12n, 6(n+1))``."""
    l = check_lengths(lengths)
    t = block_diagonal(element_maps(l))
    return (t @ ancf_gather(len(l))).tocsr()


def _slots(
    n: int, drop: np.ndarray, points: list[int], columns: list[int], dropped: list[int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Element ``e``'s entries ``(6 e + points[j], columns[j])`` in slot order, the slots
    ``dropped`` left out of the elements where ``drop`` holds: the rows, the column
    offsets and the mask of the entries kept, each ``(n, len(points))``; read through the
    mask (row by row) they come in the order of a loop over the elements."""
    e = np.arange(n)[:, None]
    keep = np.ones((n, len(points)), dtype=bool)
    keep[np.ix_(drop, np.asarray(dropped))] = False
    return 6 * e + np.asarray(points), np.broadcast_to(np.asarray(columns), keep.shape), keep


def bezier_gather(lengths: np.ndarray, continuity: str = "C1", beams: tuple[int, ...] = ()) -> sp.csr_matrix:
    """Map from independent Bézier DOFs to the stacked element nets ``(12n, ndof)``.

    C1 applies ``P3 = P5 - (l/l+)(P2+ - P1+)`` and ``P4 = P5 + (l/l+)(P0+ - P1+)``
    between neighbours; C0 shares only position and director. With ``beams`` (elements
    per beam) the beams are independent, their DOFs numbered beam by beam.
    """
    l = check_lengths(lengths)
    n = len(l)
    beam = _beam_of(n, beams)
    last = np.r_[beam[1:] != beam[:-1], True]  # the last element of its beam
    ratio = np.zeros(n)
    inner = np.nonzero(~last)[0]
    ratio[inner] = l[inner] / l[inner + 1]
    r, one = ratio[:, None], np.ones((n, 1))
    if continuity == "C1":
        k = 3 * (np.arange(n) + beam)[:, None]  # this element's first node: [position, handle, director]
        # P1, P2, P0, P5 of the node's DOFs; P3 and P4 from the next element's (or the last node's)
        rows, cols, keep = _slots(n, last, [1, 2, 0, 5, 3, 3, 4, 4], [0, 1, 2, 3, 3, 4, 3, 5], [5, 7])
        cols = k + np.where(last[:, None], [0, 1, 2, 3, 4, 0, 5, 0], cols)
        vals = np.where(
            last[:, None], 1.0, np.concatenate([one, one, one, one, 1.0 + r, -r, 1.0 - r, r], axis=1)
        )
        n_points = 3 * (n + beam[-1] + 1)
    elif continuity == "C0":
        # Node k: position 4k, director 4k+1; element k: P2 at 4k+2, P3 at 4k+3.
        k = (4 * np.arange(n) + 2 * beam)[:, None]
        rows, cols, keep = _slots(n, last, [1, 0, 2, 3, 5, 4, 4], [0, 1, 2, 3, 4, 4, 5], [6])
        cols = k + np.where(last[:, None], [0, 1, 2, 3, 4, 5, 0], cols)
        vals = np.where(last[:, None], 1.0, np.concatenate([one, one, one, one, one, 1.0 - r, r], axis=1))
        n_points = 4 * n + 2 * (beam[-1] + 1)
    else:
        raise GeometryError(f"unknown continuity {continuity!r}; use one of {CONTINUITIES}")
    scalar = sp.csr_matrix((vals[keep], (rows[keep], cols[keep])), shape=(6 * n, n_points))
    return _scalar_to_vector(scalar)


def bezier_pick(lengths: np.ndarray, continuity: str = "C1", beams: tuple[int, ...] = ()) -> sp.csr_matrix:
    """Left inverse of :func:`bezier_gather` (same ``beams``): reads the independent DOFs
    off stacked nets."""
    l = check_lengths(lengths)
    n = len(l)
    beam = _beam_of(n, beams)
    last = np.r_[beam[1:] != beam[:-1], True]
    # (the slots' rows are the nets' entries, their columns the DOFs: transposed below)
    if continuity == "C1":
        k = 3 * (np.arange(n) + beam)[:, None]
        nets, dofs, keep = _slots(n, ~last, [1, 2, 0, 5, 3, 4], [0, 1, 2, 3, 4, 5], [3, 4, 5])
        n_points = 3 * (n + beam[-1] + 1)
    elif continuity == "C0":
        k = (4 * np.arange(n) + 2 * beam)[:, None]
        nets, dofs, keep = _slots(n, ~last, [1, 0, 2, 3, 5, 4], [0, 1, 2, 3, 4, 5], [4, 5])
        n_points = 4 * n + 2 * (beam[-1] + 1)
    else:
        raise GeometryError(f"unknown continuity {continuity!r}; use one of {CONTINUITIES}")
    rows, cols = (k + dofs)[keep], nets[keep]
    scalar = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_points, 6 * n))
    return _scalar_to_vector(scalar)


def nets_to_ancf(nets: np.ndarray, lengths: np.ndarray, atol: float = 1e-9) -> np.ndarray:
    """ANCF mesh vector from stacked element nets ``(n, 6, 2)`` that form a C1 mesh.

    Raises
    ------
    GeometryError
        If neighbouring elements disagree at a node by more than ``atol`` times the
        size of the net (the net is not C1, or its lengths are wrong).
    """
    l = check_lengths(lengths)
    nets = np.asarray(nets, dtype=float)
    if nets.shape != (len(l), 6, 2):
        raise GeometryError(f"expected {len(l)} nets of 6 points, got shape {nets.shape}")
    e = np.einsum("eij,ejc->eic", element_maps_inverse_scalar(l), nets)
    scale = max(float(np.abs(nets).max()), 1.0)
    jump = np.abs(e[1:, :3] - e[:-1, 3:]).max(axis=(1, 2)) if len(l) > 1 else np.zeros(0)
    for k in np.where(jump > atol * scale)[0]:
        what = ["position", "tangent r_x", "director r_y"][
            int(np.argmax(np.abs(e[k + 1, :3] - e[k, 3:]).max(axis=1)))
        ]
        raise GeometryError(
            f"node {k + 1}: elements {k} and {k + 1} disagree in {what} by {jump[k]:.3g}"
            " (the net is not C1 for these lengths)"
        )
    nodes = np.concatenate([e[:, :3], e[-1:, 3:]], axis=0)
    return nodes.reshape(-1)
