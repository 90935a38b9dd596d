"""The spin-up beam of Simo & Vu-Quoc (1986): Exudyn's reference and bezbeam, side by side.

    .venv/bin/python benchmarks/spinup.py [--elements 8 16 32 64 128] [--dts 0.02 0.01 0.005 0.0025]
                                          [--dt 0.01] [--t-end 20] [--element bezier] [--engine auto]
                                          [--exudyn-only]
    .venv/bin/python benchmarks/spinup.py --per-step [--elements 32] [--dt 0.01] [--repeat 3]

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 1.
Until bezbeam reads the scenario's keys (issue 14: ``motion``), its half prints "bezbeam
cannot run this yet: <error>" and the Exudyn half runs alone.

The problem (samples/spinup.toml; Simo & Vu-Quoc, On the dynamics of flexible beams under
large overall motions - the plane case, Part II, J. Appl. Mech. 53, 1986): a straight beam
of L = 10 m from (0, 0) along x, clamped at x = 0 to a hub whose angle is prescribed,

    angle(t) = 4/15 (t^2/2 + (15/(2 pi))^2 (cos(2 pi t/15) - 1))   for t < 15 s,
               4 (t - 7.5)                                          after,

i.e. the angular velocity rises smoothly from 0 to 4 rad/s over 15 s and stays there
(angular acceleration (4/15)(1 - cos(2 pi t/15)), zero at both ends of the ramp). Section
resultants EA = 2.8e7 N, kGA = 1e7 N, EI = 1.4e4 N m^2, rhoA = 1.2 kg/m, rhoI = 6e-4 kg m
(the values of the spin-up examples reproducing the paper, e.g. AeroBeams.jl
test/examples/spinupRobotArm.jl, which spins the same beam up to 6 rad/s). No gravity.

Output: the tip's transverse deflection in the hub frame, w(t) = -sin(angle) x_tip +
cos(angle) y_tip (the hub at the origin; negative: the tip lags), every 0.1 s over 0..20 s.

- Exudyn: ObjectBeamGeometricallyExact2D on N equal elements with the same resultants; the
  first node's x and y held by CoordinateConstraint to ground, its rotation driven by a
  CoordinateConstraint whose offsetUserFunction returns angle(t) (Exudyn's coordinate
  markers measure displacements from the reference); generalized-alpha with rho_inf = 0.8,
  fixed dt, full Newton (useModifiedNewton = False) with absoluteTolerance 1e-5 (the
  default 1e-10 stalls on this stiff beam, and so does anything below 3e-7; measured at
  N = 32, dt = 0.01: full Newton at 1e-5 and 1e-6 agree to 1.3e-10 m in w, while Exudyn's
  modified Newton ends 5.5e-6 m away from them at either tolerance, as large as the
  discretisation error of the reference, and takes 7.2 iterations a step against 1.9).
- bezbeam: ``bezbeam.simulate`` on samples/spinup.toml with ``elements``, ``dt``,
  ``t_end``, ``element`` and ``engine`` overridden; the sensor "end".

Printed: the reference curve (finest N and dt) every second, its max |w| and w at 5, 10,
15, 20 s; convergence in N (at --dt) and in dt (at the finest N) of each code (largest
difference of w over the outputs to the next finer setting, the observed order) and the
largest difference between the codes at each setting. ``--per-step``: the time per step
(the time loop alone, best of --repeat) and the whole process (a fresh Python that imports,
builds, solves and exits; best of --repeat/2) of both codes at each N.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import drive_common as dc  # noqa: E402

HERE = Path(__file__).resolve()
CANDIDATES = (dc.ROOT / "samples" / "spinup.toml", dc.ROOT / "benchmarks" / "scenarios" / "spinup.toml")
SAMPLE = next((p for p in CANDIDATES if p.exists()), CANDIDATES[0])
LENGTH = 10.0
SECTION = dc.Section(EA=2.8e7, kGA=1.0e7, EI=1.4e4, rhoA=1.2, rhoI=6.0e-4)
OMEGA, T_RAMP = 4.0, 15.0
RHO_INF = 0.8
OUTPUT = 0.1
FIGURE_TIMES = (5.0, 10.0, 15.0, 20.0)


def angle(t: float | np.ndarray) -> np.ndarray:
    """The hub angle (rad) of the spin-up, as in the scenario's formula."""
    t = np.asarray(t, dtype=float)
    ramp = OMEGA / T_RAMP * (t**2 / 2 + (T_RAMP / (2 * np.pi)) ** 2 * (np.cos(2 * np.pi * t / T_RAMP) - 1))
    return np.where(t < T_RAMP, ramp, OMEGA * (t - T_RAMP / 2))


