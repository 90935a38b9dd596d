"""Linear constraints by elimination: ``q = q_p + Z u`` with ``u`` the free coordinates.

Supports (pin, clamp, fixed) hold coordinates at their reference values; general
linear constraints ``A q = b`` (joints, prescribed combinations) are eliminated by
choosing one dependent coordinate per independent row (QR with column pivoting,
group by group: the constraints that share coordinates, e.g. one joint's rows). No Lagrange multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..isogeo import GeometryError, sets
from .graph import components
from .mesh import BeamMesh

SUPPORTS = {
    "pin": ("position",),
    "clamp": ("position", "director"),
    "fixed": ("position", "tangent", "director"),
}


@dataclass(frozen=True)
class LinearConstraint:
    """``sum_i coeffs[i] * q[dofs[i]] = rhs``."""

    dofs: tuple[int, ...]
    coeffs: tuple[float, ...]
    rhs: float = 0.0


@dataclass(frozen=True, eq=False)
class Elimination:
    """``q = q_p + Z u``; ``free`` lists the coordinates kept as unknowns.

    ``P`` maps the constraints' right-hand sides to the particular part, ``q_p = P b``
    (``(ndof, rows)``, in the order the constraints were given): a prescribed motion
    changes ``b`` in time, and ``q_p`` with it (:mod:`bezbeam.solver.drives`).
    """

    Z: sp.csr_matrix
    q_p: np.ndarray
    free: np.ndarray
    P: sp.csr_matrix | None = None

    @property
    def n_free(self) -> int:
        return self.Z.shape[1]

    def expand(self, u: np.ndarray) -> np.ndarray:
        """Full coordinates from free ones."""
        return self.q_p + self.Z @ u

    def reduce(self, q: np.ndarray) -> np.ndarray:
        """Free coordinates of a full vector that satisfies the constraints."""
        return q[self.free]


def support_constraints(
    mesh: BeamMesh, node: int, kind: str, q_ref: np.ndarray | None = None
) -> list[LinearConstraint]:
    """Constraints holding the ``kind`` support at ``node`` to the values in ``q_ref``."""
    if kind not in SUPPORTS:
        raise GeometryError(f"unknown support {kind!r}; use one of {tuple(SUPPORTS)}")
    q_ref = mesh.q0 if q_ref is None else q_ref
    return [
        LinearConstraint((int(i),), (1.0,), float(q_ref[i])) for i in mesh.node_dofs(node, SUPPORTS[kind])
    ]


def eliminate(ndof: int, constraints: list[LinearConstraint], tol: float = 1e-12) -> Elimination:
    """Build ``q = q_p + Z u`` for ``constraints`` on ``ndof`` coordinates.

    The constraints fall apart into independent groups (no coordinate shared between
    groups: a support, one joint's rows); each group is eliminated on its own by a QR
    with column pivoting of its few rows and columns, so the work grows with the number
    of joints, not with its square.

    Raises
    ------
    GeometryError
        If the constraints contradict each other.
    """
    if not constraints:
        return Elimination(
            sp.identity(ndof, format="csr"), np.zeros(ndof), np.arange(ndof), sp.csr_matrix((ndof, 0))
        )
    n_rows = len(constraints)
    lengths = np.array([len(c.dofs) for c in constraints])
    rr = np.repeat(np.arange(n_rows), lengths)
    dofs = np.concatenate([np.asarray(c.dofs, dtype=int) for c in constraints])
    vv = np.concatenate([np.asarray(c.coeffs, dtype=float) for c in constraints])
    cols, cc = np.unique(dofs, return_inverse=True)
    b = np.array([c.rhs for c in constraints])
    # Groups: connected components of the bipartite graph rows <-> columns.
    n_groups, label = components(n_rows + len(cols), rr, n_rows + cc)
    row_label, col_label = label[:n_rows], label[n_rows:]
    # Local row and column numbers within each group, and the entries sorted by group.
    order_r = np.argsort(row_label, kind="stable")
    order_c = np.argsort(col_label, kind="stable")
    start_r = np.searchsorted(row_label[order_r], np.arange(n_groups + 1))
    start_c = np.searchsorted(col_label[order_c], np.arange(n_groups + 1))
    local_r = np.empty(n_rows, dtype=int)
    local_r[order_r] = np.arange(n_rows) - start_r[row_label[order_r]]
    local_c = np.empty(len(cols), dtype=int)
    local_c[order_c] = np.arange(len(cols)) - start_c[col_label[order_c]]
    entry_group = row_label[rr]
    order_e = np.argsort(entry_group, kind="stable")
    start_e = np.searchsorted(entry_group[order_e], np.arange(n_groups + 1))
    dependent_all: list[np.ndarray] = []
    coupling: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    q_dep: list[np.ndarray] = []
    p_rows: list[np.ndarray] = []
    p_cols: list[np.ndarray] = []
    p_vals: list[np.ndarray] = []
    for g in range(n_groups):
        rows = order_r[start_r[g] : start_r[g + 1]]
        if not len(rows):
            continue
        group_cols = cols[order_c[start_c[g] : start_c[g + 1]]]
        e = order_e[start_e[g] : start_e[g + 1]]
        block = np.zeros((len(rows), len(group_cols)))
        np.add.at(block, (local_r[rr[e]], local_c[cc[e]]), vv[e])  # duplicates add up
        dep, ind, X, Y = _eliminate_group(block, b[rows], tol)
        dependent_all.append(group_cols[dep])
        coupling.append((group_cols[dep], group_cols[ind], Y))
        q_dep.append(X @ b[rows])
        i, j = np.nonzero(X)
        p_rows.append(group_cols[dep][i])
        p_cols.append(rows[j])
        p_vals.append(X[i, j])
    dependent = np.concatenate(dependent_all)
    free = sets.difference(np.arange(ndof), dependent)
    col_of = np.full(ndof, -1)
    col_of[free] = np.arange(len(free))
    zr, zc, zv = [free], [np.arange(len(free))], [np.ones(len(free))]
    for dep_dofs, ind_dofs, Y in coupling:
        i, j = np.nonzero(Y)
        zr.append(dep_dofs[i])
        zc.append(col_of[ind_dofs[j]])
        zv.append(-Y[i, j])
    Z = sp.csr_matrix((np.concatenate(zv), (np.concatenate(zr), np.concatenate(zc))), shape=(ndof, len(free)))
    q_p = np.zeros(ndof)
    q_p[dependent] = np.concatenate(q_dep)
    P = sp.csr_matrix(
        (np.concatenate(p_vals), (np.concatenate(p_rows), np.concatenate(p_cols))), shape=(ndof, n_rows)
    )
    return Elimination(Z=Z, q_p=q_p, free=free, P=P)


def _eliminate_group(
    A: np.ndarray, b: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One group ``A q = b``: its dependent and independent local columns, and ``X``,
    ``Y`` with ``q_dep = X b - Y q_ind`` (least squares over consistent rows).

    A group of one row on one coordinate (a support, a slider on one coordinate: most
    groups) needs no QR: the pivoted QR of ``[[a]]`` is ``Q = [[1]]``, ``R = [[a]]``, so
    ``X = [[1 / a]]`` and ``Y`` is empty, exactly what the QR path gives.
    """
    if A.shape == (1, 1):
        a = float(A[0, 0])
        if abs(a) > tol * max(abs(a), 1.0):
            return (
                np.zeros(1, dtype=np.int32),
                np.zeros(0, dtype=np.int32),
                np.array([[1.0 / a]]),
                np.zeros((1, 0)),
            )
    return _eliminate_qr(A, b, tol)


def _eliminate_qr(
    A: np.ndarray, b: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_eliminate_group` by a QR with column pivoting (any group)."""
    import scipy.linalg  # lazy: most runs have no group that needs it (8 MB of memory)

    Q, R, piv = scipy.linalg.qr(A, pivoting=True, check_finite=False)
    diag = np.abs(np.diag(R)) if R.size else np.zeros(0)
    rank = int(np.sum(diag > tol * max(diag.max(initial=0.0), 1.0)))
    resid = Q[:, rank:].T @ b
    if resid.size and np.abs(resid).max() > 1e-9 * max(np.abs(b).max(), 1.0):
        raise GeometryError("constraints contradict each other (e.g. two supports at one node)")
    dep, ind = piv[:rank], piv[rank:]
    if rank == len(b):  # independent rows: A[:, dep] = Q R11, so X = R11^-1 Q^T, Y = R11^-1 R12
        R11 = R[:rank, :rank]
        X = np.linalg.solve(R11, Q.T)  # small: NumPy's solve beats solve_triangular's overhead
        Y = np.linalg.solve(R11, R[:rank, rank:])
        return dep, ind, X, Y
    X = np.linalg.lstsq(A[:, dep], np.eye(len(b)), rcond=None)[0]
    return dep, ind, X, X @ A[:, ind]
