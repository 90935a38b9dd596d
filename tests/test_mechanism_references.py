"""Flexible mechanisms (issue 15) against an independent code: stored Exudyn references.

tests/data/exudyn_references.json holds, under ``four_bar``, ``double_pendulum`` and
``slider_crank_torque``, the compared signals of Exudyn 1.13 (the beam
ObjectBeamGeometricallyExact2D on 1024 elements, the rigid bodies ObjectRigidBody2D, the
joints ObjectJointRevolute2D / ObjectJointPrismatic2D), and Exudyn's own values at 8, 16
and 32 elements, written by ``benchmarks/mechanisms.py --references``. The mechanisms are
built for both codes by that script (one description, two builders), which the tests
import. The suite does not install Exudyn.

First the references themselves are checked against what is known without either code:
the four-bar's rocker follows the rigid linkage's closed-form kinematics, the
torque-driven slider-crank's crank the rigid mechanism's equation of motion (solve_ivp),
the double pendulum's tip and upper link the rigid double pendulum's. Then bezbeam at 8,
16 and 32 elements runs the same mechanisms through its Python API (``Problem(bodies=...,
body_joints=...)``) at the same dt and rho_inf: its largest error against the reference is
printed beside Exudyn's at the same N and asserted; the joints' drift at every step stays
at round-off, and the double pendulum's energy with rho_inf = 1 is conserved. Run with
``-s`` to see the numbers.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]


def _builder():
    """benchmarks/mechanisms.py (the shared builder), imported without leaving benchmarks/
    on the path (its modules would shadow the tests' own, e.g. cad_corpus)."""
    folder = str(ROOT / "benchmarks")
    sys.path.insert(0, folder)
    try:
        import mechanisms
    finally:
        while folder in sys.path:
            sys.path.remove(folder)
    return mechanisms


mechanisms = _builder()

REFERENCES = json.loads((ROOT / "tests" / "data" / "exudyn_references.json").read_text())
NAMES = tuple(mechanisms.MECHANISMS)
COARSE = mechanisms.COARSE


def values(name: str, key: str, elements: int | None = None) -> np.ndarray:
    entry = REFERENCES[name]
    v = entry["values"] if elements is None else entry["at_elements"][str(elements)]["values"]
    return np.asarray(v[key])


# -- the references ------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_reference_says_how_it_was_made_and_is_of_the_builders_mechanism(name):
    entry, mech = REFERENCES[name], mechanisms.MECHANISMS[name]
    assert entry["command"].endswith("benchmarks/mechanisms.py --references")
    assert entry["exudyn_version"] and entry["elements"] == 1024
    assert (entry["dt"], entry["t_end"], entry["rho_inf"]) == (mech.dt, mech.t_end, mech.rho_inf)
    assert entry["parameters"] == json.loads(json.dumps(mechanisms.parameters(mech)))
    times = np.asarray(entry["times"])
    assert times[0] == 0.0 and abs(times[-1] - mech.t_end) < 1e-12 and len(times) > 200
    assert sorted(entry["values"]) == sorted(mech.keys())
    for key, v in entry["values"].items():
        assert len(v) == len(times) == len(entry["error_estimate"][key])
        for n in COARSE:
            assert len(entry["at_elements"][str(n)]["values"][key]) == len(times)
    # converged in N: 512 and 1024 elements differ by little beside every signal's range
    spread = min(np.ptp(v) for v in entry["values"].values())
    assert entry["max_difference_to_half"]["elements"] < 1e-2 * spread


def test_four_bar_reference_follows_the_rigid_linkage():
    # The coupler's axial strain and bending shorten its chord by ~1e-6 of |BC|: the
    # rocker stays on the rigid linkage's closed-form angle (the circles about B and O4).
    t = np.asarray(REFERENCES["four_bar"]["times"])
    phi = np.asarray([mechanisms.four_bar_phi(s) for s in t])
    b = 0.1 * np.stack([-np.sin(phi), np.cos(phi)], axis=1)
    o4 = np.array([0.4, 0.0])
    d = o4 - b
    dist = np.linalg.norm(d, axis=1)
    along = (0.4**2 - 0.3**2 + dist**2) / (2 * dist)
    across = np.sqrt(0.4**2 - along**2)
    c = b + (along * d.T / dist).T + (across * np.stack([-d[:, 1], d[:, 0]], axis=1).T / dist).T
    xc = (9.6 + np.sqrt(5.12)) / 34
    assert np.allclose(c[0], [xc, 4 * xc - 1.1])  # the branch of the reference
    rigid = np.unwrap(np.arctan2(c[:, 1], c[:, 0] - 0.4))
    error = np.abs(rigid - values("four_bar", "rocker_angle")).max()
    print(f"\nfour-bar: rocker angle of the reference vs the rigid linkage: {error:.2e} rad")
    assert error < 1e-5  # measured 1.1e-6


def _rigid_double_pendulum(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mech = mechanisms.MECHANISMS["double_pendulum"]
    upper, s, g = mech.bodies[0], mech.section, 9.81
    m1, j1, l1, a1 = upper.mass + 0.0, upper.inertia + upper.mass * 0.25**2, 0.5, 0.25
    m2, a2 = s.rhoA * 1.0, 0.5
    j2 = m2 / 12 + s.rhoI * 1.0 + m2 * a2**2  # about the joint

    def rate(_, y):
        t1, t2, w1, w2 = y
        c, sn = np.cos(t1 - t2), np.sin(t1 - t2)
        mass = np.array([[j1 + m2 * l1**2, m2 * l1 * a2 * c], [m2 * l1 * a2 * c, j2]])
        force = np.array(
            [
                -m2 * l1 * a2 * sn * w2**2 - (m1 * a1 + m2 * l1) * g * np.cos(t1),
                m2 * l1 * a2 * sn * w1**2 - m2 * a2 * g * np.cos(t2),
            ]
        )
        return [w1, w2, *np.linalg.solve(mass, force)]

    sol = solve_ivp(rate, (0.0, t[-1]), [0.0, 0.0, 0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-12)
    t1, t2 = sol.y[0], sol.y[1]
    return t1, np.stack([l1 * np.cos(t1) + np.cos(t2), l1 * np.sin(t1) + np.sin(t2)], axis=1)


def test_double_pendulum_reference_is_near_the_rigid_double_pendulum():
    # The steel lower link bends by a fraction of a millimetre while it swings: the
    # flexible double pendulum stays near the rigid one (Lagrange's equations, solve_ivp).
    # Exudyn with EA, kGA, EI 1e4 times larger comes to 6.5e-5 rad of it at dt = 1 ms and
    # 4.1e-6 rad at 0.25 ms (64 elements; benchmarks/mechanisms.py's model).
    t = np.asarray(REFERENCES["double_pendulum"]["times"])
    angle, tip = _rigid_double_pendulum(t)
    reference = np.stack([values("double_pendulum", "end_x"), values("double_pendulum", "end_y")], axis=1)
    d_angle = np.abs(angle - values("double_pendulum", "upper_angle")).max()
    d_tip = np.linalg.norm(tip - reference, axis=1).max()
    print(f"\ndouble pendulum: reference vs rigid: upper angle {d_angle:.2e} rad, tip {d_tip:.2e} m")
    assert d_angle < 2e-3 and d_tip < 2e-3  # measured 6.0e-4 rad, 5.2e-4 m


def test_slider_crank_torque_reference_follows_the_rigid_mechanism():
    # The rigid slider-crank under the torque: (J(theta) theta')' - J'(theta) theta'^2 / 2 = T,
    # J the inertia reduced to the crank (crank, rod, slider). The gap is the rod's
    # elasticity: Exudyn with EA, kGA, EI 1000 times larger ends 5.5e-6 rad from the rigid
    # angle (64 elements), with the real rod 2.1e-4 rad.
    mech = mechanisms.MECHANISMS["slider_crank_torque"]
    crank, slider = mech.bodies
    s, r, length = mech.section, 0.15, 0.3
    rod, rod_inertia = s.rhoA * length, s.rhoA * length**3 / 12 + s.rhoI * length

    def inertia(theta):
        y, dy = r * np.sin(theta), r * np.cos(theta)
        root = np.sqrt(length**2 - y**2)
        da = np.array([-y, dy])  # the crank pin's velocity per crank rate
        ds = np.array([-y - y * dy / root, 0.0])  # the slider's
        dpsi = -dy / root  # the rod's angle -asin(y / L)
        dg = 0.5 * (da + ds)
        j_crank = crank.inertia + crank.mass * 0.075**2
        return j_crank + rod * dg @ dg + rod_inertia * dpsi**2 + slider.mass * ds @ ds

    def rate(_, y):
        theta, w = y
        dj = (inertia(theta + 1e-5) - inertia(theta - 1e-5)) / 2e-5
        return [w, (mech.torques[0][1] - 0.5 * dj * w**2) / inertia(theta)]

    t = np.asarray(REFERENCES["slider_crank_torque"]["times"])
    sol = solve_ivp(rate, (0.0, t[-1]), [np.pi / 2, 0.0], t_eval=t, method="DOP853", rtol=1e-10, atol=1e-12)
    error = np.abs(sol.y[0] - values("slider_crank_torque", "crank_angle")).max()
    turns = (sol.y[0][-1] - np.pi / 2) / (2 * np.pi)
    print(
        f"\nslider-crank (torque): reference vs rigid crank angle {error:.2e} rad; {turns:.3f} turns in 0.3 s"
    )
    assert error < 1e-3  # measured 2.2e-4 rad of 4.2 rad
    assert 0.5 < turns < 1.0  # the issue hoped for a few turns: 0.67 with these numbers


# -- bezbeam against the references --------------------------------------------------

# Largest error of bezbeam (Bezier C1, structural model; measured on the NumPy engine,
# the compiled one gives the same signals within 2e-12) against Exudyn's 1024 elements over the whole run, at the same dt
# and rho_inf, per N: measured by this test (``-s``), asserted with a margin of 1.5.
# Exudyn's own errors at the same N (stored) are printed beside them.
MEASURED = {
    "four_bar": {
        8: {"rocker_angle": 6.79e-7, "mid_x": 1.26e-4, "mid_y": 1.42e-4, "w": 1.64e-4},
        16: {"rocker_angle": 4.08e-7, "mid_x": 7.17e-5, "mid_y": 5.52e-5, "w": 8.65e-5},
        32: {"rocker_angle": 1.14e-7, "mid_x": 1.95e-5, "mid_y": 1.60e-5, "w": 2.42e-5},
    },
    "double_pendulum": {
        8: {"end_x": 3.68e-5, "end_y": 6.08e-5, "upper_angle": 3.97e-5},
        16: {"end_x": 1.19e-5, "end_y": 1.99e-5, "upper_angle": 1.10e-5},
        32: {"end_x": 3.91e-6, "end_y": 6.06e-6, "upper_angle": 3.26e-6},
    },
    "slider_crank_torque": {
        8: {"crank_angle": 2.62e-5, "slider_x": 2.31e-6, "w": 1.49e-5},
        16: {"crank_angle": 6.81e-6, "slider_x": 5.38e-7, "w": 3.86e-6},
        32: {"crank_angle": 1.86e-6, "slider_x": 1.58e-7, "w": 1.03e-6},
    },
}
DRIFT = 1e-11
"""m: the joints' largest violation at any step (measured 2.7e-13 to 1.0e-12 m)."""


@pytest.mark.parametrize("name", NAMES)
def test_bezbeam_mechanism_converges_to_exudyns(name):
    mech, entry = mechanisms.MECHANISMS[name], REFERENCES[name]
    err: dict[int, dict[str, float]] = {}
    print(
        f"\n{name}: largest error over the run against Exudyn at N = {entry['elements']} (dt = {mech.dt:g} s)"
    )
    print(f"{'N':>4} {'signal':>14} {'bezbeam':>10} {'Exudyn':>10}")
    for n in COARSE:
        run = mechanisms.bezbeam_run(mech, n, drift=True)
        err[n] = mechanisms.errors(mech, run, entry)
        for k in mech.keys():
            exu = float(np.abs(values(name, k, n) - values(name, k)).max())
            print(f"{n:>4} {k:>14} {err[n][k]:10.3e} {exu:10.3e}")
        print(f"{n:>4} {'joint drift':>14} {run['drift'].max():10.3e} m")
        assert run["drift"].max() < DRIFT
        for k in mech.keys():
            assert err[n][k] <= 1.5 * MEASURED[name][n][k], (n, k)
    for k in mech.keys():  # every signal converges to the reference
        assert err[32][k] < 0.5 * err[8][k], k


@pytest.mark.parametrize("name", NAMES)
def test_bezbeam_mechanism_joints_hold_at_round_off(name):
    # 100 steps at 8 elements: the attachment points of every joint together, a
    # prismatic's slider on its line, |(c, s)| = 1 of every body; the driven crank on
    # its prescribed angle.
    mech = mechanisms.MECHANISMS[name]
    run = mechanisms.bezbeam_run(mech, 8, t_end=100 * mech.dt, drift=True)
    print(f"\n{name}: joint drift over 100 steps {run['drift'].max():.2e} m")
    assert len(run["drift"]) == 101 and run["drift"].max() < DRIFT
    if name == "four_bar":
        angle = np.unwrap(np.arctan2(-run["crank"][:, 0], run["crank"][:, 1]))
        phi = np.asarray([mechanisms.four_bar_phi(t) for t in run["t"]])
        assert np.abs(angle - phi).max() < 1e-12


def _energy(dt: float, t_end: float) -> tuple[float, float, float]:
    """The double pendulum with rho_inf = 1 at 8 elements: the largest change of the total
    energy, its change at the end, the largest kinetic energy (J)."""
    mech = mechanisms.MECHANISMS["double_pendulum"]
    run = mechanisms.bezbeam_run(mech, 8, dt=dt, t_end=t_end, rho_inf=1.0, energy=True)
    e = run["energy"]
    return float(np.abs(e - e[0]).max()), float(abs(e[-1] - e[0])), float(run["kinetic"].max())


def test_double_pendulum_energy_is_conserved_with_rho_inf_1():
    # No damping, no drive: kinetic + strain + gravity potential stays; generalized-alpha
    # with rho_inf = 1 (the trapezoidal rule) conserves it up to an O(dt^2) oscillation.
    wide, end, kinetic = _energy(1e-3, 1.0)
    half, _, _ = _energy(5e-4, 1.0)
    print(
        f"\ndouble pendulum, rho_inf = 1, 8 elements: largest |E - E0| {wide:.3e} J (dt = 1 ms),"
        f" {half:.3e} J (0.5 ms), rate {np.log2(wide / half):.2f}; at t = 1 s {end:.2e} J;"
        f" largest kinetic energy {kinetic:.3f} J"
    )
    assert wide < 2e-4 * kinetic and end < 1e-5 * kinetic  # measured 4.3e-4 J, 2.4e-7 J
    assert np.log2(wide / half) > 1.8  # measured 2.0


def test_bezbeam_double_pendulum_at_8_elements_matches_exudyn():
    # The quick one of the comparisons above: the first half second at 8 elements.
    mech, entry = mechanisms.MECHANISMS["double_pendulum"], REFERENCES["double_pendulum"]
    err = mechanisms.errors(mech, mechanisms.bezbeam_run(mech, 8, t_end=0.5), entry)
    print(f"\ndouble pendulum, 8 elements, 0.5 s: largest errors against Exudyn at 1024: {err}")
    measured = {"end_x": 3.14e-5, "end_y": 2.64e-5, "upper_angle": 1.63e-5}
    for k in mech.keys():
        assert err[k] <= 1.5 * measured[k], k
