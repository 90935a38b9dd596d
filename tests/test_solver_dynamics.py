"""Verification of the dynamics engine (generalized-alpha, solve_ivp cross-check).

Every assertion is against an analytic value, a conservation law, a convergence
rate or an independent integrator — never against stored output of bezbeam.
The measured numbers are printed (run with ``-s`` to see them).
"""

from pathlib import Path

import numpy as np
import pytest

from bezbeam.errors import SolverError
from bezbeam.io.scenario import read_scenario
from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.dynamics import generalized_alpha, solve_ivp_states
from bezbeam.solver.loads import Gravity, PointLoad, Table
from bezbeam.solver.modes import solve_modes
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.section import Material, Section
from bezbeam.study.build import build_problem

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"

# Euler-Bernoulli first cantilever root and the Timoshenko correction (shear and
# rotary inertia) for L/h = 100, steel.
BETA1_L = 1.8751041
TIMOSHENKO_1 = 0.99992


@pytest.fixture(scope="module")
def pendulum():
    return read_scenario(PENDULUM)


def pendulum_problem(scenario, element="bezier", elements=8):
    return build_problem(scenario.with_overrides(element=element, elements=elements))


def tip_history(problem, states):
    """Times and tip positions ``(n, 2)`` of the first sensor over the states."""
    ts, tips = [], []
    for st in states:
        ts.append(st.t)
        tips.append(problem.positions(st.q, problem.sensors)[0])
    return np.array(ts), np.array(tips)


def equation_residual(problem, state):
    """Relative residual of ``Z^T (M qdd - f + Q) = 0`` at an accepted state."""
    Z = problem.elimination.Z
    _, Q, _ = problem.internal(state.q, tangent=False)
    f, _ = problem.loads.force(state.q, state.t, 1.0, tangent=False)
    inertia = Z.T @ (problem.M @ state.qdd)
    r = inertia - Z.T @ (f - Q)
    scale = max(np.abs(inertia).max(), np.abs(Z.T @ f).max())
    return float(np.abs(r).max() / scale)


# --------------------------------------------------------------------------- 1


@pytest.fixture(scope="module")
def cantilever():
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=16)
    section = Section.rectangle(0.01, 0.01, Material(2.1e11, 0.3, 7800.0))
    pr = Problem(ref, "bezier", section, "structural", {}, [Support(0, "clamp")], [])
    pr.sensors = [pr.sensor("end", "end")]
    return pr


def test_cantilever_first_mode_period(cantilever):
    pr = cantilever
    EI = pr.section.EI
    rhoA = pr.section.rhoA
    L = 1.0
    omega_exact = BETA1_L**2 * np.sqrt(EI / (rhoA * L**4)) * TIMOSHENKO_1
    period = 2 * np.pi / omega_exact

    modes = solve_modes(pr, count=1)
    shape = modes.shapes[:, 0]
    # The sensor is linear in q: its displacement under the shape alone.
    tip_shape = pr.positions(shape, pr.sensors)[0] - pr.positions(np.zeros_like(shape), pr.sensors)[0]
    amplitude = 1e-4 * L / abs(tip_shape[1])  # tip moves 1e-4 L: linear regime
    q0 = pr.q0 + amplitude * shape

    dt = period / 200
    ts, tips = tip_history(pr, generalized_alpha(pr, 2.5 * period, dt, rho_inf=1.0, q0=q0, tol=1e-12))
    w = tips[:, 1] - pr.positions(pr.q0, pr.sensors)[0][1]
    w *= np.sign(w[0])  # released at +max: w = A cos(omega t)
    k = np.nonzero(np.sign(w[:-1]) * np.sign(w[1:]) < 0)[0]
    crossings = ts[k] - w[k] * (ts[k + 1] - ts[k]) / (w[k + 1] - w[k])
    assert len(crossings) >= 4
    measured = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)

    error = measured / period - 1
    # Trapezoidal-type period elongation of generalized-alpha at rho_inf = 1.
    elongation = (modes.omega[0] * dt) ** 2 / 12
    error_vs_fe = measured / (2 * np.pi / modes.omega[0]) - 1
    print(
        f"\ncantilever: period {measured:.6f} s, analytic {period:.6f} s, error {error:+.3e}; "
        f"FE omega1 {modes.omega[0]:.4f} vs analytic {omega_exact:.4f} ({modes.omega[0] / omega_exact - 1:+.2e}); "
        f"period vs FE mode {error_vs_fe:+.3e} (expected elongation {elongation:.3e})"
    )
    assert abs(error) < 5e-3
    # The integrator itself: the discrete mode's period, lengthened by (omega h)^2 / 12.
    assert error_vs_fe == pytest.approx(elongation, abs=3e-5)
    # rho_inf = 1 does not damp: the amplitude of the last full swing is the initial one.
    assert np.abs(w[ts >= crossings[-2]]).max() == pytest.approx(w[0], rel=1e-2)


