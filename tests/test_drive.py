"""Prescribed support motion, sliders and initial states in the solver (issue 14).

The references are independent of the program: rigid-body motions (exact), the work
of the drive against the change of energy, the dt convergence rate against a run with
a much smaller step, the rigid pendulum's equation of motion, the analytic static
deflection of a settled support and the frequencies of a clamped-pinned beam.
Run with ``-s`` to see the measured numbers.
"""

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.drives import Motion, rigid_velocity, rotation
from bezbeam.solver.dynamics import generalized_alpha, make_engine
from bezbeam.solver.loads import Constant as Value
from bezbeam.solver.loads import Gravity
from bezbeam.solver.modes import solve_modes
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.section import Material, Section
from bezbeam.solver.static import solve_static
from mechanism_parts import Poly


@dataclass(frozen=True)
class SpinUp:
    """The hub angle of Simo & Vu-Quoc (1986): spun up to ``w`` over ``T`` seconds."""

    w: float = 4.0
    T: float = 15.0

    def __call__(self, t):
        return self.derivatives(t)[0]

    def derivatives(self, t):
        w, T = self.w, self.T
        if t < T:
            a = 2 * np.pi / T
            return (
                w / T * (t * t / 2 + (np.cos(a * t) - 1) / a**2),
                w / T * (t - np.sin(a * t) / a),
                w / T * (1 - np.cos(a * t)),
            )
        return w * (t - T / 2), w, 0.0


STIFF = Section(EA=1e8, kGA=4e7, EI=1e5, rhoA=1.0, rhoI=1e-4)
# the spin-up beam: L = 10 m, EA = 2.8e7 N, EI = 1.4e4 N m^2, rho A = 1.2 kg/m
SPIN = Section(EA=2.8e7, kGA=1e7, EI=1.4e4, rhoA=1.2, rhoI=1.2 * 1.4e4 / 2.8e7)


def line(length=1.0, elements=4, continuity="C1", start=(0.0, 0.0), angle=0.0):
    end = np.asarray(start) + length * np.array([np.cos(angle), np.sin(angle)])
    return mesh_chain(chain_from_line(list(start), list(end)), elements=elements, continuity=continuity)


def tip(problem, q):
    return problem.positions(q, [problem.sensor("end", "end")])[0]


def spinning_beam(element="bezier", elements=8, continuity="C1"):
    return Problem(
        line(10.0, elements, continuity),
        element,
        SPIN,
        "structural",
        {},
        [Support(0, "clamp", Motion(angle=SpinUp()))],
        [],
    )


def drive_work(problem, states):
    """The work of the drives, ``integral (M qdd + Q - f) . h' dt`` (trapezoidal): the
    reaction's generalized force times the prescribed velocity."""
    work, previous = 0.0, None
    for s in states:
        _, Q, _ = problem.internal(s.q, tangent=False)
        f, _ = problem.loads.force(s.q, s.t, 1.0, tangent=False)
        power = (problem.M @ s.qdd + Q - f) @ problem.drive.rates(s.t)[1]
        if previous is not None:
            work += 0.5 * (power + previous[1]) * (s.t - previous[0])
        previous = (s.t, power)
    return work


