"""The solve loop's own work a step: a run's solve against the integrator alone.

    .venv/bin/python benchmarks/solve_loop.py [--elements 8 64 256] [--repeat 8]

The flexible pendulum of samples/pendulum.toml (1 s, dt = 1e-3, energies every step)
in one process, its problem and engine built once: ``generalized_alpha_blocks`` listed
(the engine's steps and the integrator, in the blocks a run takes them in), then
:func:`bezbeam.study.run.run` into a
temporary folder without VTK and plot (sensors.csv with the energies, summary.json;
its ``wall_time_s``: the solve loop), alternately, ``--repeat`` times after one of
each to warm up. Prints the best of each and their difference per step: what the
solve loop does beyond the steps (sensor positions, energies, sensors.csv, the
recorder, the bend watch). Best times: the machine is shared.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bezbeam.io.scenario import read_scenario
from bezbeam.solver.dynamics import generalized_alpha_blocks
from bezbeam.study.run import run
from bezbeam.study.simulate import prepare

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"


def measure(elements: int, repeat: int) -> tuple[float, float, int]:
    """Best integrator time, best solve-loop time (s) and the steps."""
    scenario = read_scenario(SAMPLE).with_overrides(elements=elements, vtk=False, plot=False)
    setup = prepare(scenario)
    loops, steps = [], []
    with tempfile.TemporaryDirectory(prefix="bezbeam-solve-loop-") as out:
        for _ in range(repeat + 1):
            start = time.perf_counter()
            blocks = list(
                generalized_alpha_blocks(
                    setup.problem, scenario.t_end, scenario.dt, scenario.rho_inf, engine=setup.stepper
                )
            )
            steps.append(time.perf_counter() - start)
            loops.append(run(scenario, out).summary["wall_time_s"])
    return min(steps[1:]), min(loops[1:]), sum(len(block) for block in blocks) - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--repeat", type=int, default=8)
    args = parser.parse_args()
    print(f"{'N':>5} {'integrator s':>13} {'solve loop s':>13} {'loop - integrator µs/step':>26}")
    for n in args.elements:
        steps, loop, count = measure(n, args.repeat)
        print(f"{n:5d} {steps:13.4f} {loop:13.4f} {(loop - steps) / count * 1e6:26.1f}")


if __name__ == "__main__":
    main()
