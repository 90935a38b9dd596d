"""The engine interface of a generalized-alpha run, and the factory that picks one.

Two engines implement a step: :class:`.numpy_step.NumpyEngine` (SciPy, any problem)
and :class:`.compiled.stepper.CompiledEngine` (numba, the structural model and what
:func:`.compiled.layout.plan` accepts). An engine belongs to one problem and one
set of :class:`.alpha.AlphaParameters`; it holds everything computed once for them,
and the matrix factors of the run.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ...vocabulary import ENGINE, ENGINES, RHO_INF
from ..problem import Problem
from .alpha import AlphaParameters, Newton, StepState
from .compiled.layout import plan


class Engine(Protocol):
    """What :func:`bezbeam.solver.dynamics.generalized_alpha` asks of an engine."""

    name: str
    """``"compiled"`` or ``"numpy"``."""
    note: str | None
    """Why ``auto`` fell back to the NumPy engine (else ``None``)."""
    problem: Problem
    alpha: AlphaParameters

    def step(
        self, state: StepState, h: float, newton: Newton, guess: np.ndarray | None
    ) -> tuple[StepState, int] | None:
        """One step from ``state`` to ``t + h``, Newton from the acceleration ``guess``
        (``None``: the last one): ``(state, iterations)``, ``None`` if Newton failed."""
        ...

    def full(
        self, u: np.ndarray, v: np.ndarray, qdd: np.ndarray, t: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Full ``q, v, qdd`` of a free state at time ``t`` (drives included)."""
        ...

    def invalidate(self) -> None:
        """Drop the matrix factors (the next step refactorises)."""
        ...

    def solve_mass(self, b: np.ndarray) -> np.ndarray:
        """``M_free^-1 b`` on the free coordinates (the consistent initial acceleration,
        :func:`.system.initial_acceleration`); the mass matrix is factorised once."""
        ...

    def strain_energy(self, q: np.ndarray) -> float:
        """Strain energy at the full coordinates ``q``."""
        ...

    def strain_energies(self, qs: np.ndarray) -> list[float]:
        """:meth:`strain_energy` of each row of ``qs`` (``(m, ndof)``)."""
        ...


def make_engine(problem: Problem, name: str = ENGINE, alpha: AlphaParameters | None = None) -> Engine:
    """The engine ``name`` (:data:`bezbeam.vocabulary.ENGINES`) for ``problem``.

    ``"auto"`` takes the compiled engine whenever it covers the problem, else the NumPy
    one with ``note`` saying why; ``"compiled"`` insists (``ValueError`` with the reason
    if it cannot). ``alpha`` defaults to :data:`bezbeam.vocabulary.RHO_INF`'s.
    Only a compiled engine loads numba.
    """
    if name not in ENGINES:
        raise ValueError(f"unknown engine {name!r}; use one of {ENGINES}")
    par = AlphaParameters.from_rho(RHO_INF) if alpha is None else alpha
    if name == "numpy":
        from .numpy_step import numpy_engine  # imported by the runs on it alone

        return numpy_engine(problem, par)
    found = plan(problem)
    if isinstance(found, str):
        if name == "compiled":
            raise ValueError(f"the compiled engine cannot run this problem: {found}")
        from .numpy_step import numpy_engine

        return numpy_engine(problem, par, note=found)
    try:
        from .compiled.stepper import CompiledEngine
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        raise RuntimeError(f"the compiled engine needs numba: {exc}") from None
    return CompiledEngine(problem, par, found)