# -- rigid motions -------------------------------------------------------------------


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_translating_clamp_carries_the_beam_rigidly(element):
    """A clamp driven at constant velocity, the beam started with it: a rigid translation,
    exact but for the Newton tolerance."""
    pr = Problem(
        line(),
        element,
        STIFF,
        "structural",
        {},
        [Support(0, "clamp", Motion(Poly((0.0, 1.5)), Poly((0.0, -0.5))))],
        [],
    )
    v0 = rigid_velocity(pr.mesh, pr.q0, velocity=(1.5, -0.5))
    assert np.abs(pr.velocity_mismatch(v0)).max() == 0.0
    for engine in ("compiled", "numpy"):
        states = list(generalized_alpha(pr, 0.2, 0.01, v0=v0, engine=engine))
        for s in states:
            moved = rigid_velocity(pr.mesh, pr.q0, velocity=(1.5 * s.t, -0.5 * s.t))
            assert np.abs(s.q - pr.q0 - moved).max() < 1e-12
            assert np.abs(s.v - v0).max() < 1e-7  # velocities carry the Newton tolerance / h


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_rotating_clamp_turns_a_stiff_beam_rigidly(element):
    """A clamp driven at ``angle = w t`` on a stiff beam started with the rigid angular
    velocity, no gravity: the coordinates follow the rotated reference and the kinetic
    energy is ``1/2 (rho A L^3/3 + rho I L) w^2`` -- but for the stretch the rotation
    needs (``rho A w^2 L^3 / EA`` ~ 4e-8 m here: the beam starts unstretched, so that
    much axial vibration rides on it) and the integrator's error."""
    w = 2.0
    pr = Problem(
        line(), element, STIFF, "structural", {}, [Support(0, "clamp", Motion(angle=Poly((0.0, w))))], []
    )
    v0 = rigid_velocity(pr.mesh, pr.q0, angular_velocity=w)
    assert np.abs(pr.velocity_mismatch(v0)).max() == 0.0
    kinetic = 0.5 * w**2 * (STIFF.rhoA / 3 + STIFF.rhoI)
    assert pr.energies(pr.q0, v0)["kinetic"] == pytest.approx(kinetic, rel=1e-13)
    deviations, energy_errors = [], []
    for dt in (1e-2, 2.5e-3):
        dev = err = 0.0
        states = list(generalized_alpha(pr, 0.5, dt, v0=v0, tol=1e-12))
        for s in states:
            turned = (pr.q0.reshape(-1, 2) @ rotation(w * s.t).T).reshape(-1)
            dev = max(dev, np.abs(s.q - turned).max())
            err = max(err, abs(pr.energies(s.q, s.v)["kinetic"] / kinetic - 1))
        deviations.append(dev)
        energy_errors.append(err)
    work = drive_work(pr, states)  # a steady rotation: the drive does (almost) no work
    change = pr.energies(states[-1].q, states[-1].v)["total"] - kinetic
    print(f"\nrigid rotation ({element}): |q - R q0| {deviations}, kinetic energy error {energy_errors}")
    print(f"work of the drive {work:.2e} J, change of energy {change:.2e} J (kinetic {kinetic:.4f} J)")
    assert abs(work) < 1e-4 * kinetic and abs(work - change) < 2e-5 * kinetic
    assert deviations[-1] < 2e-7
    assert energy_errors[-1] < 3e-5
    assert energy_errors[0] > 5 * energy_errors[1]


# -- the spin-up beam: energy, dt convergence, both elements, both engines -------------


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_spin_up_work_of_the_drive_balances_the_energy(element):
    """No damping, no gravity: the work of the hub's drive equals the change of kinetic
    and strain energy; the mismatch falls as dt^2 (rho_inf = 1: no numerical damping)."""
    pr = spinning_beam(element)
    mismatch = []
    for dt in (2e-2, 1e-2):
        states = list(generalized_alpha(pr, 2.0, dt, rho_inf=1.0, tol=1e-12))
        work = drive_work(pr, states)
        change = pr.energies(states[-1].q, states[-1].v)["total"] - pr.energies(pr.q0)["total"]
        mismatch.append(abs(change - work) / work)
        print(f"\nspin-up {element}, dt {dt}: work {work:.6f} J, energy change {change:.6f} J")
    print(f"relative mismatch {mismatch}")
    assert work > 0.5
    assert mismatch[-1] < 1e-4
    assert mismatch[0] / mismatch[1] > 3.5


def test_spin_up_generalized_alpha_agrees_with_radau():
    """The drive through SciPy's Radau (its own step control, the same reduced forces):
    the tip paths agree to the integrators' accuracy."""
    from bezbeam.solver.dynamics import solve_ivp_states

    pr = spinning_beam("bezier", elements=4)
    # rtol 1e-6: at SciPy's 1e-8 Radau's step control stalls on this stiff beam with the
    # element-mean axial strain (steps of round-off size; 1e-6 or the pointwise axial
    # strain at 1e-8 finish in seconds), far below the accuracy compared here
    radau = list(solve_ivp_states(pr, 1.0, 0.05, "Radau", rtol=1e-6))
    alpha = list(generalized_alpha(pr, 1.0, 0.005, tol=1e-12))[::10]
    diff = max(np.linalg.norm(tip(pr, a.q) - tip(pr, b.q)) for a, b in zip(radau, alpha))
    moved = np.linalg.norm(tip(pr, radau[-1].q) - tip(pr, pr.q0))
    print(f"\nspin-up, Radau vs generalized-alpha: tip moved {moved:.3e} m, largest difference {diff:.1e} m")
    assert len(radau) == len(alpha) and moved > 1e-3
    assert diff < 1e-3 * moved


