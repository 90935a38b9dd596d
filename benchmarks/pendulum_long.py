"""The flexible pendulum past 1.6 s: how far each element bends, in both codes.

    .venv/bin/python benchmarks/pendulum_long.py [--elements 16 32 64 128] [--t-end 3]
        [--bezbeam 16 32]

Issue 18 asks the pendulum sample (samples/pendulum.toml, 16 elements) to run to 5 s as
Exudyn's ObjectBeamGeometricallyExact2D does. This study measures what the discrete
solutions ask of an element after t = 1.6 s, where bezbeam's 16-element run stops:

- Exudyn, the GE beam of benchmarks/exudyn_pendulum.py on N elements (dt = 1e-3,
  rho_inf = 0.8, the benchmark's settings): after every step, the largest difference
  of the nodal rotation coordinate between the two ends of an element (its bend, in
  rad; the rotation is a coordinate and does not wrap), and the radius of curvature
  that bend means over the element (length / bend), against the section height
  (9 mm).
- bezbeam, the sample with N elements (the same dt and rho_inf): the same bend, the
  angle between the element's end directors (counted on past pi from step to step),
  after every step, and where the run stops.
- The tip of each Exudyn run against a finer Exudyn run (``--reference``), the largest
  distance between them in windows of time.

If the largest bend per element does not fall as the elements get shorter (a converged
solution bends an element in proportion to its length), the discrete solutions do not
resolve the motion there, whichever code runs them.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
SAMPLE = HERE.parent / "samples" / "pendulum.toml"
HEIGHT = 0.009
WINDOWS = (0.5, 1.0, 1.5, 1.6, 1.62, 1.65, 2.0, 2.5, 3.0, 4.0, 5.0)


def exudyn_bends(n: int, t_end: float) -> np.ndarray:
    """Rows (t, largest bend of an element, its index) after every step of Exudyn's run."""
    import exudyn_pendulum as ex

    exu = ex.exudyn()
    system, mbs, _, nodes, _ = ex.build(n, "ge")  # system owns mbs: keep it
    settings = ex.simulation_settings(1e-3, t_end, 0.8, 10)
    rows = []

    def after(mbs_, t):
        phi = [mbs_.GetNodeOutput(node, exu.OutputVariableType.Coordinates)[2] for node in nodes]
        bend = np.abs(np.diff(phi))
        rows.append((t, bend.max(), bend.argmax()))
        return True

    mbs.SetPreStepUserFunction(after)
    mbs.SolveDynamic(settings)
    return np.array(rows)


def bezbeam_bends(n: int, t_end: float) -> tuple[np.ndarray, str]:
    """Rows (t, largest bend of an element, its index) after every step, and the status."""
    from bezbeam.io.scenario import read_scenario
    from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
    from bezbeam.solver.elastic import director_angle_change
    from bezbeam.study.build import build_problem

    problem = build_problem(read_scenario(SAMPLE).with_overrides(elements=n))
    ends = problem.mesh.shapes(np.array([0.0, 1.0]), np.zeros(2)).Sy
    rows = []
    signed = None
    status = f"reached {t_end:g} s"
    try:
        engine = make_engine(problem, alpha=AlphaParameters.from_rho(0.8))
        for state in generalized_alpha(problem, t_end, 1e-3, rho_inf=0.8, engine=engine):
            d = np.einsum("eqi,eic->eqc", ends, problem.mesh.element_dofs(state.q))
            raw = director_angle_change(d[:, 0], d[:, 1])  # in (-pi, pi]: counted on past pi
            signed = raw if signed is None else signed + np.angle(np.exp(1j * (raw - signed)))
            rows.append((state.t, np.abs(signed).max(), np.abs(signed).argmax()))
    except Exception as error:  # the solver's failure: report where it stopped
        status = f"stopped: {str(error)[:90]}"
    return np.array(rows), status


def table(name: str, n: int, rows: np.ndarray, status: str, windows: list[float]) -> None:
    stopped = rows[-1, 0]
    cells = []
    for w in windows:
        bend = rows[rows[:, 0] <= w + 1e-9, 1].max()
        cells.append(f"{bend:.2f}" + ("*" if stopped < w - 1e-6 else ""))
    radius = 1.2 / n / rows[:, 1].max()
    print(f"| {name} | {n} | " + " | ".join(cells) + f" | {radius * 1e3:.1f} mm | {status} |", flush=True)


def tip_spread(elements: list[int], reference: int, t_end: float, windows: list[float]) -> None:
    """The largest tip distance of each Exudyn run to a finer one, window by window."""
    import exudyn_pendulum as ex

    fine = ex.run(reference, "ge", t_end=t_end, output_every=10)
    edges = [0.0, *windows]
    print(f"\nLargest tip distance (m) to Exudyn GE at {reference} elements, between the times:\n")
    print("| N | " + " | ".join(f"{a:g}-{b:g} s" for a, b in zip(edges, edges[1:])) + " |")
    print("|---|" + "---|" * len(windows))
    for n in elements:
        run = ex.run(n, "ge", t_end=t_end, output_every=10)
        gap = np.linalg.norm(run["tip"] - fine["tip"], axis=1)
        cells = [
            f"{gap[(run['t'] >= a - 1e-9) & (run['t'] <= b + 1e-9)].max():.3f}"
            for a, b in zip(edges, edges[1:])
        ]
        print(f"| {n} | " + " | ".join(cells) + " |", flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--elements", type=int, nargs="*", default=[16, 32, 64, 128], help="Exudyn's N")
    parser.add_argument("--bezbeam", type=int, nargs="*", default=[16, 32], help="bezbeam's N")
    parser.add_argument("--t-end", type=float, default=3.0)
    parser.add_argument(
        "--reference", type=int, default=256, help="Exudyn's N of the tip reference (0: none)"
    )
    args = parser.parse_args()
    print(
        "Largest bend of one element so far (rad) up to t (s); * = the run stopped before;"
        f" smallest radius = element length / largest bend (section height {HEIGHT * 1e3:g} mm)\n"
    )
    windows = [w for w in WINDOWS if w <= args.t_end + 1e-9]
    print("| code | N | " + " | ".join(f"t <= {w:g}" for w in windows) + " | smallest radius | run |")
    print("|---|---|" + "---|" * (len(windows) + 2))
    for n in args.elements:
        start = time.perf_counter()
        rows = exudyn_bends(n, args.t_end)
        table(
            "Exudyn GE", n, rows, f"reached {args.t_end:g} s ({time.perf_counter() - start:.0f} s)", windows
        )
    for n in args.bezbeam:
        rows, status = bezbeam_bends(n, args.t_end)
        table("bezbeam", n, rows, status, windows)
    if args.reference:
        spans = [w for w in (1.0, 1.6, 2.0, 3.0, 5.0) if w <= args.t_end + 1e-9]
        tip_spread(args.elements, args.reference, args.t_end, spans)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
