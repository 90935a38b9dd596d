"""Static equilibrium: Newton with load steps, damped corrections and step cutting."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .problem import Problem

# Static loads are the full loads times the load factor; time functions are read at t = 1
# (a ramp over the default duration is then complete). Support motions likewise: their
# values at t = 1 times the load factor (bezbeam.solver.drives).
STATIC_TIME = 1.0


@dataclass(frozen=True)
class StaticState:
    """A converged load step."""

    factor: float
    q: np.ndarray
    iterations: int
    residual: float


def newton(
    problem: Problem,
    u: np.ndarray,
    factor: float,
    rtol: float = 1e-10,
    max_iter: int = 25,
    t: float = STATIC_TIME,
) -> tuple[np.ndarray, int, float]:
    """Full Newton iterations from ``u`` at load ``factor`` (time functions and drives at ``t``).

    Converged when the residual falls below ``rtol`` times the load norm, or when
    the correction is below ``1e-10`` of this step's displacement (or at round-off
    of the coordinates) with a residual below the first one or at the round-off floor
    of the internal forces (:attr:`Problem.rest_residual`): the stiff axial terms of
    slender beams, and a small structure far from the origin, leave a floor on the
    residual that can exceed ``rtol`` times a small load. Corrections longer than a tenth of the beam are
    scaled down (a damped step). Raises ``SolverError`` when it does not converge.
    """
    if problem.quadratic.count:
        return newton_constrained(problem, u, factor, rtol, max_iter, t)
    size = float(problem.mesh.lengths.sum())
    u_start = u.copy()
    r, K, f_norm = problem.static_residual(u, factor, t)
    norm = first = np.linalg.norm(r)
    scale = max(f_norm, 1e-30)
    for it in range(1, max_iter + 1):
        if not np.isfinite(norm):
            break
        du = spla.spsolve(K, -r)
        if not np.all(np.isfinite(du)):
            raise SolverError(f"singular tangent at load factor {factor:g} (a mechanism: add supports?)")
        length = np.abs(du).max()
        if length > 0.1 * size:
            du *= 0.1 * size / length
        u = u + du
        r, K, f_norm = problem.static_residual(u, factor, t)
        norm = np.linalg.norm(r)
        scale = max(scale, f_norm)
        small_step = at_round_off(du, u, u_start, size)
        floor = max(float(first), 10.0 * problem.rest_residual)
        if norm <= rtol * scale or (small_step and norm < floor):
            return u, it, float(norm / scale)
    raise SolverError(f"Newton did not converge at load factor {factor:g} (residual {norm / scale:.3g})")


def at_round_off(du: np.ndarray, u: np.ndarray, u_start: np.ndarray, size: float) -> bool:
    """Whether a Newton correction ``du`` is at round-off: below ``1e-10`` of this load
    step's displacement or ``1e-13`` of the coordinates, or in every coordinate below
    ``1e-12`` of the structure's ``size`` (elements far shorter than their section, as
    in a drawing's finger joints, leave corrections of that order that no iteration
    reduces: ``tests/test_solver_static.py::test_a_tiny_load_step_converges_at_the_round_off_floor``)."""
    if np.linalg.norm(du) <= max(1e-10 * np.linalg.norm(u - u_start), 1e-13 * np.linalg.norm(u)):
        return True
    return bool(np.abs(du).max() <= 1e-12 * size)


def multipliers(G: sp.csr_matrix, r: np.ndarray) -> np.ndarray:
    """The multipliers that balance the residual ``r`` best: ``min |r + G^T lambda|``."""
    if not G.shape[0]:
        return np.zeros(0)
    return np.linalg.lstsq(G.T.toarray(), -r, rcond=None)[0]


def newton_constrained(
    problem: Problem, u: np.ndarray, factor: float, rtol: float, max_iter: int, t: float
) -> tuple[np.ndarray, int, float]:
    """:func:`newton` with the quadratic constraints of rigid bodies: Newton on
    ``(u, lambda)`` of ``r + G^T lambda = 0``, ``g(u) = 0`` with the matrix
    ``[[K + sum lambda_i H_i, G^T], [G, 0]]``, the multipliers started at those that
    balance the residual best (so a body hanging from a pivot has its stiffness
    ``lambda H`` from the first iteration). The same tests as :func:`newton`, and every
    constraint held to :data:`bezbeam.vocabulary.CONSTRAINT_TOL`."""
    from ..vocabulary import CONSTRAINT_TOL

    quad = problem.quadratic
    size = problem.size
    u_start = u.copy()

    def evaluate(u: np.ndarray) -> tuple[np.ndarray, sp.csc_matrix, float, sp.csr_matrix, np.ndarray]:
        r, K, f_norm = problem.static_residual(u, factor, t)
        q = problem.expand(u, t, factor)
        assert K is not None
        return r, K, f_norm, quad.gradient(q), q

    r, K, f_norm, G, q = evaluate(u)
    lam = multipliers(G, r)
    norm = first = float(np.linalg.norm(r + G.T @ lam))
    scale = max(f_norm, 1e-30)
    n = len(u)
    for it in range(1, max_iter + 1):
        if not np.isfinite(norm):
            break
        S = sp.bmat([[K + quad.hessian(lam), G.T], [G, None]], format="csc")
        x = spla.spsolve(S, -np.concatenate([r + G.T @ lam, quad.value(q)]))
        if not np.all(np.isfinite(x)):
            raise SolverError(f"singular tangent at load factor {factor:g} (a mechanism: add supports?)")
        du, dlam = x[:n], x[n:]
        length = np.abs(du).max()
        if length > 0.1 * size:
            du, dlam = du * (0.1 * size / length), dlam * (0.1 * size / length)
        u, lam = u + du, lam + dlam
        r, K, f_norm, G, q = evaluate(u)
        norm = float(np.linalg.norm(r + G.T @ lam))
        scale = max(scale, f_norm)
        held = quad.error(q) <= CONSTRAINT_TOL
        small_step = at_round_off(du, u, u_start, size)
        floor = max(first, 10.0 * problem.rest_residual)
        if held and (norm <= rtol * scale or (small_step and norm < floor)):
            return u, it, norm / scale
    raise SolverError(f"Newton did not converge at load factor {factor:g} (residual {norm / scale:.3g})")


def solve_static(
    problem: Problem,
    steps: int = 10,
    rtol: float = 1e-10,
    max_iter: int = 25,
    min_increment: float = 1e-4,
    t: float = STATIC_TIME,
) -> Iterator[StaticState]:
    """Yield the converged states of ``steps`` equal load increments up to factor 1.

    The loads' time functions and the support motions are read at ``t`` (a dynamic
    run that starts from equilibrium solves at ``t = 0``).

    A step whose Newton iteration fails is cut in half (down to ``min_increment``)
    and the increments grow back after success. On final failure ``SolverError``
    carries every converged state.
    """
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    elim = problem.elimination
    u = elim.reduce(problem.q0)
    factor, increment = 0.0, 1.0 / steps
    done: list[StaticState] = []
    while factor < 1.0 - 1e-14:
        target = factor + increment
        if target > 1.0 - 1e-9:
            target = 1.0
        try:
            u_new, its, res = newton(problem, u, target, rtol, max_iter, t)
        except SolverError as exc:
            increment *= 0.5
            if increment < min_increment:
                raise SolverError(
                    f"{exc}; gave up after cutting the load step to {increment:.2g}", done
                ) from exc
            continue
        u, factor = u_new, target
        state = StaticState(factor, problem.expand(u, t, factor), its, res)
        done.append(state)
        yield state
        increment = min(2 * increment, 1.0 / steps)