def hub_deflection(t: np.ndarray, tip: np.ndarray) -> np.ndarray:
    """Transverse deflection of the tip in the hub frame (hub at the origin)."""
    a = angle(t)
    return -np.sin(a) * tip[:, 0] + np.cos(a) * tip[:, 1]


def exudyn_run(
    elements: int, dt: float, t_end: float, absolute_tolerance: float = 1e-5, modified_newton: bool = False
) -> dict:
    model = dc.Model()
    nodes = model.beam([0.0, 0.0], [LENGTH, 0.0], elements, SECTION)
    model.hold(nodes[0], 0)
    model.hold(nodes[0], 1)
    model.hold(nodes[0], 2, lambda t: float(angle(t)))
    model.sensor("end", nodes[-1])
    out = model.solve(dt, t_end, OUTPUT, RHO_INF, absolute_tolerance, modified_newton)
    out["end"] = out["end"][:, :2]
    out["w"] = hub_deflection(out["t"], out["end"])
    return out


def bezbeam_run(
    elements: int, dt: float, t_end: float, element: str = "bezier", engine: str = "auto"
) -> dict:
    out = dc.bezbeam_solve(SAMPLE, elements, dt, t_end, OUTPUT, element=element, engine=engine)
    out["w"] = hub_deflection(out["t"], out["end"])
    return out


run = dc.either(exudyn_run, bezbeam_run)


def max_difference(a: dict, b: dict) -> float:
    times = dc.common_times(a, b)
    return float(np.abs(dc.at(a, "w", times) - dc.at(b, "w", times)).max())


def figures(out: dict) -> dict:
    """max |w| and w at FIGURE_TIMES (those within the run)."""
    shown = [t for t in FIGURE_TIMES if t <= out["t"][-1] + 1e-9]
    return {
        "max_abs": float(np.abs(out["w"]).max()),
        **{t: float(v) for t, v in zip(shown, dc.at(out, "w", shown))},
    }


def print_figures(label: str, out: dict) -> None:
    f = figures(out)
    values = "  ".join(f"w({t:g}) = {f[t]:+.6f}" for t in FIGURE_TIMES if t in f)
    print(f"  {label:>28}: max |w| = {f['max_abs']:.6f} m  {values}")


def main() -> None:
    parser = dc.parser(__doc__, [8, 16, 32, 64, 128], [0.02, 0.01, 0.005, 0.0025], 0.01, 20.0)
    args = parser.parse_args()
    if dc.one_case(args, run, lambda out, t_end: f"w({t_end:g}) = {out['w'][-1]:+.6f}"):
        return
    label, elements, dts = dc.settings(parser, args, OUTPUT)
    print(
        f"Spin-up beam (Simo & Vu-Quoc 1986), 0..{args.t_end:g} s, rho_inf = {RHO_INF}; {label}"
        f" ObjectBeamGeometricallyExact2D; bezbeam {args.element} element on {SAMPLE.relative_to(dc.ROOT)}"
    )
    if args.per_step:
        dc.per_step(HERE, args, run, bezbeam_run, elements, 0.2)
        return
    codes, runs = dc.study(args, run, elements, dts)
    n_fine, dt_fine = elements[-1], dts[-1]
    reference = runs["exudyn", n_fine, dt_fine]
    print(f"\nTip deflection in the hub frame w (m), N = {n_fine}, dt = {dt_fine} s")
    have_b = ("bezbeam", n_fine, dt_fine) in runs
    print(f"{'t':>5} {'Exudyn':>12}" + (f" {'bezbeam':>12} {'difference':>12}" if have_b else ""))
    seconds = [t for t in reference["t"] if abs(t - round(t)) < 1e-9]
    we = dc.at(reference, "w", seconds)
    wb = dc.at(runs["bezbeam", n_fine, dt_fine], "w", seconds) if have_b else None
    for i, t in enumerate(seconds):
        tail = f" {wb[i]:+12.6f} {wb[i] - we[i]:+12.2e}" if wb is not None else ""
        print(f"{t:5.1f} {we[i]:+12.6f}{tail}")
    print()
    print_figures(f"Exudyn N={n_fine} dt={dt_fine}", reference)
    if have_b:
        print_figures(f"bezbeam N={n_fine} dt={dt_fine}", runs["bezbeam", n_fine, dt_fine])
    dc.convergence_tables(codes, runs, elements, dts, args.dt, max_difference, "|w - w(next)|")


if __name__ == "__main__":
    main()
