"""Quadratic constraints ``g_i(q) = 1/2 q^T H_i q + a_i . q - b_i = 0`` on the free
coordinates ``u`` (``q = Z u + h(t)``), held by Lagrange multipliers.

The rows come from :mod:`bezbeam.solver.mechanism` (a body's unit rotation vector, a
beam section aligned with a body, a slide between two bodies). Rows whose gradient in
the free space is zero or depends on the rows before it at the reference are dropped
(:func:`independent`): a body whose rotation is prescribed or fixed to ground keeps
``|e| = 1`` by its linear rows, and a body fixed to another one by the other's row.

With ``G = dg/du = (H q + a)^T Z`` and ``d2 g_i/du2 = Z^T H_i Z`` (constant), the
equations of motion are ``M qdd + G^T lambda = f``, ``g(u) = 0`` (index 3), and the
statics ``Q - f + G^T lambda = 0``, ``g = 0``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .mechanism import QuadraticRow

DEPENDENT = 1e-9
"""A row whose gradient at the reference lies within this fraction of its norm in the
span of the rows kept before it is dropped."""


class QuadraticConstraints:
    """The kept quadratic rows of a problem on its free coordinates (``Z`` of the
    elimination): :meth:`value`, :meth:`gradient`, :meth:`hessian`."""

    def __init__(self, rows: list[QuadraticRow], Z: sp.csr_matrix) -> None:
        self.rows = rows
        self.Z = Z.tocsr()
        self.Zt = self.Z.T.tocsr()
        self.names = [r.name for r in rows]
        self.scale = np.array([r.scale for r in rows], float)
        self.b = np.array([r.b for r in rows], float)
        self.a = np.array([r.a for r in rows], float).reshape(len(rows), Z.shape[0])
        # all rows' H stacked: (count * ndof, ndof), one product gives every H_i q
        self.H_all = sp.vstack([r.H for r in rows]).tocsr() if rows else sp.csr_matrix((0, Z.shape[0]))
        self.Hu = [(self.Zt @ r.H @ self.Z).tocsr() for r in rows]

    @property
    def count(self) -> int:
        return len(self.rows)

    def _Hq(self, q: np.ndarray) -> np.ndarray:
        """``(count, ndof)``: every ``H_i q``."""
        return (self.H_all @ q).reshape(self.count, -1)

    def value(self, q: np.ndarray) -> np.ndarray:
        """``g(q)`` of every row at the full coordinates ``q``."""
        if not self.count:
            return np.zeros(0)
        return 0.5 * self._Hq(q) @ q + self.a @ q - self.b

    def full_gradient(self, q: np.ndarray) -> np.ndarray:
        """``(count, ndof)``: ``dg/dq = H q + a``."""
        return self._Hq(q) + self.a

    def gradient(self, q: np.ndarray) -> sp.csr_matrix:
        """``G = dg/du`` ``(count, n_free)`` at the full coordinates ``q`` (sparse)."""
        if not self.count:
            return sp.csr_matrix((0, self.Z.shape[1]))
        return sp.csr_matrix(self.full_gradient(q)) @ self.Z

    def hessian(self, lam: np.ndarray) -> sp.csr_matrix:
        """``sum_i lambda_i Z^T H_i Z``."""
        n = self.Z.shape[1]
        out = sp.csr_matrix((n, n))
        for lam_i, H in zip(lam, self.Hu):
            if lam_i:
                out = out + lam_i * H
        return out.tocsr()

    def curvature(self, qd: np.ndarray) -> np.ndarray:
        """``qd^T H_i qd`` of every row (the part of ``d2 g/dt2`` not in ``G qdd``)."""
        if not self.count:
            return np.zeros(0)
        return self._Hq(qd) @ qd

    def error(self, q: np.ndarray) -> float:
        """``max |g_i| / scale_i``: how far ``q`` is off the rows (0 without rows)."""
        if not self.count:
            return 0.0
        return float(np.abs(self.value(q) / self.scale).max())


def independent(rows: list[QuadraticRow], Z: sp.csr_matrix, q0: np.ndarray) -> list[QuadraticRow]:
    """The rows whose gradients in the free space at ``q0`` are independent, greedily in
    their order (see the module docstring)."""
    kept: list[QuadraticRow] = []
    basis: list[np.ndarray] = []
    for r in rows:
        g = np.asarray(Z.T @ (r.H @ q0 + r.a)).ravel()
        norm = float(np.linalg.norm(g))
        if norm <= 1e-12 * max(float(np.linalg.norm(r.a)) + float(np.abs(r.H).sum()), 1.0):
            continue
        rest = g.copy()
        for e in basis:
            rest -= (e @ rest) * e
        rest_norm = float(np.linalg.norm(rest))
        if rest_norm <= DEPENDENT * norm:
            continue
        basis.append(rest / rest_norm)
        kept.append(r)
    return kept
