"""Calibrate the cost model of the announced estimates (``bezbeam.study.estimate``).

Measures, on this machine, for the pendulum sample meshed with N elements: the set-up
(``prepare``: meshing, assembly, the engine with its factorisation; numba's cache warm),
the time of a dynamic step of each engine (a run of the sample's settings: dt = 1e-3 s,
energies every step, the VTK series every 10 steps), of a static load step (the
pendulum clamped, E = 2e11 Pa: a few Newton iterations a step) and of a mode (``count``
modes of that cantilever), and fits ``seconds = a + b N`` (least squares, relative
errors). The constants ``COST_*`` in ``bezbeam/vocabulary.py`` are these fits, rounded
up; the N of each kind are where its runs stay short.

    PYTHONPATH=src python benchmarks/cost_model.py [setup step_compiled step_numpy static_step mode]
"""

from __future__ import annotations

import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from bezbeam.io.scenario import parse_scenario, read_scenario
from bezbeam.study.run import run
from bezbeam.study.simulate import prepare, solve

ROOT = Path(__file__).resolve().parents[1]
PENDULUM = ROOT / "samples" / "pendulum.toml"

SIZES = {
    "setup": [16, 1000, 4000, 8000],
    "step_compiled": [16, 1000, 4000, 8000],
    "step_numpy": [16, 250, 1000, 2000],
    "static_step": [16, 250, 1000],
    "mode": [16, 1000, 4000],
}


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def cantilever():
    doc = tomllib.loads(PENDULUM.read_text())
    doc["support"][0]["type"] = "clamp"
    doc["material"]["E"] = 2e11
    return parse_scenario(PENDULUM, doc)


def one(kind: str, n: int) -> float:
    """Seconds of one unit of ``kind`` (the set-up, a step, a mode) at ``n`` elements."""
    if kind == "setup":
        return timed(lambda: prepare(read_scenario(PENDULUM).with_overrides(elements=n)))[0]
    if kind.startswith("step_"):  # a run as the sample makes it: energies, VTK every 10 steps
        sc = read_scenario(PENDULUM).with_overrides(elements=n, engine=kind[5:], t_end=0.03, plot=False)
        with tempfile.TemporaryDirectory() as out:
            result = run(sc, out)
        assert result.solution is not None
        solution = result.solution
        seconds = solution.wall_time_s
        note = f"{solution.steps} steps, {solution.newton_iterations} iterations, files written"
    elif kind == "static_step":
        setup = prepare(cantilever().with_overrides(elements=n, analysis="static", steps=4))
        seconds, solution = timed(lambda: solve(setup))
        note = f"{solution.steps} steps, {solution.newton_iterations} iterations"
    else:
        sc = cantilever().with_overrides(elements=n, analysis="modes", count=20)
        seconds, solution = timed(lambda: solve(prepare(sc)))
        solution.steps, note = sc.count, f"{sc.count} modes"
    assert solution.status == "ok", solution.message
    print(f"  {kind:14s} {n:6d} elements: {seconds:8.3f} s ({note})", flush=True)
    return seconds / solution.steps


def main(kinds: list[str]) -> None:
    for kind in kinds:
        one(kind, 16)  # imports, the numba cache, first calls
    print("fit: seconds = a + b N")
    for kind in kinds:
        sizes = SIZES[kind]
        n = np.array(sizes, dtype=float)
        y = np.array([one(kind, int(m)) for m in sizes])
        A = np.stack([np.ones_like(n), n], axis=1) / y[:, None]
        a, b = np.linalg.lstsq(A, np.ones_like(y), rcond=None)[0]
        print(f"  {kind:14s} a = {a:.3e} s, b = {b:.3e} s per element", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(SIZES))