def test_spin_up_is_second_order_in_dt():
    pr = spinning_beam("bezier", elements=6)

    def tip_at(dt):
        *_, s = generalized_alpha(pr, 1.0, dt, rho_inf=0.8, tol=1e-13, modified=False)
        return tip(pr, s.q)

    reference = tip_at(0.05 / 64)
    dts = 0.05 / np.array([1, 2, 4, 8])
    errors = np.array([np.linalg.norm(tip_at(dt) - reference) for dt in dts])
    rate = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    print(f"\nspin-up dt convergence: dt {dts.tolist()}, tip errors {errors.tolist()}, rate {rate:.3f}")
    assert np.all(np.diff(errors) < 0)
    assert 1.8 <= rate <= 2.3


def test_spin_up_bezier_and_ancf_agree():
    a = list(generalized_alpha(spinning_beam("bezier"), 1.0, 0.02, tol=1e-13))
    b = list(generalized_alpha(spinning_beam("ancf"), 1.0, 0.02, tol=1e-13))
    pa, pb = spinning_beam("bezier"), spinning_beam("ancf")
    assert max(np.linalg.norm(tip(pa, x.q) - tip(pb, y.q)) for x, y in zip(a, b)) < 1e-9


@pytest.mark.parametrize(("element", "continuity"), [("bezier", "C1"), ("ancf", "C1"), ("bezier", "C0")])
def test_spin_up_engines_take_the_same_path(element, continuity):
    pr = spinning_beam(element, 8, continuity)
    assert make_engine(pr).name == "compiled"
    a = list(generalized_alpha(pr, 1.0, 0.02, engine="compiled"))
    b = list(generalized_alpha(pr, 1.0, 0.02, engine="numpy"))
    assert [s.iterations for s in a] == [s.iterations for s in b]
    for x, y in zip(a, b):
        assert np.abs(x.q - y.q).max() < 1e-11 and np.abs(x.v - y.v).max() < 1e-9
        assert np.abs(x.qdd - y.qdd).max() < 1e-6


# -- sliders -----------------------------------------------------------------------------


def slider_pendulum(direction=(1.0, 0.5), element="bezier", motion=None):
    """A flexible bar hanging from a slider on an inclined line, released under gravity."""
    section = Section(EA=1e6, kGA=4e5, EI=50.0, rhoA=2.0, rhoI=1e-4)
    ref = line(1.0, 6, angle=-1.2)
    return Problem(
        ref,
        element,
        section,
        "structural",
        {},
        [Support(0, "slider", motion, direction)],
        [Gravity((0.0, -9.81))],
    )


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_slider_keeps_the_node_on_its_line(element):
    pr = slider_pendulum(element=element)
    n = np.array([-0.5, 1.0]) / np.hypot(1.0, 0.5)
    start = pr.positions(pr.q0, [pr.sensor("s", "start")])[0]
    a = list(generalized_alpha(pr, 0.5, 5e-3, engine="compiled"))
    b = list(generalized_alpha(pr, 0.5, 5e-3, engine="numpy"))
    assert [s.iterations for s in a] == [s.iterations for s in b]
    off = along = 0.0
    for x, y in zip(a, b):
        node = pr.positions(x.q, [pr.sensor("s", "start")])[0]
        off = max(off, abs(n @ (node - start)))
        along = max(along, np.linalg.norm(node - start))
        assert np.abs(x.q - y.q).max() < 1e-11
    print(f"\nslider ({element}): slid {along:.3f} m, off the line {off:.1e} m")
    assert along > 0.01
    assert off < 1e-14


def test_slider_line_moved_by_a_motion():
    """A slider whose line is carried by ``y = 0.1 t^2``: the node stays on the moving line."""
    pr = slider_pendulum(direction=(1.0, 0.0), motion=Motion(y=Poly((0.0, 0.0, 0.1))))
    y0 = pr.positions(pr.q0, [pr.sensor("s", "start")])[0][1]
    a = list(generalized_alpha(pr, 0.3, 5e-3, engine="compiled"))
    b = list(generalized_alpha(pr, 0.3, 5e-3, engine="numpy"))
    assert [s.iterations for s in a] == [s.iterations for s in b]
    for x, y in zip(a, b):
        assert pr.positions(x.q, [pr.sensor("s", "start")])[0][1] - y0 == pytest.approx(
            0.1 * x.t**2, abs=1e-14
        )
        assert np.abs(x.q - y.q).max() < 1e-11


