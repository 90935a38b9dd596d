"""Linearised free vibration: ``K phi = omega^2 M phi`` on the free coordinates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .problem import Problem


@dataclass(frozen=True)
class Modes:
    """Angular frequencies ``omega`` (rad/s, ascending) and full-coordinate shapes ``(ndof, count)``."""

    omega: np.ndarray
    shapes: np.ndarray

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.omega / (2 * np.pi)


def solve_modes(problem: Problem, count: int = 6, q: np.ndarray | None = None) -> Modes:
    """The ``count`` lowest modes about ``q`` (the reference by default) by shift-invert.

    The tangent includes the geometric stiffness of the state ``q`` and of its loads.
    """
    elim = problem.elimination
    q = problem.q0 if q is None else q
    u = elim.reduce(q)
    _, K, _ = problem.static_residual(u, scale=0.0 if q is problem.q0 else 1.0, t=1.0)
    assert K is not None
    M = problem.M_free
    Z2 = None
    if problem.quadratic.count:  # linearised: their gradients as linear rows, K with sum lambda H
        K, M, Z2 = _constrained(problem, u, K, M, scale=0.0 if q is problem.q0 else 1.0)
    n = K.shape[0]
    count = min(count, n if Z2 is not None and n <= 400 else n - 1)
    if n <= 400:
        w2, phi = scipy.linalg.eigh(K.toarray(), M.toarray(), subset_by_index=[0, count - 1])
    else:
        # Shift a little below zero so rigid-body modes do not make the shift singular.
        sigma = -1e-6 * abs(K.diagonal()).max() / abs(M.diagonal()).max()
        w2, phi = spla.eigsh(K, k=count, M=M, sigma=sigma, which="LM")
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
    omega = np.sqrt(np.clip(w2, 0.0, None))
    if Z2 is not None:
        phi = Z2 @ phi
    return Modes(omega=omega, shapes=elim.Z @ phi)


def _constrained(
    problem: Problem, u: np.ndarray, K: sp.csc_matrix, M: sp.csc_matrix, scale: float
) -> tuple[sp.csc_matrix, sp.csc_matrix, sp.csr_matrix]:
    """``K``, ``M`` on the null space ``Z2`` of the quadratic constraints' gradients at
    ``u``, ``K`` with ``sum lambda_i H_i`` of the multipliers that balance the loads there
    (the prestress of a hanging body), and ``Z2``."""
    from .constraints import LinearConstraint, eliminate
    from .static import STATIC_TIME, multipliers

    quad = problem.quadratic
    r, _, _ = problem.static_residual(u, scale, t=STATIC_TIME, tangent=False)
    G = quad.gradient(problem.expand(u, STATIC_TIME, scale)).tocsr()
    K = K + quad.hessian(multipliers(G, r))
    rows = []
    for i in range(G.shape[0]):
        lo, hi = G.indptr[i], G.indptr[i + 1]
        rows.append(
            LinearConstraint(tuple(int(c) for c in G.indices[lo:hi]), tuple(G.data[lo:hi].tolist()), 0.0)
        )
    Z2 = eliminate(K.shape[0], rows).Z
    K = 0.5 * (K + K.T)
    return (Z2.T @ K @ Z2).tocsc(), (Z2.T @ M @ Z2).tocsc(), Z2
