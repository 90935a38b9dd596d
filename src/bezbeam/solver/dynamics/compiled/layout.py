"""Whether the compiled engine covers a problem, and what it computes once for it.

:func:`plan` checks the problem (the elastic model, the element map, the loads, the
band) and returns the element vectors and the banded numbering of the free
coordinates, or why the engine cannot run the problem. NumPy and SciPy only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp

from ....isogeo import sets
from ...elastic import StructuralModel
from ...mesh import BeamMesh
from ...problem import Problem

MAX_BANDWIDTH = 96  # beyond it the banded factorisation loses to a sparse LU


class Rows(NamedTuple):
    """The arrays of a CSR matrix (``indptr``, ``indices``, ``data``); ``canonical``:
    every row's columns strictly increasing."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    canonical: bool


class Layout(NamedTuple):
    """The free coordinates in the banded numbering."""

    Zel: Rows  # element DOF -> free coordinate (12 n x n_free), without explicit zeros
    perm: np.ndarray  # banded numbering -> free coordinate
    pos: np.ndarray  # free coordinate -> banded numbering
    width: int  # half-bandwidth of M + c K in the banded numbering


class Plan(NamedTuple):
    """What the compiled engine computes once per problem before it builds its arrays."""

    nodes: np.ndarray  # node-vector index (n, 6), see element_vectors
    G: np.ndarray  # gather (n, 6, 6)
    layout: Layout


def model_unsupported(model: object) -> str | None:
    """Why the elastic ``model`` has no compiled kernel (``None`` if it has)."""
    if not isinstance(model, StructuralModel):
        return "the continuum model runs on the NumPy engine"
    if model.curvature != "mean":
        return 'curvature = "gauss" runs on the NumPy engine'
    if len(model.line_sets) != 1:
        return "axial_stabilization runs on the NumPy engine"
    return None


def plan(problem: Problem) -> Plan | str:
    """The compiled engine's :class:`Plan` of ``problem``, or why it cannot run it."""
    if problem.elimination.n_free == 0:
        return "no free coordinate (everything is held or driven): the NumPy engine steps it"
    reason = model_unsupported(problem.model)
    if reason:
        return reason
    vectors = split_gather(problem.mesh.E)
    if isinstance(vectors, str):
        return vectors
    layout = band_layout(problem, vectors[0])
    if layout.width > MAX_BANDWIDTH:
        return (
            f"the iteration matrix has half-bandwidth {layout.width} (> {MAX_BANDWIDTH}) after reordering:"
            " the NumPy engine's sparse LU suits it better"
        )
    return Plan(vectors[0], vectors[1], layout)


def unsupported(problem: Problem) -> str | None:
    """Why ``problem`` cannot run on the compiled engine (``None`` if it can)."""
    found = plan(problem)
    return found if isinstance(found, str) else None


