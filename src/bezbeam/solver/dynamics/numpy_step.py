"""The NumPy engine: generalized-alpha steps with SciPy sparse matrices and SuperLU.

It runs every problem. Newton starts from the acceleration it is given (the
integrator extrapolates one); the iteration matrix ``M + c K_T`` (with material damping ``K_T`` holds ``gamma/(beta h)`` times the
damping matrix) is factorised by
SuperLU and reused (modified Newton) while the iteration contracts fast enough, across
steps of the same size. The formulas are those of :mod:`.alpha`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..problem import Problem
from .alpha import (
    AlphaParameters,
    Newton,
    StepState,
    algorithmic_acceleration,
    converged,
    displacement,
    iteration_scale,
    refactorise,
    velocity,
)
from .system import ReducedForces, mass_solve

if TYPE_CHECKING:
    import scipy.sparse.linalg as spla


class NumpyEngine:
    """Generalized-alpha steps of ``problem`` with SciPy (any problem).

    ``note`` says why ``auto`` chose this engine (:func:`bezbeam.solver.dynamics.make_engine`).
    """

    name = "numpy"

    def __init__(self, problem: Problem, alpha: AlphaParameters, note: str | None = None) -> None:
        self.problem, self.alpha, self.note = problem, alpha, note
        self.forces = ReducedForces(problem)
        self.to_nets = (problem.newton_map @ problem.elimination.Z).tocsr()  # free -> control nets (+ bodies)
        self.M = problem.M_free
        self.elimination = problem.elimination
        self.lu: spla.SuperLU | None = None
        self.lu_h: float | None = None
        self._mass_solve: Callable[[np.ndarray], np.ndarray] | None = None

    def invalidate(self) -> None:
        """Drop the factors (the next step refactorises)."""
        self.lu = None

    def solve_mass(self, b: np.ndarray) -> np.ndarray:
        """``M_free^-1 b`` by SuperLU (:func:`.system.mass_solve`, factorised once)."""
        if self._mass_solve is None:
            self._mass_solve = mass_solve(self.problem)
        return self._mass_solve(b)

    def strain_energy(self, q: np.ndarray) -> float:
        """Strain energy at the full coordinates ``q``."""
        return float(self.problem.internal(q, tangent=False)[0])

    def strain_energies(self, qs: np.ndarray) -> list[float]:
        """:meth:`strain_energy` of each row of ``qs``."""
        return [self.strain_energy(q) for q in qs]

    def full(
        self, u: np.ndarray, v: np.ndarray, qdd: np.ndarray, t: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full ``q, v, qdd`` of a free state at time ``t`` (the drives' ``h(t)`` and rates added)."""
        Z = self.elimination.Z
        h, hd, hdd = self.problem.drive.rates(t)
        return Z @ u + h, Z @ v + hd, Z @ qdd + hdd

    def step(
        self, state: StepState, h: float, newton: Newton, guess: np.ndarray | None
    ) -> tuple[StepState, int] | None:
        """One step from ``state`` (time ``t``) to ``t + h``, Newton from the acceleration
        ``guess`` (default: the last one): ``(state, iterations)``, ``None`` on failure."""
        tol, max_iter, modified = newton
        forces, M, par = self.forces, self.M, self.alpha
        t1 = state.t + h
        qdd1 = state.qdd.copy() if guess is None else guess.copy()
        u1 = displacement(
            par, h, state.u, state.v, state.a, algorithmic_acceleration(par, state.a, state.qdd, qdd1)
        )
        c = iteration_scale(par, h)
        damped = self.problem.damped
        rate_scale = par.gamma / (par.beta * h)  # d v+/d u+ (material damping)
        if self.lu_h != h:
            self.lu = None
        previous = np.inf
        for it in range(1, max_iter + 1):
            v1 = (
                velocity(par, h, state.v, state.a, algorithmic_acceleration(par, state.a, state.qdd, qdd1))
                if damped
                else None
            )
            g, K = forces(u1, t1, self.lu is None or not modified, v1, rate_scale)
            r = M @ qdd1 - g
            if not np.all(np.isfinite(r)):
                return None
            if self.lu is None or not modified:
                assert K is not None
                S = (M + c * K).tocsc()
                try:
                    self.lu = _splu(S)
                except RuntimeError:
                    return None
                self.lu_h = h
            dqdd = -self.lu.solve(r)
            du = c * dqdd
            qdd1 += dqdd
            u1 += du
            change = float(np.abs(self.to_nets @ du).max())
            if not np.isfinite(change):
                return None
            if converged(change, previous, tol):
                break
            if refactorise(modified, it, change, previous):
                self.lu = None
            previous = change
        else:
            return None
        a1 = algorithmic_acceleration(par, state.a, state.qdd, qdd1)
        v1 = velocity(par, h, state.v, state.a, a1)
        return StepState(u1, v1, a1, qdd1, t1), it