# --------------------------------------------------------------------------- 2


def test_pendulum_energy_conserved_with_rho_one(pendulum):
    pr = pendulum_problem(pendulum, elements=8)
    kinetic, total = [], []
    for st in generalized_alpha(pr, 1.0, 1e-3, rho_inf=1.0):
        e = pr.energies(st.q, st.v)
        kinetic.append(e["kinetic"])
        total.append(e["total"])
    kinetic, total = np.array(kinetic), np.array(total)
    # Drift measured relative to the largest kinetic energy reached (the energy that
    # actually moves between the potential and kinetic stores); E(0) = 0 here.
    drift = np.abs(total - total[0]).max() / kinetic.max()
    print(
        f"\npendulum energy (rho_inf=1, 8 el, 1 s): max |E - E0| = {np.abs(total - total[0]).max():.4e} J, "
        f"max kinetic {kinetic.max():.4f} J, relative drift {drift:.3e}"
    )
    assert kinetic.max() > 10.0  # it did swing (the potential-energy drop is tens of J)
    assert drift < 5e-3


# --------------------------------------------------------------------------- 3, 5


@pytest.fixture(scope="module")
def tight_tips(pendulum):
    """Pendulum tip histories over 0.5 s, 8 elements, Newton to round-off.

    Full Newton (``modified=False``, 3 iterations a step): with modified Newton at
    tol 1e-13 a few ANCF steps exceed ``max_iter`` and get halved, which changes the
    trajectory by ~1e-6 m and would hide the comparison of the bases.
    """
    out = {}
    for element in ("bezier", "ancf"):
        pr = pendulum_problem(pendulum, element, 8)
        out[element] = tip_history(
            pr, generalized_alpha(pr, 0.5, 1e-3, rho_inf=0.8, tol=1e-13, modified=False)
        )
    return out


def test_bezier_and_ancf_trajectories_agree(tight_tips):
    tb, xb = tight_tips["bezier"]
    ta, xa = tight_tips["ancf"]
    np.testing.assert_array_equal(tb, ta)
    diff = np.linalg.norm(xb - xa, axis=1).max()
    print(f"\nBezier vs ANCF tip, 8 el, t <= 0.5 s, tol 1e-13: max difference {diff:.3e} m")
    assert tb[-1] == pytest.approx(0.5)
    assert diff < 1e-9


def test_generalized_alpha_agrees_with_radau(pendulum, tight_tips):
    pr = pendulum_problem(pendulum, "bezier", 8)
    tr, xr = tip_history(pr, solve_ivp_states(pr, 0.2, 1e-3, method="Radau", rtol=1e-8))
    tg, xg = tight_tips["bezier"]
    n = len(tr)
    assert n == 201
    np.testing.assert_allclose(tr, tg[:n], atol=1e-12)
    diff = np.linalg.norm(xg[:n] - xr, axis=1).max()
    print(
        f"\ngeneralized-alpha (dt 1e-3, rho 0.8) vs Radau (rtol 1e-8), 8 el, 0.2 s: "
        f"max tip difference {diff:.3e} m, tip moved {np.linalg.norm(xr[-1] - xr[0]):.3f} m"
    )
    assert diff < 1e-4


# --------------------------------------------------------------------------- 4


