"""bezbeam against Exudyn on the flexible pendulum, side by side in one process.

    .venv/bin/python benchmarks/vs_exudyn.py [--elements 8 64 256] [--repeat 3] [--t-end 1.0]
    .venv/bin/python benchmarks/vs_exudyn.py --range --no-cable    # N = 8, 16, ..., 4096

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 2.

The pendulum of DESIGN.md (samples/pendulum.toml: L = 1.2 m, h = 9 mm, b = 0.2 m,
E = 0.7 MPa, rho = 5540 kg/m^3, pinned, released horizontally under gravity),
generalized-alpha with rho_inf = 0.8, dt = 1e-3, t_end = 1 s, modified Newton. For each N
the cases alternate (bezbeam Bézier, ANCF, Exudyn GE, cable, then again: a change of the
machine's load falls on all of them), ``--repeat`` rounds, and the median time per step is
printed, in CPU time of this process (``time.process_time``: on a machine shared with
other jobs it moves less than the wall time; ``--wall`` prints wall time):

- bezbeam, structural shear beam, Bézier and ANCF element, compiled engine (the default,
  ``engine = "auto"``), as ``bezbeam run`` steps (see ``bezbeam_run``): the engine's
  set-up (``make_engine``) and the whole ``generalized_alpha_blocks`` generator (initial
  accelerations, every step, a block's columns), the tip of every 10th step read from
  each block by one ``Problem.positions_of``;
- Exudyn (benchmarks/exudyn_pendulum.py): ObjectBeamGeometricallyExact2D (the shear
  deformable 2D beam) and, for orientation, ObjectANCFCable2D; SolveDynamic (its set-up,
  initial accelerations, every step), EigenSparse, modified Newton, the tip stored in
  memory every 10 steps.

The ratio column is bezbeam (the slower of its two elements) / Exudyn GE. ``--range`` runs N = 8, 16, ...,
4096; from N = 512 on the runs are shorter (``t_end * 256 / N``, at least 0.1 s, see
``t_end_for``), the same for both codes. Exudyn's Newton keeps its default absolute
tolerance (1e-10) where SolveDynamic succeeds with it; where it stalls (N = 4096: it fails
with 1e-8 too) the first of ``TOLERANCES`` that works is used and printed. Also printed:
the numba kernels' compile time into an empty cache and their load time from a warm
cache (each in a fresh process), and both codes' Newton iterations per step and the tip
at t_end.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

SAMPLE = HERE.parent / "samples" / "pendulum.toml"

WARM = (
    "import time; t = time.perf_counter();"
    "from bezbeam.io.scenario import read_scenario; from bezbeam.study.build import build_problem;"
    "from bezbeam.solver.dynamics import generalized_alpha;"
    f"p = build_problem(read_scenario({str(SAMPLE)!r}).with_overrides(elements=2));"
    "t1 = time.perf_counter();"
    "list(generalized_alpha(p, 2e-3, 1e-3, engine='compiled'));"
    "print(time.perf_counter() - t1)"
)


def kernel_start_up() -> tuple[float, float]:
    """Seconds to compile the kernels into an empty cache, and to load them from it."""
    with tempfile.TemporaryDirectory(prefix="bezbeam-numba-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        times = []
        for _ in range(2):
            out = subprocess.run(
                [sys.executable, "-c", WARM], env=env, capture_output=True, text=True, check=True
            )
            times.append(float(out.stdout.split()[-1]))
    return times[0], times[1]


RANGE = (8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096)


def t_end_for(elements: int, t_end: float) -> float:
    """The simulated time at ``elements``: ``t_end`` up to 256 elements, then
    ``t_end * 256 / elements`` (to 0.01 s, at least 0.1 s): a run costs about the same."""
    if elements <= 256:
        return t_end
    return max(0.1, round(t_end * 256 / elements, 2))


def bezbeam_run(elements: int, element: str, t_end: float, dt: float = 1e-3, every: int = 10) -> dict:
    """One bezbeam run as ``bezbeam run`` does it: µs per step (wall and CPU), Newton
    iterations per step, the tip every ``every`` steps (``tips``) and at t_end.

    Timed, from the engine's set-up to the last state: ``make_engine`` (the layout, the
    engine's arrays), then ``generalized_alpha_blocks`` (initial acceleration, the
    engine's runs of up to ``run_steps`` steps, each block's columns: no state objects) and, per block,
    the tip of its states at a multiple of ``every`` steps by one
    ``Problem.positions_of`` (the solve loop's call, on those rows only: the same
    samples as Exudyn's, which stores the tip every 10 steps); Newton iterations summed
    over the blocks' ``iterations``. Not timed: the scenario and the problem (``build_problem``)."""
    from bezbeam.io.scenario import read_scenario
    from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha_blocks, make_engine
    from bezbeam.study.build import build_problem

    problem = build_problem(read_scenario(SAMPLE).with_overrides(element=element, elements=elements))
    sensors = problem.sensors
    tips = []
    iterations = 0
    start, cpu = time.perf_counter(), time.process_time()
    engine = make_engine(problem, alpha=AlphaParameters.from_rho(0.8))
    for block in generalized_alpha_blocks(problem, t_end, dt, rho_inf=0.8, engine=engine):
        iterations += sum(block.iterations)
        due = -block.step[0] % every  # the block's first state at a multiple of every (steps count up by 1)
        if due < len(block):
            tips.append(problem.positions_of(block.q[due::every], sensors)[:, 0])
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    steps = block.step[-1]
    return {
        "us_per_step": wall / steps * 1e6,
        "cpu_us_per_step": cpu / steps * 1e6,
        "iterations": iterations / steps,
        "tips": np.concatenate(tips),
        "tip": problem.positions_of(block.q[-1:], sensors)[0, 0],
        "engine": engine.name,
    }


TOLERANCES = (None, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4)
"""Exudyn's Newton absolute tolerances tried in turn (None: its default, 1e-10): on the
finest meshes its default stalls (SolveDynamic fails at N = 4096, as do 1e-9 and 1e-8)."""
_tolerance: dict[tuple[int, str], float | None] = {}


def exudyn_run(elements: int, element: str, t_end: float) -> dict:
    """One Exudyn run, with the first of ``TOLERANCES`` at which SolveDynamic succeeds for
    this mesh (found once, then kept)."""
    import contextlib
    import io

    import exudyn_pendulum as ex

    key = (elements, element)
    tolerances = [_tolerance[key]] if key in _tolerance else list(TOLERANCES)
    for tol in tolerances:
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                r = ex.run(
                    elements,
                    element,
                    dt=1e-3,
                    t_end=t_end,
                    rho_inf=0.8,
                    output_every=10,
                    absolute_tolerance=tol,
                )
        except Exception as exc:  # exudyn's SolverError: SolveDynamic terminated
            if tol is tolerances[-1]:
                raise RuntimeError(f"Exudyn failed at N = {elements} with every tolerance") from exc
            continue
        _tolerance[key] = tol
        break
    its = r["newton_iterations"]
    return {
        "us_per_step": r["us_per_step"],
        "cpu_us_per_step": r["cpu_us_per_step"],
        "iterations": its / r["steps"] if its is not None else float("nan"),
        "tip": r["tip"][-1],
        "tolerance": tol,
    }


def interleaved(cases: dict, repeat: int, key: str) -> dict:
    """``repeat`` rounds of every case in turn (``cases[name] = (fn, args)``); per case the
    last run's dict with ``key`` (µs per step) the median over the rounds."""
    runs: dict[str, list[dict]] = {name: [] for name in cases}
    for _ in range(repeat):
        for name, (fn, args) in cases.items():
            runs[name].append(fn(*args))
    out = {}
    for name, results in runs.items():
        out[name] = dict(results[-1])
        out[name]["us"] = statistics.median(r[key] for r in results)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--range", action="store_true", help=f"N = {', '.join(map(str, RANGE))}")
    parser.add_argument("--repeat", type=int, default=3, help="runs per case; the median is printed")
    parser.add_argument("--t-end", type=float, default=1.0, help="simulated time up to N = 256")
    parser.add_argument("--no-cable", action="store_true", help="skip Exudyn's ANCF cable element")
    parser.add_argument("--no-ancf", action="store_true", help="skip bezbeam's ANCF element")
    parser.add_argument("--wall", action="store_true", help="wall time instead of CPU time")
    parser.add_argument("--no-start-up", action="store_true", help="skip the kernels' compile and load times")
    args = parser.parse_args()
    try:
        import exudyn_pendulum as ex

        ex.exudyn()
    except RuntimeError as exc:
        print(f"vs_exudyn: {exc}", file=sys.stderr)
        return 2
    if not args.no_start_up:
        cold, warm = kernel_start_up()
        print(f"numba kernels: compile into an empty cache {cold:.1f} s, load from the cache {warm:.2f} s")
    key = "us_per_step" if args.wall else "cpu_us_per_step"
    clock = "wall" if args.wall else "CPU"
    print(
        f"Exudyn {ex.exudyn().__version__} ({ex.exudyn_module()}); dt = 1e-3, rho_inf = 0.8,"
        f" {clock} time per step, median of {args.repeat}, cases interleaved"
    )
    bezbeam_run(4, "bezier", 0.01)  # load the kernels before timing
    header = (
        f"{'N':>5} {'t_end':>5} {'bezier us':>10} {'ancf us':>10} {'Exudyn GE':>10} {'ratio':>6}"
        f" {'cable':>8}  Newton/step b|a|GE   tip y at t_end b | GE"
    )
    print(header)
    for n in RANGE if args.range else args.elements:
        t_end = t_end_for(n, args.t_end)
        cases = {"bez": (bezbeam_run, (n, "bezier", t_end))}
        if not args.no_ancf:
            cases["anc"] = (bezbeam_run, (n, "ancf", t_end))
        cases["ge"] = (exudyn_run, (n, "ge", t_end))
        if not args.no_cable:
            cases["cable"] = (exudyn_run, (n, "cable", t_end))
        r = interleaved(cases, args.repeat, key)
        bez, ge = r["bez"], r["ge"]
        anc = r.get("anc")
        slower = max(bez["us"], anc["us"]) if anc else bez["us"]
        ratio = slower / ge["us"]
        cable_us = f"{r['cable']['us']:8.1f}" if "cable" in r else f"{'-':>8}"
        anc_us = f"{anc['us']:>10.1f}" if anc else f"{'-':>10}"
        anc_its = f"{anc['iterations']:.2f}" if anc else "-"
        print(
            f"{n:>5} {t_end:>5g} {bez['us']:>10.1f} {anc_us} {ge['us']:>10.1f}"
            f" {ratio:>6.2f} {cable_us}  {bez['iterations']:.2f}|{anc_its}|{ge['iterations']:.2f}"
            f"   {bez['tip'][1]:+.5f} | {ge['tip'][1]:+.5f}"
            + ("" if ge["tolerance"] is None else f"  (Exudyn's absoluteTolerance {ge['tolerance']:g})"),
            flush=True,
        )
        assert bez["engine"] == "compiled" and (anc is None or anc["engine"] == "compiled")
    return 0


if __name__ == "__main__":
    sys.exit(main())
