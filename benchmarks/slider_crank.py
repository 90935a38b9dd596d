"""A slider-crank with a flexible connecting rod: Exudyn's reference and bezbeam, side by side.

    .venv/bin/python benchmarks/slider_crank.py [--elements 4 8 16 32 64] [--dts 1e-4 5e-5 2.5e-5 1.25e-5]
                                                [--dt 5e-5] [--t-end 0.28] [--element bezier]
                                                [--engine auto] [--exudyn-only]
    .venv/bin/python benchmarks/slider_crank.py --per-step [--elements 8] [--dt 5e-5] [--repeat 3]

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 1.
Until bezbeam reads the scenario's keys (issue 14: ``motion``, ``slider``, ``[[mass]]``),
its half prints "bezbeam cannot run this yet: <error>".

The mechanism (samples/slider_crank.toml): the planar flexible slider-crank of the
multibody literature (crank 0.15 m, connecting rod 0.30 m of 6 mm round steel, E = 200
GPa, rho = 7870 kg/m^3, crank at 150 rad/s, slider mass half the rod's; the parameter set
of Jonker & Meijaard's SPACAR slider-crank as reproduced in public multibody codes). The
crank is rigid and its motion prescribed: the rod's start node (the crank pin) moves on the
circle of radius r = 0.15 m about (-r, 0),

    x = r (cos(phi(t)) - 1),  y = r sin(phi(t))   (displacements from (0, 0)),

its rotation free (a pin with motion). The crank angle phi spins up smoothly, with the
angular velocity w (1 - cos(pi t / T)) / 2 up to T = 0.15 s and w = 150 rad/s after:

    phi(t) = w/2 (t - T/pi sin(pi t/T))   for t < T,   w (t - T/2)   after,

so that the mechanism starts from rest with no jump of velocity or acceleration. (With phi
= w t from t = 0 the sudden centripetal acceleration of the pin, r w^2 = 3375 m/s^2, rings
the rod's axial mode at 2.9 kHz; generalized-alpha damps that ringing at a rate that
depends on dt, and the slider position then changes by 3.3e-5 to 3.6e-5 m at every halving
of dt from 5e-5 to 6.25e-6 s: measured with the consistent initial rigid rotation of the
rod about its end, -r w / L.) The rod lies along x from (0, 0) to (0.3, 0) at t = 0 (top
dead centre), at rest; its end node is on a horizontal slider (y held, x and rotation
free) and carries the slider mass m = rhoA L / 2 = 0.0334 kg (no rotary inertia). No
gravity. Section resultants of the round rod: EA, kGA (Cowper's k = 6(1+nu)/(7+6nu) of a
circle, nu = 0.3), EI, rhoA, rhoI.

Outputs every 0.5 ms over t_end = 0.28 s (the spin-up and three revolutions at full
speed): the slider position x_s(t) (the x of the rod's end) and the midpoint's transverse
deflection w(t), the distance of the axis point at the rod's reference midpoint from the
chord through the rod's ends, positive to the left of the chord (start to end).

- Exudyn: ObjectBeamGeometricallyExact2D on N (even) equal elements; the start node's x
  and y each a CoordinateConstraint to ground with an offsetUserFunction (the
  displacements above); the slider a CoordinateConstraint on the end node's y; the slider
  mass an ObjectRigidBody2D on the end node (a rigid body may share a beam's
  NodeRigidBody2D: the masses add: checked on the mass matrix); generalized-alpha, rho_inf
  = 0.8, full Newton with absoluteTolerance 1e-5 (as for the spin-up; here the tolerances
  1e-5 to 1e-7 and modified Newton agree to 5e-10 m);
- bezbeam: ``bezbeam.simulate`` on samples/slider_crank.toml with ``elements``, ``dt``,
  ``t_end``, ``element``, ``engine`` overridden; sensors start, end and the axis point at
  the reference midpoint.

Printed: x_s and w of both codes every 5 ms at the finest N and dt, the rigid mechanism's
x_s for comparison, max |w|; convergence in N (at --dt) and in dt (at the finest N) of
each code (largest difference over the outputs of x_s and of w to the next finer setting),
and the largest difference between the codes. ``--per-step`` as in benchmarks/spinup.py.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import drive_common as dc  # noqa: E402

HERE = Path(__file__).resolve()
CANDIDATES = (
    dc.ROOT / "samples" / "slider_crank.toml",
    dc.ROOT / "benchmarks" / "scenarios" / "slider_crank.toml",
)
SAMPLE = next((p for p in CANDIDATES if p.exists()), CANDIDATES[0])
CRANK, LENGTH, OMEGA = 0.15, 0.30, 150.0
DIAMETER, YOUNG, POISSON, DENSITY = 0.006, 2.0e11, 0.3, 7870.0
AREA = np.pi * DIAMETER**2 / 4
INERTIA = np.pi * DIAMETER**4 / 64
SHEAR_FACTOR = 6 * (1 + POISSON) / (7 + 6 * POISSON)  # Cowper, solid circle
SECTION = dc.Section(
    EA=YOUNG * AREA,
    kGA=SHEAR_FACTOR * YOUNG / (2 * (1 + POISSON)) * AREA,
    EI=YOUNG * INERTIA,
    rhoA=DENSITY * AREA,
    rhoI=DENSITY * INERTIA,
)
SLIDER_MASS = 0.5 * SECTION.rhoA * LENGTH
T_RAMP = 0.15  # s, the crank's spin-up
RHO_INF = 0.8
OUTPUT = 5e-4
SHOWN = 5e-3
FIGURE_TIMES = (0.05, 0.1, 0.15, 0.2, 0.25, 0.28)


def crank_angle(t: float | np.ndarray) -> np.ndarray:
    """phi(t): the crank's smooth spin-up to OMEGA over T_RAMP, then constant speed."""
    t = np.asarray(t, dtype=float)
    ramp = OMEGA / 2 * (t - T_RAMP / np.pi * np.sin(np.pi * t / T_RAMP))
    return np.where(t < T_RAMP, ramp, OMEGA * (t - T_RAMP / 2))