def test_second_order_in_dt(pendulum):
    pr = pendulum_problem(pendulum, "bezier", 4)
    t_end, h = 0.1, 4e-3

    def tip_at_end(dt):
        *_, st = generalized_alpha(pr, t_end, dt, rho_inf=0.8, tol=1e-13, modified=False)
        assert st.t == pytest.approx(t_end)
        return pr.positions(st.q, pr.sensors)[0]

    reference = tip_at_end(h / 64)
    dts = h / np.array([1, 2, 4, 8])
    errors = np.array([np.linalg.norm(tip_at_end(dt) - reference) for dt in dts])
    rate = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    print(
        f"\ndt convergence (pendulum, 4 el, 0.1 s, rho 0.8): dt {dts.tolist()}, "
        f"tip errors {errors.tolist()}, fitted rate {rate:.3f}"
    )
    assert np.all(np.diff(errors) < 0)
    assert rate >= 1.8


# --------------------------------------------------------------------------- 6


@pytest.fixture(scope="module")
def element_tips(pendulum):
    out = {}
    for n in (8, 16, 32, 64):
        pr = pendulum_problem(pendulum, "bezier", n)
        out[n] = tip_history(pr, generalized_alpha(pr, 0.5, 1e-3, rho_inf=0.8))
    return out


def test_pendulum_converges_with_elements(element_tips):
    d = {}
    for n in (8, 16, 32):
        t1, x1 = element_tips[n]
        t2, x2 = element_tips[2 * n]
        np.testing.assert_array_equal(t1, t2)
        d[n] = float(np.linalg.norm(x1 - x2, axis=1).max())
    print(
        f"\nelement convergence, max_t<=0.5 |tip(N) - tip(2N)|: d(8,16) = {d[8]:.4e} m, "
        f"d(16,32) = {d[16]:.4e} m, d(32,64) = {d[32]:.4e} m"
    )
    assert d[8] > d[16] > d[32]
    assert d[32] < 5e-3


# --------------------------------------------------------------------------- 7


def test_newton_failure_recovered_by_halving(pendulum):
    """``max_iter = 3`` makes many nominal steps fail; halving rescues them."""
    pr = pendulum_problem(pendulum, "bezier", 4)
    dt, max_iter = 5e-3, 3
    states = list(generalized_alpha(pr, 0.2, dt, rho_inf=0.8, max_iter=max_iter))
    ts = np.array([s.t for s in states])
    np.testing.assert_allclose(ts, np.arange(len(ts)) * dt, atol=1e-12)
    assert ts[-1] == pytest.approx(0.2)
    # A step that took more Newton iterations than max_iter was done in pieces.
    split = [s for s in states if s.iterations > max_iter]
    worst = max(equation_residual(pr, s) for s in states[1:])
    _, tips = tip_history(pr, states)
    _, tips_ref = tip_history(pr, generalized_alpha(pr, 0.2, dt, rho_inf=0.8))
    deviation = np.linalg.norm(tips - tips_ref, axis=1).max()
    print(
        f"\nhalving: {len(split)} of {len(states) - 1} steps split, worst relative residual {worst:.2e}, "
        f"tip deviation from the max_iter=12 run {deviation:.2e} m"
    )
    assert len(split) > 0
    assert worst < 1e-6
    # Halved steps are more accurate, not different: within the dt = 5e-3 error.
    assert deviation < 1e-3


def test_newton_failure_raises_solver_error(pendulum):
    """A point force jumping to 1e12 N at t = 0.05 s cannot be followed."""
    base = pendulum_problem(pendulum, "bezier", 4)
    jump = Table((0.0, 0.05, 0.0505), (0.0, 0.0, 1e12))
    loads = [Gravity((0.0, -9.81)), PointLoad(base.nearest_node("end"), (0.0, -1.0), 0.0, jump)]
    pr = Problem(base.reference, "bezier", base.section, "structural", {}, [Support(0, "pin")], loads)
    states = []
    with pytest.raises(SolverError, match="Newton failed"):
        for st in generalized_alpha(pr, 0.2, 1e-3, rho_inf=0.8):
            states.append(st)
    ts = np.array([s.t for s in states])
    print(f"\ninjected failure: {len(states)} states yielded, last t = {ts[-1]:.4f} s")
    assert len(states) >= 2 and ts[0] == 0.0
    assert np.all(np.diff(ts) > 0)
    assert 0.04 < ts[-1] < 0.0505
    # Everything yielded before the failure is a converged step.
    assert max(equation_residual(pr, s) for s in states[1:]) < 1e-6
