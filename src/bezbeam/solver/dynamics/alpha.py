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
imports numba or SciPy. :class:`Named` is how the dynamics define their named tuples.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from typing import NamedTuple as Named
else:

    class _NamedType(type):
        """The metaclass of :class:`Named`: a subclass's class statement makes a
        :func:`collections.namedtuple`."""

        _OWN = frozenset({"__module__", "__qualname__", "__annotations__", "__doc__"})

        def __new__(mcls, name: str, bases: tuple[type, ...], ns: dict[str, Any]) -> type:
            if not bases:
                return super().__new__(mcls, name, bases, ns)
            fields = tuple(ns.get("__annotations__", {}))
            given = [f in ns for f in fields]
            if any(given[i] and not given[i + 1] for i in range(len(fields) - 1)):
                raise TypeError(f"{name}: a field without a default follows one with a default")
            cls = namedtuple(
                name, fields, defaults=[ns[f] for f in fields if f in ns], module=ns["__module__"]
            )
            cls.__qualname__ = ns.get("__qualname__", name)
            cls.__annotations__ = ns.get("__annotations__", {})
            if ns.get("__doc__"):
                cls.__doc__ = ns["__doc__"]
            for key, value in ns.items():
                if key not in fields and key not in mcls._OWN:
                    setattr(cls, key, value)
            return cls

    class Named(metaclass=_NamedType):
        """The base of a named tuple, as ``typing.NamedTuple`` (fields annotated, trailing
        ones with defaults, methods, docstrings; the type checker sees ``NamedTuple``):
        the class is the :func:`collections.namedtuple` that ``typing.NamedTuple`` makes,
        the same type for numba (which keys a named tuple's type by its class and reads
        its ``_fields``), without ``typing``'s check of every annotation (the dynamics'
        19, the compiled engine's arguments among them: 2.2 -> 1.3 ms at import)."""


REFACTOR_RATIO = 0.25
"""Modified Newton refactorises when a correction exceeds this fraction of the one before."""


class AlphaParameters(Named):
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


class StepState(Named):
    """What a step carries on the free coordinates: ``u``, ``v``, the algorithmic
    acceleration ``a``, the acceleration ``qdd``, and the time ``t``."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    qdd: np.ndarray
    t: float


class Newton(Named):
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
