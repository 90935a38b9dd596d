"""The equations of motion ``M q'' + Q(q, q') = f(q, t)`` on the free coordinates, as both
integrators see them: the reduced force and tangent, the consistent initial
acceleration, and the state they yield.

Supports and linear joints are eliminated (:mod:`bezbeam.solver.constraints`); the
quadratic constraints of rigid bodies (:mod:`bezbeam.solver.quadratic`) add multipliers,
``M qdd + G^T lambda = f``, ``g = 0``: :func:`consistent_start` gives the initial
acceleration, multipliers and the velocities projected onto ``G v = 0``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ...errors import SolverError
from ..problem import Problem


class DynamicState(NamedTuple):
    """An accepted time step: full coordinates ``q``, velocities ``v``, accelerations.

    (A named tuple: the integrator makes one a step, in half the time of a frozen
    dataclass.)"""

    t: float
    q: np.ndarray
    v: np.ndarray
    qdd: np.ndarray
    iterations: int
    step: int
    h: float
    constraint_error: float = 0.0
    """How far ``q`` is off the constraints: ``max |A q - b(t)|`` of the linear rows and
    ``max |g_i|/scale_i`` of the quadratic ones (0 without rigid bodies, not measured)."""
    multipliers: np.ndarray | None = None
    """The Lagrange multipliers of :attr:`bezbeam.solver.problem.Problem.quadratic`'s rows."""


class ReducedForces:
    """Reduced force ``Z^T (f - Q - M h'')`` and tangent ``Z^T (K - sym(K_f)) Z`` at free
    coordinates, ``q = Z u + h(t)`` (``h`` the supports' prescribed part: constant but
    for drives, :mod:`bezbeam.solver.drives`; the velocities ``Z v + h'``).

    The iteration matrix of a step takes the symmetric part of the load stiffness
    ``K_f``: a follower pressure on an open curve has a skew part at the curve's two ends
    (:mod:`bezbeam.solver.loads`), which the banded symmetric factorisation of the
    compiled engine cannot hold; both engines leave it out alike (Newton converges
    to the same solution, the iteration matrix being only a little off). Statics,
    continuation and buckling use the exact tangent.
    """

    def __init__(self, problem: Problem) -> None:
        self.p = problem
        self.Z = problem.elimination.Z
        self.Zt = self.Z.T.tocsr()
        self.drive = problem.drive
        self.drive_inertia = drive_inertia(problem) if self.drive.active else None  # (used with drives only)

    def __call__(
        self,
        u: np.ndarray,
        t: float,
        tangent: bool = True,
        v: np.ndarray | None = None,
        rate_scale: float = 0.0,
    ) -> tuple[np.ndarray, sp.csc_matrix | None]:
        """At free coordinates ``u`` and velocities ``v`` (material damping), the tangent
        with the damping matrix times ``rate_scale``."""
        q = self.p.expand(u, t)
        qd = None
        if v is not None:
            qd = self.Z @ v + (self.drive.rates(t)[1] if self.drive.active else 0.0)
        _, Q, K = self.p.internal(q, tangent, qd, rate_scale)
        f, Kf = self.p.loads.force(q, t, 1.0, tangent)
        g = self.Zt @ (f - Q)
        if self.drive_inertia is not None:
            g -= self.drive_inertia @ self.drive.rhs(t)[2]
        if not tangent:
            return g, None
        if Kf is not None:  # its symmetric part (see the class docstring)
            K = K - 0.5 * (Kf + Kf.T)
        return g, (self.Zt @ K @ self.Z).tocsc()


def drive_inertia(problem: Problem) -> sp.csr_matrix:
    """``Z^T M P`` of the driven rows: the force ``-Z^T M h''`` of the drives is this
    times ``-b''`` (:class:`bezbeam.solver.drives.Drive`)."""
    Z, P = problem.elimination.Z, problem.drive.P
    return (Z.T @ (problem.M @ P)).tocsr()


def initial_acceleration(
    problem: Problem,
    u: np.ndarray,
    t: float = 0.0,
    v: np.ndarray | None = None,
    solve: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """Consistent ``qdd0`` from ``M qdd = f - Q(q, q') - Z^T M h''`` at the initial state.

    ``solve(g)`` is ``M_free^-1 g``: the engine's (:meth:`.engines.Engine.solve_mass`;
    the compiled engine's banded ``L D L^T`` needs no scipy.linalg), by default
    :func:`mass_solve` (SuperLU)."""
    g, _ = ReducedForces(problem)(u, t, tangent=False, v=v)
    return (mass_solve(problem) if solve is None else solve)(g)


def mass_solve(problem: Problem) -> Callable[[np.ndarray], np.ndarray]:
    """``g -> M_free^-1 g`` by SuperLU (the NumPy engine's); ``SolverError`` if the mass
    matrix is singular."""
    from scipy.sparse.linalg import splu  # lazy: 10 MB with scipy.linalg, not every run

    try:
        return splu(problem.M_free).solve
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise SolverError(f"the mass matrix of the free coordinates is singular ({exc})") from None


def consistent_start(
    problem: Problem, u: np.ndarray, v: np.ndarray, t: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``v, qdd, lambda`` at the start with quadratic constraints: the velocities ``v``
    projected (in the mass metric) onto ``G v = -G_q h'``, then
    ``[[M, G^T], [G, 0]] [qdd, lambda] = [f, -qd^T H qd - G_q h'']`` (the constraints'
    second time derivative vanishes)."""
    quad, Z, M = problem.quadratic, problem.elimination.Z, problem.M_free
    h, hd, hdd = problem.drive.rates(t)
    q = Z @ u + h
    Gq = quad.full_gradient(q)
    G = sp.csr_matrix(Gq) @ Z
    from scipy.sparse.linalg import splu

    S = splu(sp.bmat([[M, G.T], [G, None]], format="csc"))
    n = M.shape[0]
    v = S.solve(np.concatenate([M @ v, -(Gq @ hd)]))[:n]
    g, _ = ReducedForces(problem)(u, t, tangent=False, v=v)
    qd = Z @ v + hd
    x = S.solve(np.concatenate([g, -quad.curvature(qd) - Gq @ hdd]))
    return v, x[:n], x[n:]
