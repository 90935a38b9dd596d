"""The compiled engine: the generalized-alpha step of :mod:`bezbeam.solver.dynamics` in numba.

The NumPy engine spends nearly all of a small problem's step in Python overhead (tens
of array operations and a SuperLU call per Newton iteration) and, on large ones, in
assembling and factorising a general sparse matrix. This engine runs the whole Newton
iteration of a step, and of up to 64 steps in a row, in one compiled call
(:func:`.kernels.ga_run`, asked by the integrator for the steps ahead): element forces
and tangents point by point, a direct scatter into a banded matrix (a beam numbered
node by node has half-bandwidth 11), and a banded ``L D L^T`` factorisation without
pivoting (``M/c + K_T`` is symmetric and dominated by the mass term at the step sizes
the integrator uses; a zero or non-finite pivot fails the step, which the integrator
then halves like a failed Newton iteration).

It covers what the NumPy engine does for the structural model with its default
bending (``curvature = "mean"``, no ``axial_stabilization``), supports, joints and
linear constraints (any elimination ``q = q_p + Z u``: the coordinates a joint
eliminates are combinations of free ones; the free coordinates are renumbered by
reversed Cuthill-McKee when that narrows the band, e.g. for frames; prescribed support
motion, whose ``h(t)`` the engine writes into the element map's fixed values, the
expansion and the moments' directors before each step, with ``-Z^T M h''`` added to
the external force: :mod:`bezbeam.solver.drives`), and gravity, point
forces and point moments with any time function (a moment's force depends on the
configuration: the kernel evaluates it and its load stiffness in the Newton iteration,
with :func:`bezbeam.solver.loads.moment_terms`, the NumPy engine's formula), rigid
bodies with their joints, drives and torques, and spring-dampers (translational, and
rotational at revolute joints: :func:`.kernels.spring_loads`, the formulas of
:class:`bezbeam.solver.springs.SpringForces`, their blocks entering the symmetric
banded matrix by their symmetric parts). The
continuum model, ``curvature = "gauss"``, ``axial_stabilization`` and matrices whose
band stays wider than :data:`.layout.MAX_BANDWIDTH` run on the NumPy engine:
:func:`.layout.plan` says why.
Both engines take the same Newton path; the tests hold their states equal to round-off.

The modules, each importing only those before it:

- :mod:`.layout`: whether the engine covers a problem, the element vectors and the
  banded numbering (NumPy and SciPy only: deciding never loads numba);
- :mod:`.kernels`: the numba kernels and the named tuples of arrays they take (the
  generalized-alpha formulas they compile from :mod:`bezbeam.solver.dynamics.alpha`);
- :mod:`.model`: the structural model's element forces on the kernels;
- :mod:`.stepper`: the engine (:class:`.stepper.CompiledEngine`).

numba compiles the kernels on first use (``cache=True``) into ``NUMBA_CACHE_DIR``,
set by :mod:`.kernels` to :func:`cache_dir` when the user has not chosen one, so an
installed package never writes beside its sources.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    """Where numba keeps the compiled kernels: ``$NUMBA_CACHE_DIR`` if set, else
    ``$BEZBEAM_CACHE_DIR/numba`` or ``~/.cache/bezbeam/numba``."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    base = os.environ.get("BEZBEAM_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "bezbeam")
    return Path(base) / "numba"