class ConstrainedEngine(NumpyEngine):
    """The NumPy engine with quadratic constraints held by Lagrange multipliers, index 3
    (Arnold & Brüls 2007): ``M qdd+ + G(u+)^T lambda+ = g(u+, t+)``, ``g_c(u+) = 0`` at
    ``t_{n+1}`` exactly. Newton on ``(qdd+, lambda+)`` with the scaled iteration matrix
    ``[[M + c (K + sum lambda_i H_i), G^T], [G, 0]]`` and residual
    ``[M qdd - g + G^T lambda, g_c / c]`` (``c`` of :func:`.alpha.iteration_scale`), SuperLU
    of the sparse saddle-point matrix, reused (modified Newton) like the plain engine's.
    Converged when the correction passes the Newton test *and* every constraint holds to
    :data:`bezbeam.vocabulary.CONSTRAINT_TOL` (relative to its scale). ``multipliers``
    are those of the last step (the start of the next Newton iteration)."""

    def __init__(self, problem: Problem, alpha: AlphaParameters, note: str | None = None) -> None:
        super().__init__(problem, alpha, note)
        self.quad = problem.quadratic
        self.multipliers = np.zeros(self.quad.count)

    def step(
        self, state: StepState, h: float, newton: Newton, guess: np.ndarray | None
    ) -> tuple[StepState, int] | None:
        from ...vocabulary import CONSTRAINT_TOL

        tol, max_iter, modified = newton
        forces, M, par, quad, p = self.forces, self.M, self.alpha, self.quad, self.problem
        n = M.shape[0]
        t1 = state.t + h
        qdd1 = state.qdd.copy() if guess is None else guess.copy()
        lam = self.multipliers.copy()
        u1 = displacement(
            par, h, state.u, state.v, state.a, algorithmic_acceleration(par, state.a, state.qdd, qdd1)
        )
        c = iteration_scale(par, h)
        damped = p.damped
        rate_scale = par.gamma / (par.beta * h)
        if self.lu_h != h:
            self.lu = None
        previous = np.inf
        G = None
        for it in range(1, max_iter + 1):
            v1 = (
                velocity(par, h, state.v, state.a, algorithmic_acceleration(par, state.a, state.qdd, qdd1))
                if damped
                else None
            )
            refactor = self.lu is None or not modified
            g, K = forces(u1, t1, refactor, v1, rate_scale)
            q1 = p.expand(u1, t1)
            G = quad.gradient(q1)
            r = np.concatenate([M @ qdd1 - g + G.T @ lam, quad.value(q1) / c])
            if not np.all(np.isfinite(r)):
                return None
            if refactor:
                assert K is not None
                S = sp.bmat([[M + c * (K + quad.hessian(lam)), G.T], [G, None]], format="csc")
                try:
                    self.lu = _splu(S)
                except RuntimeError:
                    return None
                self.lu_h = h
            assert self.lu is not None
            x = -self.lu.solve(r)
            dqdd = x[:n]
            lam += x[n:]
            du = c * dqdd
            qdd1 += dqdd
            u1 += du
            change = float(np.abs(self.to_nets @ du).max())
            if not np.isfinite(change):
                return None
            if converged(change, previous, tol) and quad.error(p.expand(u1, t1)) <= CONSTRAINT_TOL:
                break
            if refactorise(modified, it, change, previous):
                self.lu = None
            previous = max(change, 1e-300)
        else:
            return None
        self.multipliers = lam
        a1 = algorithmic_acceleration(par, state.a, state.qdd, qdd1)
        v1 = velocity(par, h, state.v, state.a, a1)
        return StepState(u1, v1, a1, qdd1, t1), it


def numpy_engine(problem: Problem, alpha: AlphaParameters, note: str | None = None) -> NumpyEngine:
    """The NumPy engine of ``problem``: with multipliers when it has quadratic constraints."""
    if problem.quadratic.count:
        return ConstrainedEngine(problem, alpha, note)
    return NumpyEngine(problem, alpha, note)


def _splu(S: sp.csc_matrix) -> spla.SuperLU:
    """SuperLU of ``S``; scipy.sparse.linalg imported here, not with the module: a run on
    the compiled engine imports this module but never factorises here."""
    from scipy.sparse.linalg import splu

    return splu(S)