def pin(t: float) -> tuple[float, float]:
    """Displacement of the crank pin from its reference position (0, 0)."""
    phi = float(crank_angle(t))
    return CRANK * (np.cos(phi) - 1.0), CRANK * np.sin(phi)


def rigid_slider(t: np.ndarray) -> np.ndarray:
    """The slider position of the rigid mechanism."""
    phi = crank_angle(t)
    s = CRANK * np.sin(phi)
    return CRANK * (np.cos(phi) - 1.0) + np.sqrt(LENGTH**2 - s**2)


def outputs(out: dict) -> dict:
    out["x_s"] = out["end"][:, 0]
    out["w"] = dc.transverse(out["start"], out["end"], out["mid"])
    return out


def exudyn_run(
    elements: int, dt: float, t_end: float, absolute_tolerance: float = 1e-5, modified_newton: bool = False
) -> dict:
    if elements % 2:
        raise ValueError("Exudyn's midpoint is a node: N must be even")
    model = dc.Model()
    nodes = model.beam([0.0, 0.0], [LENGTH, 0.0], elements, SECTION)
    model.hold(nodes[0], 0, lambda t: float(pin(t)[0]))
    model.hold(nodes[0], 1, lambda t: float(pin(t)[1]))
    model.hold(nodes[-1], 1)
    model.mass(nodes[-1], SLIDER_MASS)
    for name, node in (("start", nodes[0]), ("end", nodes[-1]), ("mid", nodes[elements // 2])):
        model.sensor(name, node)
    out = model.solve(dt, t_end, OUTPUT, RHO_INF, absolute_tolerance, modified_newton)
    for name in ("start", "end", "mid"):
        out[name] = out[name][:, :2]
    return outputs(out)


def bezbeam_run(
    elements: int, dt: float, t_end: float, element: str = "bezier", engine: str = "auto"
) -> dict:
    out = dc.bezbeam_solve(SAMPLE, elements, dt, t_end, OUTPUT, element=element, engine=engine)
    out["mid"] = out.pop("p2")
    return outputs(out)


run = dc.either(exudyn_run, bezbeam_run)


def slider_difference(a: dict, b: dict) -> float:
    times = dc.common_times(a, b)
    return float(np.abs(dc.at(a, "x_s", times) - dc.at(b, "x_s", times)).max())


def deflection_difference(a: dict, b: dict) -> float:
    times = dc.common_times(a, b)
    return float(np.abs(dc.at(a, "w", times) - dc.at(b, "w", times)).max())


def figures(out: dict) -> dict:
    shown = [t for t in FIGURE_TIMES if t <= out["t"][-1] + 1e-12]
    xs, w = dc.at(out, "x_s", shown), dc.at(out, "w", shown)
    return {
        "max_abs_w": float(np.abs(out["w"]).max()),
        **{t: (float(a), float(b)) for t, a, b in zip(shown, xs, w)},
    }


def print_figures(label: str, out: dict) -> None:
    f = figures(out)
    print(f"  {label}: max |w| = {f['max_abs_w']:.4e} m")
    for t in FIGURE_TIMES:
        if t in f:
            print(f"    t = {t:.3f} s: x_s = {f[t][0]:.8f} m, w = {f[t][1]:+.4e} m")


def main() -> None:
    parser = dc.parser(__doc__, [4, 8, 16, 32, 64], [1e-4, 5e-5, 2.5e-5, 1.25e-5], 5e-5, 0.28)
    args = parser.parse_args()
    if dc.one_case(args, run, lambda out, t_end: f"x_s({t_end:g}) = {out['x_s'][-1]:.8f}"):
        return
    label, elements, dts = dc.settings(parser, args, OUTPUT, even=True)
    print(
        f"Flexible slider-crank, 0..{args.t_end:g} s ({float(crank_angle(args.t_end)) / (2 * np.pi):.2f} revolutions),"
        f" rho_inf = {RHO_INF}; {label} ObjectBeamGeometricallyExact2D; bezbeam {args.element} element"
        f" on {SAMPLE.relative_to(dc.ROOT)}"
    )
    print(
        f"  rod: EA = {SECTION.EA:.6e} N, kGA = {SECTION.kGA:.6e} N, EI = {SECTION.EI:.6e} N m^2,"
        f" rhoA = {SECTION.rhoA:.6e} kg/m, rhoI = {SECTION.rhoI:.6e} kg m; slider {SLIDER_MASS:.6e} kg"
    )
    if args.per_step:
        dc.per_step(HERE, args, run, bezbeam_run, elements, 20 * OUTPUT)
        return
    codes, runs = dc.study(args, run, elements, dts)
    n_fine, dt_fine = elements[-1], dts[-1]
    reference = runs["exudyn", n_fine, dt_fine]
    have_b = ("bezbeam", n_fine, dt_fine) in runs
    print(f"\nSlider position x_s (m) and midpoint deflection w (m), N = {n_fine}, dt = {dt_fine} s")
    print(
        f"{'t':>6} {'rigid x_s':>11} {'Exudyn x_s':>11} {'Exudyn w':>11}"
        + (f" {'bezbeam x_s':>11} {'bezbeam w':>11}" if have_b else "")
    )
    shown = [t for t in reference["t"] if abs(t / SHOWN - round(t / SHOWN)) < 1e-6]
    xe, we = dc.at(reference, "x_s", shown), dc.at(reference, "w", shown)
    if have_b:
        xb, wb = (
            dc.at(runs["bezbeam", n_fine, dt_fine], "x_s", shown),
            dc.at(runs["bezbeam", n_fine, dt_fine], "w", shown),
        )
    for i, t in enumerate(shown):
        tail = f" {xb[i]:11.7f} {wb[i]:+11.3e}" if have_b else ""
        print(f"{t:6.3f} {rigid_slider(np.array(t)):11.7f} {xe[i]:11.7f} {we[i]:+11.3e}{tail}")
    print()
    print_figures(f"Exudyn N={n_fine} dt={dt_fine}", reference)
    if have_b:
        print_figures(f"bezbeam N={n_fine} dt={dt_fine}", runs["bezbeam", n_fine, dt_fine])
    for what, measure in (("x_s", slider_difference), ("w", deflection_difference)):
        dc.convergence_tables(codes, runs, elements, dts, args.dt, measure, f"|{what} - {what}(next)|")


if __name__ == "__main__":
    main()
