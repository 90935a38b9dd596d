"""The generalized-alpha method itself, once for both engines.

Generalized-alpha (Chung & Hulbert 1993) in the form of Arnold & Brüls (2007):
equilibrium is enforced at ``t_{n+1}`` and the algorithmic acceleration ``a``
carries the alpha averaging,

    q+ = q + h v + h^2 (1/2 - beta) a + h^2 beta a+
    v+ = v + h (1 - gamma) a + h gamma a+
    (1 - alpha_m) a+ + alpha_m a = (1 - alpha_f) qdd+ + alpha_f qdd
    M qdd+ = f(q+, t+) - Q(q+)

with ``alpha_m = (2 rho - 1)/(rho + 1)``, ``alpha_f = rho/(rho + 1)``,
``gamma = 1/2 + alpha_f - alpha_m``, ``beta = (gamma + 1/2)^2 / 4``: second order,
unconditionally stable, high-frequency damping set by ``rho_inf``.

Here are the parameters, the state a step carries, the Newton settings, and what
both engines compute the same way: the predictor (:func:`algorithmic_acceleration`
and :func:`displacement` of Newton's starting acceleration), the corrector (the same
and :func:`velocity` of the converged one), the scale of the tangent in the iteration
matrix, the Newton convergence test and the rule that refactorises that matrix. The
functions are plain Python on floats and arrays, none calling another: the NumPy
engine calls them, and the compiled engine's kernels compile these very functions
with numba (``njit(alpha.converged)``), so each formula is written once. Nothing here
imports numba or SciPy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

REFACTOR_RATIO = 0.25
"""Modified Newton refactorises when a correction exceeds this fraction of the one before."""


class AlphaParameters(NamedTuple):
    """Generalized-alpha coefficients (a named tuple: the compiled kernels take it as is)."""

    alpha_m: float
    alpha_f: float
    gamma: float
    beta: float

    @classmethod
    def from_rho(cls, rho_inf: float) -> AlphaParameters:
        """The coefficients for a spectral radius at infinity ``rho_inf`` in [0, 1]."""
        if not 0.0 <= rho_inf <= 1.0:
            raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf}")
        am = (2 * rho_inf - 1) / (rho_inf + 1)
        af = rho_inf / (rho_inf + 1)
        gamma = 0.5 + af - am
        return cls(float(am), float(af), float(gamma), float(0.25 * (gamma + 0.5) ** 2))


class StepState(NamedTuple):
    """What a step carries on the free coordinates: ``u``, ``v``, the algorithmic
    acceleration ``a``, the acceleration ``qdd``, and the time ``t``."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    qdd: np.ndarray
    t: float


class Newton(NamedTuple):
    """Newton settings of a step: absolute tolerance on the control nets, iterations, modified."""

    tol: float
    max_iter: int
    modified: bool


def iteration_scale(par: AlphaParameters, h: float) -> float:
    """``c = d u+ / d qdd+``: the iteration matrix is ``M + c K_T``."""
    return (1 - par.alpha_f) / (1 - par.alpha_m) * par.beta * h * h


def algorithmic_acceleration(
    par: AlphaParameters, a: np.ndarray, qdd: np.ndarray, qdd1: np.ndarray
) -> np.ndarray:
    """``a+`` of the acceleration ``qdd1`` from ``(1 - alpha_m) a+ + alpha_m a = (1 - alpha_f) qdd+ + alpha_f qdd``."""
    return (par.alpha_f * qdd + (1 - par.alpha_f) * qdd1 - par.alpha_m * a) / (1 - par.alpha_m)


def displacement(
    par: AlphaParameters, h: float, u: np.ndarray, v: np.ndarray, a: np.ndarray, a1: np.ndarray
) -> np.ndarray:
    """``u+`` of ``a+ = a1`` (the predictor, from Newton's starting acceleration)."""
    return u + h * v + h * h * ((0.5 - par.beta) * a + par.beta * a1)


def velocity(par: AlphaParameters, h: float, v: np.ndarray, a: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """``v+`` of ``a+ = a1`` (the corrector, from the converged acceleration)."""
    return v + h * ((1 - par.gamma) * a + par.gamma * a1)


def converged(change: float, previous: float, tol: float) -> bool:
    """Newton has converged when the error left after a correction ``change`` is below
    ``tol``: from the second iteration on (``previous`` finite) it is estimated from
    the contraction ``theta = change/previous`` as ``theta/(1 - theta) change``
    (Hairer & Wanner, Solving ODEs II, IV.8), on the first by ``change`` itself."""
    if change <= tol:
        return True
    if not math.isfinite(previous):
        return False
    theta = change / previous
    return theta < 1.0 and theta / (1.0 - theta) * change <= tol


def refactorise(modified: bool, iteration: int, change: float, previous: float) -> bool:
    """Modified Newton drops the factors when the iteration contracts too slowly
    (after a correction of iteration ``iteration`` that did not converge)."""
    return modified and iteration > 1 and change > REFACTOR_RATIO * previous
