"""How long a run's set-up and solve will take, announced before long work starts.

A cost model linear in the number of elements ``N``, ``a + b N`` seconds for each unit
of work, calibrated on the development machine by ``benchmarks/cost_model.py`` (the
constants ``COST_*`` of :mod:`bezbeam.vocabulary`): the set-up (``COST_SETUP_S``), a
time step (``COST_STEP_S[engine]``), a static load step (``COST_STATIC_STEP_S``), a
mode (``COST_MODE_S``); the import of a CAD file, ``a + b M`` seconds for a file of
``M`` MB by reader (``COST_IMPORT_S``). Work estimated at ``ANNOUNCE_S`` or more is
announced in one line on stderr (``bezbeam: 8,000 elements, 1,000,000 time steps: about
1 s of set-up and 27 h of solving``; ``bezbeam: big.dxf, 30 MB: about 40 s of import``)
before it starts; ``--quiet`` suppresses it. An estimate, not a promise: Newton
iterations, step cuts, the entities a drawing holds, a cold numba cache and the machine
change it.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import vocabulary as V


@dataclass(frozen=True, eq=False, repr=False)  # read, never compared or printed: no __eq__,
class Estimate:  # __hash__, __repr__ made (each costs the import ~0.06 ms)
    """Elements, solver steps (time steps, load steps or modes) and the estimated seconds
    of set-up and of solving."""

    elements: int
    steps: int
    unit: str
    setup_s: float
    solve_s: float

    @property
    def total_s(self) -> float:
        return self.setup_s + self.solve_s

    def text(self) -> str:
        """``8,000 elements, 1,000,000 time steps: about 1 s of set-up and 27 h of solving``."""
        return (
            f"{self.elements:,} elements, {self.steps:,} {self.unit}: about {duration(self.setup_s)}"
            f" of set-up and {duration(self.solve_s)} of solving"
        )


def duration(seconds: float) -> str:
    """``40 s``, ``12 min``, ``3.5 h``, ``2 days``: two significant figures at most."""
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{_round(seconds / size)} {unit}"
    return f"{_round(max(seconds, 1.0))} s"


def _round(x: float) -> str:
    return f"{x:.0f}" if x >= 10 else f"{x:.2g}"


def elements_of(sc: Any) -> int:
    """The elements ``sc`` will be meshed with (``mesh.elements``, else the bound of
    ``mesh.max_length`` the limits check, else one a cubic segment)."""
    segments = sum((len(c) - 1) // 3 for c in sc.curves)
    if sc.elements is not None:
        return max(int(sc.elements), segments)
    if sc.max_length is not None:
        polygon = sum(
            float(np.linalg.norm(np.diff(np.asarray(c, dtype=float), axis=0), axis=1).sum())
            for c in sc.curves
        )
        return int(segments + polygon / sc.max_length)
    return max(segments, 1)


def estimate(sc: Any) -> Estimate:
    """The cost model's estimate for the scenario ``sc`` (a parsed, checked scenario)."""
    n = elements_of(sc)
    if sc.analysis == "dynamic":
        steps, unit = math.ceil(sc.t_end / sc.dt - 1e-9), "time steps"
        engine = "numpy" if sc.engine == "numpy" or sc.integrator != "generalized-alpha" else "compiled"
        per_step = V.COST_STEP_S[engine]
    elif sc.analysis == "static":
        steps, unit, per_step = int(sc.steps), "load steps", V.COST_STATIC_STEP_S
    else:
        steps, unit, per_step = int(sc.count), "modes", V.COST_MODE_S
    return Estimate(n, steps, unit, _cost(V.COST_SETUP_S, n), _cost(per_step, n) * steps)


def _cost(ab: tuple[float, float], n: float) -> float:
    return ab[0] + ab[1] * n


def announcement(sc: Any) -> str | None:
    """The line to print before a run's long work (``None`` if the estimate is under
    ``ANNOUNCE_S``)."""
    e = estimate(sc)
    return f"bezbeam: {e.text()}" if e.total_s >= V.ANNOUNCE_S else None


def sweep_announcement(scenarios: list[Any], workers: int) -> str | None:
    """The line to print before a sweep's cases run on ``workers`` workers (``None`` if
    the estimate is under ``ANNOUNCE_S``): the cases' sum over the workers, and the
    largest case."""
    estimates = [estimate(sc) for sc in scenarios]
    if not estimates:
        return None
    total = sum(e.total_s for e in estimates) / max(workers, 1)
    if total < V.ANNOUNCE_S:
        return None
    largest = max(estimates, key=lambda e: e.total_s)
    return (
        f"bezbeam: {len(estimates):,} cases on {workers} worker{'s' if workers != 1 else ''}:"
        f" about {duration(total)} in all (the largest: {largest.text()})"
    )


def import_seconds(path: str | os.PathLike[str]) -> float | None:
    """The cost model's seconds for ``bezbeam import`` of the CAD file ``path``, from its
    size (``None`` where there is no estimate: an unknown suffix, a file that cannot be
    stat'ed or is not a regular file; the import then says what is wrong)."""
    from ..io.cad import READERS

    reader = READERS.get(Path(path).suffix.lower())
    try:
        info = os.stat(path)
    except (OSError, ValueError):
        return None
    if reader is None or not stat.S_ISREG(info.st_mode):
        return None
    return _cost(V.COST_IMPORT_S[reader], info.st_size / 2**20)


def import_announcement(path: str | os.PathLike[str]) -> str | None:
    """The line to print before ``bezbeam import`` reads ``path`` (``None`` if the
    estimate is under ``ANNOUNCE_S``): ``bezbeam: big.dxf, 30 MB: about 40 s of import``."""
    seconds = import_seconds(path)
    if seconds is None or seconds < V.ANNOUNCE_S:
        return None
    size = os.stat(path).st_size / 2**20
    return f"bezbeam: {Path(path).name}, {size:.2g} MB: about {duration(seconds)} of import"
