"""Cross-check integrator: SciPy ``solve_ivp`` (Radau or BDF) on the first-order system."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..problem import Problem
from .system import DynamicState, ReducedForces


def solve_ivp_states(
    problem: Problem,
    t_end: float,
    dt: float,
    method: str = "Radau",
    rtol: float = 1e-8,
    atol: float | None = None,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
) -> Iterator[DynamicState]:
    """Cross-check path: SciPy ``solve_ivp`` (Radau or BDF) on the first-order system.

    States are reported on the grid ``k dt`` (dense output); ``q0``, ``v0`` as in
    :func:`.integrator.generalized_alpha`. The Jacobian
    ``[[0, I], [M^-1 dg/du, 0]]`` is handed over as a sparse matrix.
    """
    from scipy.integrate import solve_ivp
    from scipy.sparse.linalg import splu

    if problem.quadratic.count:
        raise ValueError(
            "solve_ivp cannot hold the rigid bodies' constraints (a DAE): use the generalized-alpha integrator"
        )
    elim = problem.elimination
    forces = ReducedForces(problem)
    lu = splu(problem.M_free)
    n = elim.n_free
    u0 = elim.reduce(problem.q0 if q0 is None else q0)
    w0 = np.zeros(n) if v0 is None else elim.reduce(v0)
    size = float(problem.mesh.lengths.sum())
    atol = 1e-10 * size if atol is None else atol

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        g, _ = forces(y[:n], t, tangent=False, v=y[n:])
        return np.concatenate([y[n:], lu.solve(g)])

    def jac(t: float, y: np.ndarray) -> sp.csc_matrix:
        _, K = forces(y[:n], t, v=y[n:])
        assert K is not None
        block = sp.csc_matrix(lu.solve(-K.toarray()))
        damping = None
        if problem.retardation:  # the damping matrix: the tangent's part per unit rate_scale
            _, K1 = forces(y[:n], t, v=y[n:], rate_scale=1.0)
            assert K1 is not None
            damping = sp.csc_matrix(lu.solve(-(K1 - K).toarray()))
        return sp.bmat([[None, sp.identity(n)], [block, damping]], format="csc")

    times = np.arange(0.0, t_end + 0.5 * dt, dt)
    times[-1] = min(times[-1], t_end)
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        np.concatenate([u0, w0]),
        method=method,
        t_eval=times,
        jac=jac,
        rtol=rtol,
        atol=atol,
    )
    if sol.status < 0:
        raise SolverError(f"solve_ivp ({method}) failed: {sol.message}")
    for k, t in enumerate(sol.t):
        y = sol.y[:, k]
        h, hd, hdd = problem.drive.rates(float(t))
        Z = elim.Z
        yield DynamicState(float(t), Z @ y[:n] + h, Z @ y[n:] + hd, Z @ rhs(t, y)[n:] + hdd, 0, k, dt)