def band_layout(problem: Problem, index: np.ndarray) -> Layout:
    """The free coordinates numbered for a narrow band: as they are, or reversed
    Cuthill-McKee when that is narrower (joints couple the ends of beams numbered far
    apart). ``index`` is the node-vector index of :func:`element_vectors`.

    The pattern of the iteration matrix is the union of the elements' couplings (every
    pair of free coordinates one element touches), the mass matrix's and the rigid
    bodies' (:func:`body_couplings`). No numbering is narrower than one element's
    coordinates less one (they couple each other: ``k`` of them span ``k`` places), nor
    than half the most neighbours a coordinate has. When the numbering as it is meets
    the first bound (a single beam does), it stays, found by index arithmetic on the
    elements' rows of ``Z`` (:func:`rows_of`) and the mass matrix's entries; otherwise
    the pattern is built as a sparse matrix, the second bound checked and reversed
    Cuthill-McKee tried."""
    dofs = element_dofs(index)
    Z = problem.elimination.Z
    if Z.format != "csr":
        Z = Z.tocsr()
    Zel = rows_of(Z, dofs.ravel())
    n, n_free = dofs.shape[0], Z.shape[1]
    # the elements' coordinates: distinct (element, free coordinate) pairs, sorted
    entry_row = np.repeat(np.arange(12 * n), np.diff(Zel.indptr))
    pairs = sets.unique(entry_row // 12 * n_free + Zel.indices)
    element, column = pairs // n_free, pairs % n_free
    touched = np.bincount(element, minlength=n)
    clique = int(touched.max(initial=1))
    last = (np.cumsum(touched) - 1)[touched > 0]
    spread = column[last] - column[last - touched[touched > 0] + 1]
    w0 = max(int(spread.max(initial=0)), entry_width(problem.M_free))
    extras = body_couplings(problem) if has_bodies(problem) else []
    for extra in extras:
        w0 = max(w0, entry_width(extra))
    identity = np.arange(n_free)
    if w0 <= clique - 1:
        return Layout(Zel, identity, identity.copy(), w0)
    Zs = sp.csr_matrix((Zel.data, Zel.indices, Zel.indptr), shape=(12 * n, n_free))
    owner = sp.csr_matrix(
        (np.ones(12 * n), (np.repeat(np.arange(n), 12), np.arange(12 * n))), shape=(n, 12 * n)
    )
    incidence = (owner @ abs(Zs)).tocsr()
    pattern = (incidence.T @ incidence + abs(problem.M_free)).tocsr()
    for extra in extras:  # what the quadratic rows and the torques couple
        pattern = (pattern + abs(extra)).tocsr()
    pattern.data[:] = 1.0

    def width(p: np.ndarray | None) -> int:
        c = (pattern if p is None else pattern[p][:, p]).tocoo()
        return int(np.abs(c.row - c.col).max(initial=0))

    w0 = width(None)
    neighbours = int(np.diff(pattern.indptr).max(initial=1)) - 1
    if w0 <= max((neighbours + 1) // 2, clique - 1):
        perm, w = identity, w0
    else:  # csgraph imported only here: it brings scipy.linalg (10 MB) into the run
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        rcm = np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.int64)
        w1 = width(rcm)
        perm, w = (identity, w0) if w0 <= w1 else (rcm, w1)
    pos = np.empty_like(perm)
    pos[perm] = np.arange(perm.size)
    return Layout(Zel, perm, pos, w)


def rows_of(A: sp.csr_matrix, rows: np.ndarray) -> Rows:
    """The rows ``rows`` of the CSR matrix ``A`` (``A[rows]`` without its explicit
    zeros: the entries of every row in their order), by index arithmetic."""
    indptr = A.indptr
    starts = indptr[rows].astype(np.int64)
    counts = indptr[rows + 1] - starts
    ends = np.cumsum(counts)
    at = np.repeat(starts - ends + counts, counts) + np.arange(int(ends[-1]) if ends.size else 0)
    data, indices = A.data[at], A.indices[at].astype(np.int64)
    keep = data != 0
    if not keep.all():
        data, indices = data[keep], indices[keep]
        counts = np.bincount(np.repeat(np.arange(rows.size), counts)[keep], minlength=rows.size)
    out = np.zeros(rows.size + 1, dtype=np.int64)
    np.cumsum(counts, out=out[1:])
    return Rows(out, indices, data, bool(A.has_canonical_format))


def entry_width(A: sp.spmatrix) -> int:
    """``max |row - column|`` over the nonzero entries of a CSR or CSC matrix ``A`` (0
    without any)."""
    if A.format not in ("csr", "csc"):
        A = A.tocsr()
    major = np.repeat(np.arange(A.indptr.size - 1), np.diff(A.indptr))
    nonzero = A.data != 0
    return int(np.abs(major[nonzero] - A.indices[nonzero]).max(initial=0))


def has_bodies(problem: Problem) -> bool:
    """Whether :func:`body_couplings` has anything for ``problem``."""
    return bool(problem.quadratic.Hu or problem.loads.torques or problem.spring_dampers)


def element_map(layout: Layout, fixed: np.ndarray, moved: np.ndarray) -> tuple[np.ndarray, ...]:
    """The fields of :class:`.kernels.ElementMap` of the element DOFs (the rows ``layout.Zel`` of ``Z``;
    ``fixed`` their prescribed parts, ``moved`` where a drive moves them): a row that is
    one free coordinate with weight 1, nothing prescribed and not moved is "simple" (its
    row in the banded numbering), a row without free coordinates -1, the others -2 with
    their entries in order (those rows of ``Zel``)."""
    Zel, pos = layout.Zel, layout.pos
    counts = np.diff(Zel.indptr)
    starts = Zel.indptr[:-1]
    nnz = int(Zel.indptr[-1])
    first = Zel.data[np.minimum(starts, nnz - 1)] if nnz else np.zeros(counts.size)
    single = (counts == 1) & (first == 1.0) & (fixed == 0.0) & ~moved
    simple = np.where(counts == 0, -1, -2).astype(np.int64)
    simple[single] = pos[Zel.indices[starts[single]]]
    coupled = simple == -2
    if Zel.canonical:  # the coupled rows as they are
        keep = np.repeat(coupled, counts)
        ptr = np.zeros(counts.size + 1, dtype=np.int64)
        np.cumsum(np.where(coupled, counts, 0), out=ptr[1:])
        indices, data = Zel.indices[keep], Zel.data[keep]
    else:  # rows with repeated or unsorted columns: as SciPy's product sums and sorts them
        Zs = sp.csr_matrix((Zel.data, Zel.indices, Zel.indptr), shape=(counts.size, pos.size))
        c = sp.csr_matrix(Zs.multiply(coupled[:, None]))
        c.eliminate_zeros()
        ptr, indices, data = c.indptr.astype(np.int64), c.indices, c.data
    return simple, fixed.copy(), ptr, pos[indices].astype(np.int64), data.copy(), np.zeros_like(fixed)


def mass_band(
    M_free: sp.spmatrix, perm: np.ndarray, width: int, identity: bool
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """The mass matrix of the free coordinates in the banded numbering (``perm``: row ->
    free coordinate; ``identity``: the numbering as it is) as CSR arrays (``int64``
    indices, as :func:`.kernels.csr` gives them) and
    its lower band ``(n_free, width + 1)`` (entry ``(i, j)``, ``i >= j``, at ``[j, i - j]``,
    repeated entries summed in order)."""
    nf = M_free.shape[0]
    if identity and M_free.format == "csc":  # to CSR: a stable sort by row (SciPy's order)
        order = np.argsort(M_free.indices, kind="stable")
        row = M_free.indices[order].astype(np.int64)
        col = np.repeat(np.arange(M_free.shape[1]), np.diff(M_free.indptr))[order]
        data = M_free.data[order].astype(float)
        indptr = np.zeros(nf + 1, dtype=np.int64)
        np.cumsum(np.bincount(row, minlength=nf), out=indptr[1:])
    else:
        Ms = M_free.tocsr()[perm][:, perm].tocsr()
        indptr, col, data = Ms.indptr.astype(np.int64), Ms.indices.astype(np.int64), Ms.data.astype(float)
        row = np.repeat(np.arange(nf), np.diff(indptr))
    low = row >= col
    at = col[low] * (width + 1) + (row - col)[low]
    band = np.bincount(at, weights=data[low], minlength=nf * (width + 1)).reshape(nf, width + 1)
    return (indptr, col, data), band


def transposed_product(Z: sp.csr_matrix) -> Callable[[np.ndarray], np.ndarray]:
    """``b -> Z^T b`` for vectors ``b``, summed as ``Z.T.tocsr() @ b`` sums (every
    column's entries in the order of the rows) without building ``Z^T``."""
    rows = np.repeat(np.arange(Z.shape[0]), np.diff(Z.indptr))
    indices, data, n = Z.indices, Z.data, Z.shape[1]

    def product(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b)
        if b.ndim != 1 or b.dtype != np.float64 or data.dtype != np.float64:
            return np.asarray(Z.T.tocsr() @ b)
        return np.bincount(indices, weights=data * b[rows], minlength=n)

    return product


def torque_directors(problem: Problem) -> list[sp.csr_matrix]:
    """Per torque on a rigid body the ``(2, ndof)`` map to its ``(c, s)`` (a point moment's
    director: :func:`bezbeam.solver.loads.moment_terms` is the torque's formula too)."""
    out = []
    for (ic, is_), _, _ in problem.loads.torques:
        out.append(sp.csr_matrix((np.ones(2), ([0, 1], [ic, is_])), shape=(2, problem.ndof)))
    return out


def body_couplings(problem: Problem) -> list[sp.csr_matrix]:
    """The free-coordinate patterns the rigid bodies add to the iteration matrix: the
    quadratic rows' ``Z^T H_i Z`` and the torques' ``(L Z)^T (L Z)`` (none without bodies)."""
    Z = problem.elimination.Z.tocsr()
    out = [abs(H) for H in problem.quadratic.Hu]
    for L in torque_directors(problem):
        LZ = abs(L @ Z)
        out.append((LZ.T @ LZ).tocsr())
    found = spring_rows(problem)
    if found is not None:  # a spring couples the coordinates of its two (or four) rows
        forces, S, _ = found
        owner = np.concatenate(
            [np.repeat(np.arange(len(forces.k)), 2), len(forces.k) + np.repeat(np.arange(len(forces.kr)), 4)]
        )
        O = sp.csr_matrix(
            (np.ones(owner.size), (owner, np.arange(owner.size))), shape=(owner.max() + 1, owner.size)
        )
        SZ = O @ abs(S @ Z)
        out.append((SZ.T @ SZ).tocsr())
    return out


def spring_rows(problem: Problem) -> tuple[Any, sp.csr_matrix, np.ndarray] | None:
    """The problem's :class:`bezbeam.solver.springs.SpringForces`, its rows ``S = [R; W]``
    (two per translational spring, then four per rotational one) and their offsets
    ``[r0; w0]``; ``None`` without spring-dampers."""
    if not problem.spring_dampers:
        return None
    forces = problem._spring_forces
    S = sp.vstack([forces.R, forces.W], format="csr") if forces.rotary else forces.R.tocsr()
    if not forces.springs:
        S = forces.W.tocsr()
    return forces, S, np.concatenate([forces.r0, forces.w0])


def element_dofs(index: np.ndarray) -> np.ndarray:
    """Global DOF ``(n, 6, 2)`` of every element DOF, from the node-vector index."""
    return 2 * index[:, :, None] + np.arange(2)[None, None, :]


def element_vectors(mesh: BeamMesh) -> tuple[np.ndarray, np.ndarray]:
    """Node-vector index ``(n, 6)`` and gather ``G (n, 6, 6)`` with
    ``element point k = sum_j G[e, k, j] V[index[e, j]]``, ``V_j = q[2 j: 2 j + 2]``.

    Raises ``ValueError`` when the element map ``E`` does not act on 2-vectors alike in
    x and y."""
    found = split_gather(mesh.E)
    if isinstance(found, str):
        raise ValueError(found)
    return found


def split_gather(E: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray] | str:
    """:func:`element_vectors` of an element map, or why it has none."""
    if E.format == "csr":  # its entries in order, as coo_matrix(E) has them
        row, col, val = np.repeat(np.arange(E.shape[0]), np.diff(E.indptr)), E.indices, E.data
    else:
        coo = sp.coo_matrix(E)
        row, col, val = coo.row, coo.col, coo.data
    keep = val != 0
    row, col, val = row[keep], col[keep], val[keep]
    n = E.shape[0] // 12
    element, point, comp = row // 12, (row % 12) // 2, row % 2
    if np.any(col % 2 != comp):
        return "the element gather mixes x and y"
    pairs, slot_of = np.unique(element * E.shape[1] + col // 2, return_inverse=True)
    pair_element = pairs // E.shape[1]
    counts = np.bincount(pair_element, minlength=n)
    if counts.max(initial=0) > 6:
        return "an element couples more than six node vectors"
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(pairs.size) - first[pair_element]
    index = np.zeros((n, 6), dtype=np.int64)
    index[:, :] = (pairs % E.shape[1])[first][:, None]  # unused slots: the first vector, weight 0
    index[pair_element, slot] = pairs % E.shape[1]
    G = np.zeros((2, n, 6, 6))
    G[comp, element, point, slot[slot_of]] = val
    if not np.array_equal(G[0], G[1]):
        return "the element gather mixes x and y"
    return index, G[0]
