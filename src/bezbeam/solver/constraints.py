"""Linear constraints by elimination: ``q = q_p + Z u`` with ``u`` the free coordinates.

Supports (pin, clamp, fixed) hold coordinates at their reference values; general
linear constraints ``A q = b`` (joints, prescribed combinations) are eliminated by
choosing one dependent coordinate per independent row (QR with column pivoting on
the few coordinates the constraints touch). No Lagrange multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..isogeo import GeometryError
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
    """``q = q_p + Z u``; ``free`` lists the coordinates kept as unknowns."""

    Z: sp.csr_matrix
    q_p: np.ndarray
    free: np.ndarray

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

    Raises
    ------
    GeometryError
        If the constraints contradict each other.
    """
    if not constraints:
        return Elimination(sp.identity(ndof, format="csr"), np.zeros(ndof), np.arange(ndof))
    cols = np.unique(np.concatenate([np.asarray(c.dofs, dtype=int) for c in constraints]))
    where = {int(c): i for i, c in enumerate(cols)}
    A = np.zeros((len(constraints), len(cols)))
    b = np.array([c.rhs for c in constraints])
    for r, c in enumerate(constraints):
        for dof, coeff in zip(c.dofs, c.coeffs):
            A[r, where[int(dof)]] += coeff
    Q, R, piv = scipy.linalg.qr(A, pivoting=True)
    diag = np.abs(np.diag(R)) if R.size else np.zeros(0)
    rank = int(np.sum(diag > tol * max(diag.max(initial=0.0), 1.0)))
    # Consistency of redundant rows.
    resid = Q[:, rank:].T @ b
    if resid.size and np.abs(resid).max() > 1e-9 * max(np.abs(b).max(), 1.0):
        raise GeometryError("constraints contradict each other (e.g. two supports at one node)")
    dep_local, ind_local = piv[:rank], piv[rank:]
    A_dep, A_ind = A[:, dep_local], A[:, ind_local]
    # Least squares over the (consistent) rows: q_dep = X b - Y q_ind.
    X = np.linalg.lstsq(A_dep, np.eye(len(constraints)), rcond=None)[0]
    Y = X @ A_ind
    dependent = cols[dep_local]
    free = np.setdiff1d(np.arange(ndof), dependent)
    col_of = {int(f): j for j, f in enumerate(free)}
    rows, cidx, vals = list(free), list(range(len(free))), [1.0] * len(free)
    for i, d in enumerate(dependent):
        for j, f in enumerate(cols[ind_local]):
            if abs(Y[i, j]) > 0:
                rows.append(int(d))
                cidx.append(col_of[int(f)])
                vals.append(-Y[i, j])
    Z = sp.csr_matrix((vals, (rows, cidx)), shape=(ndof, len(free)))
    q_p = np.zeros(ndof)
    q_p[dependent] = X @ b
    return Elimination(Z=Z, q_p=q_p, free=free)
