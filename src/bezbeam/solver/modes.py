"""Linearised free vibration: ``K phi = omega^2 M phi`` on the free coordinates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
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
    n = K.shape[0]
    count = min(count, n - 1)
    if n <= 400:
        w2, phi = scipy.linalg.eigh(K.toarray(), M.toarray(), subset_by_index=[0, count - 1])
    else:
        # Shift a little below zero so rigid-body modes do not make the shift singular.
        sigma = -1e-6 * abs(K.diagonal()).max() / abs(M.diagonal()).max()
        w2, phi = spla.eigsh(K, k=count, M=M, sigma=sigma, which="LM")
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
    omega = np.sqrt(np.clip(w2, 0.0, None))
    return Modes(omega=omega, shapes=elim.Z @ phi)