def test_slider_along_the_axis_gives_clamped_pinned_frequencies():
    """A cantilever whose tip slides along the beam's axis: its bending modes are those
    of a clamped-pinned beam, beta L = 3.9266023 (the axial motion is free)."""
    section = Section.rectangle(0.01, 0.01, Material(2.1e11, 0.3, 7800.0))
    ref = line(1.0, 32)
    slider = Problem(
        ref,
        "bezier",
        section,
        "structural",
        {},
        [Support(0, "clamp"), Support(-1, "slider", direction=(2.0, 0.0))],
        [],
    )
    pinned = Problem(ref, "bezier", section, "structural", {}, [Support(0, "clamp"), Support(-1, "pin")], [])
    w_s, w_p = solve_modes(slider, 2).omega, solve_modes(pinned, 2).omega
    exact = 3.9266023**2 * np.sqrt(section.EI / section.rhoA)
    print(
        f"\nclamped-slider omega1 {w_s[0]:.4f}, clamped-pinned {w_p[0]:.4f}, Euler-Bernoulli {exact:.4f} rad/s"
    )
    assert w_s[0] == pytest.approx(exact, rel=2e-3)
    assert w_s[0] == pytest.approx(w_p[0], rel=1e-6)


# -- initial states ------------------------------------------------------------------------


