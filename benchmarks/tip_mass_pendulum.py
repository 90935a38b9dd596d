"""A flexible pendulum with a tip mass: Exudyn's reference and bezbeam, side by side.

    .venv/bin/python benchmarks/tip_mass_pendulum.py [--elements 16 32 64 128 256 512]
                                                     [--dts 2e-3 1e-3 5e-4 2.5e-4] [--dt 1e-3]
                                                     [--t-end 1] [--element bezier] [--exudyn-only]
    .venv/bin/python benchmarks/tip_mass_pendulum.py --per-step [--elements 16] [--repeat 3]

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 1.
Until bezbeam reads ``[[mass]]`` (issue 14), its half prints "bezbeam cannot run this yet".

The problem (benchmarks/scenarios/tip_mass_pendulum.toml): the flexible pendulum of
samples/pendulum.toml (Berzeri & Shabana: L = 1.2 m, h = 0.009 m, b = 0.2 m, E = 0.7 MPa,
nu = 0.3, rho = 5540 kg/m^3, Cowper's k of a rectangle) with a point mass at its free end
of half the beam's mass, m = rho b h L / 2 = 5.983 kg (no rotary inertia); pinned at
x = 0, released from rest in the horizontal position under gravity (0, -9.81) m/s^2.

- Exudyn: ObjectBeamGeometricallyExact2D on N equal elements (as in
  benchmarks/exudyn_pendulum.py), the mass an ObjectRigidBody2D on the last node (sharing
  the beam's NodeRigidBody2D), gravity on the beam (LoadMassProportional per element) and on
  the mass (a LoadForceVector m g on the node); generalized-alpha, rho_inf = 0.8, full Newton
  with absoluteTolerance 1e-5 (tolerances 1e-5 to 1e-7, full or modified Newton: within 2e-9 m).
- bezbeam: ``bezbeam.simulate`` on the scenario with ``elements``, ``dt``, ``t_end``,
  ``element``, ``engine`` overridden; the sensor "end".

Printed: the tip position every 0.1 s at the finest N and dt of both codes; convergence in
N (at --dt) and dt (at the finest N): the largest distance of the tip to its position with
the next finer setting over the outputs (every 10 ms), and between the codes.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import drive_common as dc  # noqa: E402

HERE = Path(__file__).resolve()
CANDIDATES = (
    dc.ROOT / "samples" / "tip_mass_pendulum.toml",
    dc.ROOT / "benchmarks" / "scenarios" / "tip_mass_pendulum.toml",
)
SAMPLE = next((p for p in CANDIDATES if p.exists()), CANDIDATES[1])
LENGTH, HEIGHT, WIDTH = 1.2, 0.009, 0.2
YOUNG, POISSON, DENSITY = 0.7e6, 0.3, 5540.0
GRAVITY = (0.0, -9.81)
AREA, INERTIA = WIDTH * HEIGHT, WIDTH * HEIGHT**3 / 12
SHEAR_FACTOR = 10 * (1 + POISSON) / (12 + 11 * POISSON)  # Cowper, rectangle
SECTION = dc.Section(
    EA=YOUNG * AREA,
    kGA=SHEAR_FACTOR * YOUNG / (2 * (1 + POISSON)) * AREA,
    EI=YOUNG * INERTIA,
    rhoA=DENSITY * AREA,
    rhoI=DENSITY * INERTIA,
)
TIP_MASS = 0.5 * SECTION.rhoA * LENGTH
RHO_INF = 0.8
OUTPUT = 0.01
FIGURE_TIMES = (0.25, 0.5, 0.75, 1.0)


def exudyn_run(
    elements: int, dt: float, t_end: float, absolute_tolerance: float = 1e-5, modified_newton: bool = False
) -> dict:
    model = dc.Model()
    items = model.items
    nodes = model.beam([0.0, 0.0], [LENGTH, 0.0], elements, SECTION)
    model.gravity(GRAVITY)
    model.hold(nodes[0], 0)
    model.hold(nodes[0], 1)
    model.mass(nodes[-1], TIP_MASS)
    marker = model.mbs.AddMarker(items.MarkerNodePosition(nodeNumber=nodes[-1]))
    model.mbs.AddLoad(
        items.LoadForceVector(
            markerNumber=marker, loadVector=[TIP_MASS * GRAVITY[0], TIP_MASS * GRAVITY[1], 0.0]
        )
    )
    model.sensor("end", nodes[-1])
    out = model.solve(dt, t_end, OUTPUT, RHO_INF, absolute_tolerance, modified_newton)
    out["end"] = out["end"][:, :2]
    return out


def bezbeam_run(
    elements: int, dt: float, t_end: float, element: str = "bezier", engine: str = "auto"
) -> dict:
    return dc.bezbeam_solve(SAMPLE, elements, dt, t_end, OUTPUT, element=element, engine=engine)


run = dc.either(exudyn_run, bezbeam_run)


def tip_distance(a: dict, b: dict) -> float:
    times = dc.common_times(a, b)
    return float(np.linalg.norm(dc.at(a, "end", times) - dc.at(b, "end", times), axis=1).max())


def main() -> None:
    parser = dc.parser(__doc__, [16, 32, 64, 128, 256, 512], [2e-3, 1e-3, 5e-4, 2.5e-4], 1e-3, 1.0)
    args = parser.parse_args()
    if dc.one_case(args, run, lambda out, t_end: f"tip({t_end:g}) = {out['end'][-1]}"):
        return
    label, elements, dts = dc.settings(parser, args, OUTPUT)
    print(
        f"Flexible pendulum with a tip mass of {TIP_MASS:.4f} kg, 0..{args.t_end:g} s, rho_inf = {RHO_INF};"
        f" {label} ObjectBeamGeometricallyExact2D; bezbeam {args.element} element on {SAMPLE.relative_to(dc.ROOT)}"
    )
    if args.per_step:
        dc.per_step(HERE, args, run, bezbeam_run, elements, 10 * OUTPUT)
        return
    codes, runs = dc.study(args, run, elements, dts)
    n_fine, dt_fine = elements[-1], dts[-1]
    reference = runs["exudyn", n_fine, dt_fine]
    have_b = ("bezbeam", n_fine, dt_fine) in runs
    print(f"\nTip position (m), N = {n_fine}, dt = {dt_fine} s")
    shown = [t for t in reference["t"] if abs(t * 10 - round(t * 10)) < 1e-6]
    te = dc.at(reference, "end", shown)
    tb = dc.at(runs["bezbeam", n_fine, dt_fine], "end", shown) if have_b else None
    for i, t in enumerate(shown):
        tail = f"  bezbeam ({tb[i, 0]:+.6f}, {tb[i, 1]:+.6f})" if tb is not None else ""
        print(f"{t:5.2f}  Exudyn ({te[i, 0]:+.6f}, {te[i, 1]:+.6f}){tail}")
    dc.convergence_tables(codes, runs, elements, dts, args.dt, tip_distance, "the tip distance to the next")


if __name__ == "__main__":
    main()
