"""Time integration of ``M q'' + Q(q) = f(q, t)`` on the free coordinates.

:func:`generalized_alpha` (the method: :mod:`.alpha`) runs its steps on an
:class:`Engine` that :func:`make_engine` builds once per run: the NumPy engine
(:mod:`.numpy_step`) or the compiled one (:mod:`.compiled`); :func:`solve_ivp_states`
(:mod:`.ivp`) is SciPy's Radau or BDF, for cross-checks. Both integrators are
generators of :class:`DynamicState` (:func:`generalized_alpha_blocks`: in the blocks
an engine run gives, :class:`StateBlock`).

The modules, each importing only those listed before it: :mod:`.alpha` (parameters,
states, the formulas both engines share), :mod:`.system` (reduced forces, initial
acceleration, :class:`DynamicState`), :mod:`.numpy_step`, :mod:`.ivp`,
:mod:`.compiled` (``layout``, ``kernels``, ``model``, ``stepper``), :mod:`.engines`
(the interface and the factory), :mod:`.integrator` (:func:`generalized_alpha`).
"""

from __future__ import annotations

from .alpha import AlphaParameters, Newton, StepState
from .engines import Engine, make_engine
from .integrator import StateBlock, generalized_alpha, generalized_alpha_blocks
from .ivp import solve_ivp_states
from .system import DynamicState, initial_acceleration

__all__ = [
    "AlphaParameters",
    "DynamicState",
    "Engine",
    "Newton",
    "StateBlock",
    "StepState",
    "generalized_alpha",
    "generalized_alpha_blocks",
    "initial_acceleration",
    "make_engine",
    "solve_ivp_states",
]