def test_pendulum_started_with_an_angular_velocity_follows_the_rigid_pendulum():
    """A stiff bar pinned at the origin, horizontal, started with angular velocity w:
    its angle follows ``I phi'' = -m g (L/2) cos phi`` (``I = rho A L^3/3 + rho I L``)."""
    w, g, L = 3.0, 9.81, 1.0
    pr = Problem(line(L, 4), "bezier", STIFF, "structural", {}, [Support(0, "pin")], [Gravity((0.0, -g))])
    v0 = rigid_velocity(pr.mesh, pr.q0, angular_velocity=w, center=(0.0, 0.0))
    assert np.abs(pr.velocity_mismatch(v0)).max() == 0.0
    states = list(generalized_alpha(pr, 0.6, 1e-3, v0=v0))
    numpy = list(generalized_alpha(pr, 0.6, 1e-3, v0=v0, engine="numpy"))
    assert [s.iterations for s in states] == [s.iterations for s in numpy]
    assert max(np.abs(a.q - b.q).max() for a, b in zip(states, numpy)) < 1e-11
    inertia = STIFF.rhoA * L**3 / 3 + STIFF.rhoI * L
    moment = STIFF.rhoA * L * g * L / 2
    rigid = solve_ivp(
        lambda t, y: [y[1], -moment / inertia * np.cos(y[0])],
        (0, 0.6),
        [0.0, w],
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    err = max(abs(np.arctan2(*tip(pr, s.q)[::-1]) - rigid.sol(s.t)[0]) for s in states)
    print(f"\npendulum from w = {w} rad/s: largest angle error against the rigid bar {err:.1e} rad")
    highest = max(np.arctan2(*tip(pr, s.q)[::-1]) for s in states)
    assert highest > 0.25  # it swung up, and back down
    assert err < 3e-5  # the stiff bar's own sag under gravity is ~1e-5 rad


def test_start_from_static_equilibrium_stays_at_rest():
    """``solve_static`` at t = 0 then the dynamics from there: the acceleration is ~0 and
    the beam stays where it is."""
    pr = Problem(
        line(1.0, 8),
        "bezier",
        Section(EA=1e6, kGA=4e5, EI=20.0, rhoA=2.0, rhoI=1e-4),
        "structural",
        {},
        [Support(0, "clamp")],
        [Gravity((0.0, -9.81))],
    )
    *_, eq = solve_static(pr, steps=4, t=0.0)
    sag = pr.q0 - eq.q
    states = list(generalized_alpha(pr, 0.1, 1e-3, q0=eq.q))
    print(
        f"\nstatic start: sag {np.abs(sag).max():.3e} m, |qdd0| {np.abs(states[0].qdd).max():.1e}, drift {np.abs(states[-1].q - eq.q).max():.1e} m"
    )
    assert np.abs(sag).max() > 1e-2
    assert np.abs(states[0].qdd).max() < 1e-6 * 9.81
    assert np.abs(states[-1].q - eq.q).max() < 1e-8


def test_inconsistent_initial_velocity_is_measured():
    pr = Problem(line(), "bezier", STIFF, "structural", {}, [Support(0, "pin")], [])
    v = rigid_velocity(pr.mesh, pr.q0, velocity=(1.0, 0.0))
    assert np.abs(pr.velocity_mismatch(v)).max() == pytest.approx(1.0)


# -- statics with motion ---------------------------------------------------------------------


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_turned_clamp_rotates_a_cantilever_rigidly_in_statics(element):
    """A static analysis with the clamp turned by 1 rad and moved: the beam follows
    rigidly, without strain (the motion applied in load steps)."""
    motion = Motion(Value(0.3), Value(-0.2), Value(1.0))
    pr = Problem(line(1.0, 4), element, STIFF, "structural", {}, [Support(0, "clamp", motion)], [])
    *_, last = solve_static(pr, steps=4)
    turned = (pr.q0.reshape(-1, 2) @ rotation(1.0).T).reshape(-1)
    shifted = turned + rigid_velocity(pr.mesh, pr.q0, velocity=(0.3, -0.2))
    assert np.abs(last.q - shifted).max() < 1e-10
    assert pr.internal(last.q, tangent=False)[0] < 1e-12


def test_settled_pin_of_a_clamped_pinned_beam():
    """The pin of a clamped-pinned beam settled by ``delta``: ``w(x) = delta (3 L x^2 -
    x^3)/(2 L^3)``, at mid-span ``5 delta / 16`` (Euler-Bernoulli; shear adds ~1e-6 here,
    the discretisation 2e-3 at 8 elements, 1e-5 at 32)."""
    section = Section(EA=1e9, kGA=1e9, EI=1e3, rhoA=1.0, rhoI=1e-4)
    delta = -1e-4
    pr = Problem(
        line(1.0, 32),
        "bezier",
        section,
        "structural",
        {},
        [Support(0, "clamp"), Support(-1, "pin", Motion(y=Value(delta)))],
        [],
    )
    *_, last = solve_static(pr, steps=1)
    mid = pr.positions(last.q, [pr.sensor("m", (0.5, 0.0))])[0]
    print(f"\nsettled pin: mid-span {mid[1]:.6e} m, analytic {5 * delta / 16:.6e} m")
    assert mid[1] == pytest.approx(5 * delta / 16, rel=1e-4)


def test_modes_with_a_driven_support_are_those_of_the_held_structure():
    ref = line(1.0, 8)
    held = Problem(ref, "bezier", STIFF, "structural", {}, [Support(0, "clamp")], [])
    driven = Problem(
        ref, "bezier", STIFF, "structural", {}, [Support(0, "clamp", Motion(angle=SpinUp()))], []
    )
    assert np.allclose(solve_modes(driven, 3).omega, solve_modes(held, 3).omega, rtol=1e-12)


@pytest.mark.parametrize("kind", ["pin", "slider"])
def test_angle_motion_needs_a_held_section(kind):
    with pytest.raises(ValueError, match="not angle"):
        Problem(
            line(),
            "bezier",
            STIFF,
            "structural",
            {},
            [Support(0, kind, Motion(angle=Value(1.0)), (1.0, 0.0))],
            [],
        )


def test_zero_slider_direction_is_an_error():
    with pytest.raises(ValueError, match="nonzero length"):
        Problem(line(), "bezier", STIFF, "structural", {}, [Support(0, "slider", None, (0.0, 0.0))], [])


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_damping_sees_the_drives_velocity(element):
    """Kelvin-Voigt damping on a clamp driven at ``angle = w t``, the beam started with
    the rigid angular velocity: a rigid rotation has no strain rate, so the damping takes
    no energy -- only if the damping sees the held coordinates moving with the drive (on
    both engines: the compiled one through the element map's rates)."""
    w = 2.0
    options = {"retardation": 0.05}
    pr = Problem(
        line(), element, STIFF, "structural", options, [Support(0, "clamp", Motion(angle=Poly((0.0, w))))], []
    )
    v0 = rigid_velocity(pr.mesh, pr.q0, angular_velocity=w)
    kinetic = 0.5 * w**2 * (STIFF.rhoA / 3 + STIFF.rhoI)
    a = list(generalized_alpha(pr, 0.3, 2.5e-3, v0=v0, engine="compiled", tol=1e-12))
    b = list(generalized_alpha(pr, 0.3, 2.5e-3, v0=v0, engine="numpy", tol=1e-12))
    assert [s.iterations for s in a] == [s.iterations for s in b]
    assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-11
    lost = max(abs(pr.energies(s.q, s.v)["total"] / kinetic - 1) for s in a)
    print(f"\ndamped rigid rotation ({element}): largest energy change {lost:.1e} of the kinetic energy")
    assert lost < 1e-4
