"""Flexible mechanisms of rigid bodies, joints and one beam (issue 15): Exudyn and bezbeam side by side.

    .venv/bin/python benchmarks/mechanisms.py [--compare] [--elements 8 16 32] [--repeat 1]
                                              [--mechanisms four_bar double_pendulum slider_crank_torque]
    .venv/bin/python benchmarks/mechanisms.py --per-step 300 [--elements 8 16 32] [--repeat 3]
    .venv/bin/python benchmarks/mechanisms.py --reactions 256 [--elements 8 32]
    .venv/bin/python benchmarks/mechanisms.py --references [--reference 1024] [--repeat 3]
                                              [--output tests/data/exudyn_references.json]

Needs exudyn (``pip install -e '.[bench]'``); without it the script says so and exits 1.

The three mechanisms (SI units; gravity (0, -9.81) unless said; every part at rest at t = 0):

- ``four_bar``: ground pivots O2 = (0, 0), O4 = (0.4, 0); rigid crank O2 -> B = (0, 0.1)
  (mass 0.2, centre (0, 0.05), inertia 0.2 0.1^2/12 about it), its revolute joint to ground
  driven, the relative angle phi(t) = pi (t - 0.5/pi sin(2 pi t)) for t < 0.5 s and
  2 pi (t - 0.25) after (a smooth spin-up to 2 pi rad/s); a flexible coupler B -> C,
  C = (xc, 4 xc - 1.1), xc = (9.6 + sqrt(5.12))/34 (|BC| = 0.4, |O4 C| = 0.3), an
  aluminium strip (E = 7e10, nu = 0.33, rho = 2700, h = 0.004, b = 0.01); a rigid rocker
  O4 -> C (mass 0.3, centre at the middle of O4 C, inertia 0.3 0.3^2/12); revolute joints at
  B, C, O4. t_end 2 s, dt 1e-3 s, rho_inf 0.8. Compared: the rocker angle (of O4 -> its
  centre, unwrapped, rad), the coupler midpoint (x, y) and its transverse deflection ``w``
  from the chord B-C (positive to the chord's left).
- ``double_pendulum``: rigid upper link (0, 0) -> (0.5, 0) (mass 1, centre (0.25, 0),
  inertia 1 0.5^2/12) on a revolute joint to ground at (0, 0); a flexible lower link
  (0.5, 0) -> (1.5, 0) of steel (E = 2.1e11, nu = 0.3, rho = 7800, 0.01 x 0.01) on a
  revolute joint to the upper link at (0.5, 0); released from rest, horizontal. t_end 1 s,
  dt 1e-3 s, rho_inf 0.8 (the issue states no rho_inf for the comparison; with 1 the
  energy is conserved, asserted on bezbeam). Compared: the lower link's tip (x, y) and the
  upper link's angle.
- ``slider_crank_torque``: no gravity; a rigid crank O = (-0.15, 0) -> A = (-0.15, 0.15)
  (mass 0.1, centre (-0.15, 0.075), inertia 0.1 0.15^2/12) on a revolute joint to ground
  at O, turned by a constant torque 0.2 N m from t = 0; a flexible rod A -> S =
  (-0.15 + sqrt(0.0675), 0) (length 0.3) with the section of samples/slider_crank.toml
  (6 mm round steel: EA = 5.654867e6 N, kGA = 1.927795e6 N, EI = 12.72345 N m^2,
  rhoA = 0.2225190 kg/m, rhoI = 5.006678e-7 kg m); a rigid slider (mass 0.03337785,
  inertia 1e-6) centred at S on a prismatic joint to ground along (1, 0), a revolute
  joint rod end - slider at S. t_end 0.3 s, dt 1e-4 s, rho_inf 0.8. The crank turns
  about 0.6 of a revolution in 0.3 s (the issue's "check the crank turns a few times":
  it does not; the numbers are kept). Compared: the crank angle (of O -> its centre,
  unwrapped, rad), the slider's x and the rod midpoint's transverse deflection ``w``.

The rectangle's shear factor is 5/6 (kGA = 5/6 G A); the round rod's kGA is the sample's.

- Exudyn 1.13: the beam is ObjectBeamGeometricallyExact2D (linear, Simo & Vu-Quoc) on N
  equal elements, every rigid body an ObjectRigidBody2D on its own NodeRigidBody2D at its
  centre of mass (reference rotation 0), revolute joints ObjectJointRevolute2D between
  MarkerBodyPosition (body, ground) and MarkerNodePosition (beam end) markers, the prismatic
  joint ObjectJointPrismatic2D (rigid markers; it holds the rotation too), the drive a
  CoordinateConstraint of the crank node's rotation to ground with an offsetUserFunction
  phi(t), the torque a LoadTorqueVector on a MarkerNodeRigid, gravity LoadMassProportional
  on every element and body; generalized-alpha with fixed dt, full Newton, absoluteTolerance
  1e-5, EigenSparse. Sensors: the beam's start, middle (N even) and end nodes, the bodies'
  centres.
- bezbeam: the same mechanism through the Python API (``Problem(bodies=..., body_joints=...)``,
  :func:`bezbeam_run`), a sensor at the beam's reference midpoint.

``--references`` writes, for each mechanism, the Exudyn values at N = --reference (1024)
and the discretisation error estimate of benchmarks/exudyn_references.py (three levels in
N and in dt), Exudyn's values at 8/16/32 elements and its time per step there, into
tests/data/exudyn_references.json under the mechanism's name (the other keys are kept).
``--compare`` prints, at 8/16/32 elements, the largest error of both codes against the
stored reference and the time per step of each code and their ratio (bezbeam / Exudyn);
``--per-step STEPS`` times only the first STEPS steps of each, best of --repeat;
``--reactions N_REF`` compares the revolute joints' reaction forces (bezbeam's
``Problem.reactions``, Exudyn's joint Force) against Exudyn at N_REF elements.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import drive_common as dc  # noqa: E402

HERE = Path(__file__).resolve()
REFERENCES = dc.ROOT / "tests" / "data" / "exudyn_references.json"
COMMAND = ".venv/bin/python benchmarks/mechanisms.py --references"
GRAVITY = (0.0, -9.81)
COARSE = (8, 16, 32)
NEWTON_TOLERANCE = 1e-10
NEWTON = {"residualMode": 1, "relativeTolerance": NEWTON_TOLERANCE}
"""Exudyn's Newton converged on the increment (residualMode 1) to 1e-10: the residual
tolerance 1e-5 of the driven references stops the torque-driven slider-crank after one
iteration (a crank angle 1.1e-6 rad off at 32 elements), and residual tolerances below
about 1e-6 are under the round-off of these stiff beams' forces (the solver fails)."""


def rectangle(E: float, nu: float, rho: float, height: float, width: float) -> dc.Section:
    """Resultants of a rectangle, shear factor 5/6."""
    area, inertia = height * width, width * height**3 / 12
    return dc.Section(
        EA=E * area,
        kGA=5 / 6 * E / (2 * (1 + nu)) * area,
        EI=E * inertia,
        rhoA=rho * area,
        rhoI=rho * inertia,
    )


@dataclass(frozen=True)
class Body:
    """A rigid body: mass, inertia about the centre of mass ``centre`` (reference), and the
    global reference points of its ends (recorded with the reference)."""

    name: str
    mass: float
    inertia: float
    centre: tuple[float, float]
    ends: tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Joint:
    """A joint at the global reference ``point`` between ``a`` and ``b``: each ``"ground"``,
    ``"start"`` / ``"end"`` (the beam's ends) or a body's name. ``angle(t)``: the driven
    relative rotation of ``b`` (a revolute joint to ground). ``direction``: a prismatic
    joint's (``a`` is ground)."""

    kind: str
    a: str
    b: str
    point: tuple[float, float]
    angle: Callable[[float], float] | None = None
    direction: tuple[float, float] | None = None


@dataclass(frozen=True)
class Mechanism:
    name: str
    beam: tuple[tuple[float, float], tuple[float, float]]
    section: dc.Section
    bodies: tuple[Body, ...]
    joints: tuple[Joint, ...]
    compared: tuple[tuple[str, str], ...]
    """``("angle", body)``: the angle of pivot -> centre (unwrapped; the body's revolute
    joint to ground is the pivot); ``("point", "start" | "mid" | "end")``: its x and y;
    ``("x", body)``: the body centre's x; ``("w", "")``: the beam midpoint's transverse
    deflection from the chord."""
    t_end: float
    dt: float
    output: float
    description: str
    quantity: str
    rho_inf: float = 0.8
    gravity: tuple[float, float] | None = GRAVITY
    torques: tuple[tuple[str, float], ...] = ()

    def body(self, name: str) -> int:
        return [b.name for b in self.bodies].index(name)

    def pivot(self, body: str) -> tuple[float, float]:
        for j in self.joints:
            if j.kind == "revolute" and {j.a, j.b} == {"ground", body}:
                return j.point
        raise ValueError(f"{body} has no revolute joint to ground")

    def keys(self) -> tuple[str, ...]:
        out: list[str] = []
        for kind, what in self.compared:
            if kind == "angle":
                out.append(f"{what}_angle")
            elif kind == "point":
                out += [f"{what}_x", f"{what}_y"]
            elif kind == "x":
                out.append(f"{what}_x")
            else:
                out.append("w")
        return tuple(out)


def four_bar_phi(t: float) -> float:
    return float(np.where(t < 0.5, np.pi * (t - 0.5 / np.pi * np.sin(2 * np.pi * t)), 2 * np.pi * (t - 0.25)))


def _four_bar() -> Mechanism:
    xc = (9.6 + np.sqrt(5.12)) / 34
    b, c, o4 = (0.0, 0.1), (float(xc), float(4 * xc - 1.1)), (0.4, 0.0)
    return Mechanism(
        name="four_bar",
        beam=(b, c),
        section=rectangle(7e10, 0.33, 2700.0, 0.004, 0.01),
        bodies=(
            Body("crank", 0.2, 0.2 * 0.1**2 / 12, (0.0, 0.05), ((0.0, 0.0), b)),
            Body("rocker", 0.3, 0.3 * 0.3**2 / 12, (0.5 * (o4[0] + c[0]), 0.5 * c[1]), (o4, c)),
        ),
        joints=(
            Joint("revolute", "ground", "crank", (0.0, 0.0), angle=four_bar_phi),
            Joint("revolute", "crank", "start", b),
            Joint("revolute", "end", "rocker", c),
            Joint("revolute", "ground", "rocker", o4),
        ),
        compared=(("angle", "rocker"), ("point", "mid"), ("w", "")),
        t_end=2.0,
        dt=1e-3,
        output=4e-3,
        description=(
            "Four-bar linkage with a flexible coupler, crank driven (issue 15): O2 = (0, 0), O4 = (0.4, 0);"
            " rigid crank O2-B, B = (0, 0.1), 0.2 kg; aluminium strip coupler B-C, |BC| = 0.4 m, 4 x 10 mm;"
            " rigid rocker O4-C, |O4 C| = 0.3 m, 0.3 kg; crank angle pi (t - sin(2 pi t)/(2 pi)) up to 0.5 s,"
            " then 2 pi rad/s; gravity (benchmarks/mechanisms.py)"
        ),
        quantity=(
            "rocker_angle: angle of O4 -> the rocker's centre (rad, unwrapped); mid_x, mid_y: the coupler"
            " midpoint (m); w: its transverse deflection from the chord B-C, positive to the left (m)"
        ),
    )


def _double_pendulum() -> Mechanism:
    return Mechanism(
        name="double_pendulum",
        beam=((0.5, 0.0), (1.5, 0.0)),
        section=rectangle(2.1e11, 0.3, 7800.0, 0.01, 0.01),
        bodies=(Body("upper", 1.0, 1.0 * 0.5**2 / 12, (0.25, 0.0), ((0.0, 0.0), (0.5, 0.0))),),
        joints=(
            Joint("revolute", "ground", "upper", (0.0, 0.0)),
            Joint("revolute", "upper", "start", (0.5, 0.0)),
        ),
        compared=(("point", "end"), ("angle", "upper")),
        t_end=1.0,
        dt=1e-3,
        output=4e-3,
        description=(
            "Double pendulum (issue 15): rigid upper link (0, 0)-(0.5, 0), 1 kg, revolute to ground at (0, 0);"
            " flexible steel lower link (0.5, 0)-(1.5, 0), 10 x 10 mm, revolute to the upper link; released"
            " from rest horizontal under gravity (benchmarks/mechanisms.py)"
        ),
        quantity="end_x, end_y: the lower link's tip (m); upper_angle: the upper link's angle (rad)",
    )


def _slider_crank_torque() -> Mechanism:
    o, a, s = (-0.15, 0.0), (-0.15, 0.15), (float(-0.15 + np.sqrt(0.0675)), 0.0)
    return Mechanism(
        name="slider_crank_torque",
        beam=(a, s),
        section=dc.Section(EA=5.654867e6, kGA=1.927795e6, EI=12.72345, rhoA=0.2225190, rhoI=5.006678e-7),
        bodies=(
            Body("crank", 0.1, 0.1 * 0.15**2 / 12, (-0.15, 0.075), (o, a)),
            Body("slider", 0.03337785, 1e-6, s, (s, s)),
        ),
        joints=(
            Joint("revolute", "ground", "crank", o),
            Joint("revolute", "crank", "start", a),
            Joint("revolute", "end", "slider", s),
            Joint("prismatic", "ground", "slider", s, direction=(1.0, 0.0)),
        ),
        torques=(("crank", 0.2),),
        gravity=None,
        compared=(("angle", "crank"), ("x", "slider"), ("w", "")),
        t_end=0.3,
        dt=1e-4,
        output=1.2e-3,
        description=(
            "Slider-crank turned by a torque (issue 15), no gravity: rigid crank O-A, O = (-0.15, 0),"
            " A = (-0.15, 0.15), 0.1 kg, torque 0.2 N m; flexible rod A-S (0.3 m, the section of"
            " samples/slider_crank.toml); rigid slider at S, 0.0334 kg, prismatic along x"
            " (benchmarks/mechanisms.py)"
        ),
        quantity=(
            "crank_angle: angle of O -> the crank's centre (rad, unwrapped); slider_x: the slider's x (m);"
            " w: the rod midpoint's transverse deflection from the chord A-S, positive to the left (m)"
        ),
    )


MECHANISMS: dict[str, Mechanism] = {
    m.name: m for m in (_four_bar(), _double_pendulum(), _slider_crank_torque())
}


def signals(mech: Mechanism, out: dict) -> dict:
    """The compared signals from the positions ``out["start" | "mid" | "end" | body]``."""
    for kind, what in mech.compared:
        if kind == "angle":
            d = out[what] - np.asarray(mech.pivot(what))
            out[f"{what}_angle"] = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        elif kind == "point":
            out[f"{what}_x"], out[f"{what}_y"] = out[what][:, 0], out[what][:, 1]
        elif kind == "x":
            out[f"{what}_x"] = out[what][:, 0]
        else:
            out["w"] = dc.transverse(out["start"], out["end"], out["mid"])
    return out


def exudyn_run(
    mech: Mechanism,
    elements: int,
    dt: float | None = None,
    t_end: float | None = None,
    absolute_tolerance: float = NEWTON_TOLERANCE,
    rho_inf: float | None = None,
    newton: dict | None = NEWTON,
    reactions: bool = False,
) -> dict:
    """The mechanism in Exudyn: ``{"t", the signals, "start", "mid", "end", body: (n, 2), wall_s, ...}``;
    ``reactions``: also ``"revolute<i>"`` (n, 2), the force side ``a`` of the mechanism's
    joint ``i`` exerts on side ``b`` (minus the joint's Force output, which is the force
    on its first marker's body)."""
    if elements % 2:
        raise ValueError("Exudyn's midpoint is a node: N must be even")
    dt, t_end = dt or mech.dt, t_end or mech.t_end
    model = dc.Model()
    nodes = model.beam(*mech.beam, elements, mech.section)
    if mech.gravity is not None:
        model.gravity(mech.gravity)
    parts = {}
    for b in mech.bodies:
        node, body = model.rigid_body(b.centre, b.mass, b.inertia)
        parts[b.name] = (node, body, np.asarray(b.centre))
        if mech.gravity is not None:
            model.body_gravity(body, mech.gravity)
    ends = {"start": nodes[0], "end": nodes[-1]}

    def marker(side: str, point, rigid: bool = False) -> int:
        if side == "ground":
            return model.body_point(model.ground_body, point, rigid)
        if side in ends:
            return model.node_point(ends[side])
        node, body, centre = parts[side]
        return model.body_point(body, np.asarray(point) - centre, rigid)

    for i, j in enumerate(mech.joints):
        if j.kind == "revolute":
            joint = model.revolute(marker(j.a, j.point), marker(j.b, j.point))
            if reactions:
                model.object_sensor(f"revolute{i}", joint)
            if j.angle is not None:
                assert j.a == "ground", "a drive turns a body against ground"
                model.hold(parts[j.b][0], 2, j.angle)
        elif j.kind == "prismatic":
            assert j.a == "ground" and j.direction is not None
            model.prismatic(marker(j.a, j.point, True), marker(j.b, j.point, True), j.direction)
        else:
            raise ValueError(j.kind)
    for name, value in mech.torques:
        model.torque(parts[name][0], value)
    for name, node in (("start", nodes[0]), ("mid", nodes[elements // 2]), ("end", nodes[-1])):
        model.sensor(name, node)
    for name, (node, _, _) in parts.items():
        model.sensor(name, node)
    out = model.solve(
        dt,
        t_end,
        mech.output,
        mech.rho_inf if rho_inf is None else rho_inf,
        absolute_tolerance,
        newton=newton,
    )
    for name in ("start", "mid", "end", *parts):
        out[name] = out[name][:, :2]
    for name in [k for k in out if k.startswith("revolute")]:
        out[name] = -out[name][:, :2]
    return signals(mech, out)


def study_module(mech: Mechanism) -> SimpleNamespace:
    """What benchmarks/exudyn_references.study expects of a problem's module."""
    return SimpleNamespace(
        __name__="mechanisms",
        RHO_INF=mech.rho_inf,
        exudyn_run=lambda n, dt, t_end: exudyn_run(mech, n, dt, t_end),
    )


class FourBarAngle:
    """The four-bar's crank drive ``phi(t)`` with its derivatives (a bezbeam time function)."""

    def __call__(self, t: float) -> float:
        return self.derivatives(t)[0]

    def derivatives(self, t: float) -> tuple[float, float, float]:
        if t < 0.5:
            w = 2 * np.pi * t
            return np.pi * t - 0.5 * np.sin(w), np.pi * (1 - np.cos(w)), 2 * np.pi**2 * np.sin(w)
        return 2 * np.pi * (t - 0.25), 2 * np.pi, 0.0


DRIVES = {four_bar_phi: FourBarAngle()}


@dataclass
class BezbeamModel:
    """A mechanism as a bezbeam Problem, with what the tests measure on its states."""

    mech: Mechanism
    problem: object
    sensors: list
    attachments: list  # per joint: (joint, Attachment a, Attachment b)

    def positions(self, q: np.ndarray) -> dict:
        """The beam's start, middle and end and the bodies' centres at ``q``."""
        pr = self.problem
        beam = pr.positions(q[: pr.mesh.ndof], self.sensors)
        out = {s.name: beam[i] for i, s in enumerate(self.sensors)}
        for i, b in enumerate(self.mech.bodies):
            out[b.name] = q[pr.mechanism.dofs(i)[:2]]
        return out

    def drift(self, q: np.ndarray) -> float:
        """The largest violation of a joint at ``q`` (m; attachment points apart, a
        prismatic's slide off its line) and of ``|e| = 1`` (times the mechanism's size)."""
        pr, worst = self.problem, 0.0
        for j, a, b in self.attachments:
            (Da, da), (Db, db) = pr.attachment_point(a), pr.attachment_point(b)
            gap = (Db @ q + db) - (Da @ q + da)
            if j.kind == "prismatic":
                d = np.asarray(j.direction) / np.linalg.norm(j.direction)
                gap = np.array([d[0] * gap[1] - d[1] * gap[0]])
            worst = max(worst, float(np.abs(gap).max()))
        size = float(pr.mesh.lengths.sum())
        for i in range(len(self.mech.bodies)):
            c, s_ = q[pr.mechanism.dofs(i)[2:]]
            worst = max(worst, size * abs(np.hypot(c, s_) - 1.0))
        return worst

    def energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """The kinetic energy and the total: kinetic + strain + gravity potential (the
        gravity force is constant: its potential is ``-f_g . (q - q0)``)."""
        pr = self.problem
        strain = pr.internal(q, tangent=False)[0]
        kinetic = float(0.5 * v @ (pr.M @ v))
        return kinetic, float(kinetic + strain - pr.gravity_force @ (q - pr.q0))


def bezbeam_model(mech: Mechanism, elements: int, element: str = "bezier") -> BezbeamModel:
    """The mechanism through bezbeam's Python API: ``Problem(bodies=..., body_joints=...)``."""
    from bezbeam.isogeo import chain_from_line, mesh_chain
    from bezbeam.solver.bodies import Attachment, BodyJoint, BodyTorque, RigidBody
    from bezbeam.solver.loads import Gravity
    from bezbeam.solver.problem import Problem
    from bezbeam.solver.section import Section
    from bezbeam.study.mechanism import attachment, structure_size

    reference = mesh_chain(chain_from_line(list(mech.beam[0]), list(mech.beam[1])), elements=elements)
    s = mech.section
    section = Section(EA=s.EA, kGA=s.kGA, EI=s.EI, rhoA=s.rhoA, rhoI=s.rhoI)
    bodies = [RigidBody(b.name, b.mass, b.inertia, b.centre) for b in mech.bodies]
    index, size = {b.name: i for i, b in enumerate(mech.bodies)}, structure_size(reference)

    def side(name: str, point) -> Attachment:  # a beam end is the node at its point
        return attachment("beam" if name in ("start", "end") else name, point, index, reference, size)

    attachments, joints = [], []
    for i, j in enumerate(mech.joints):
        a, b = side(j.a, j.point), side(j.b, j.point)
        attachments.append((j, a, b))
        joints.append(
            BodyJoint(
                f"{j.kind}{i}",
                j.kind,
                a,
                b,
                direction=j.direction,
                angle=DRIVES[j.angle] if j.angle is not None else None,
            )
        )
    problem = Problem(
        reference,
        element,
        section,
        "structural",
        {},
        [],
        [Gravity(mech.gravity)] if mech.gravity is not None else [],
        bodies=bodies,
        body_joints=joints,
        torques=[BodyTorque(mech.body(name), value) for name, value in mech.torques],
    )
    middle = 0.5 * (np.asarray(mech.beam[0]) + np.asarray(mech.beam[1]))
    sensors = [problem.sensor("start", "start"), problem.sensor("mid", middle), problem.sensor("end", "end")]
    return BezbeamModel(mech, problem, sensors, attachments)


def bezbeam_run(
    mech: Mechanism,
    elements: int,
    dt: float | None = None,
    t_end: float | None = None,
    rho_inf: float | None = None,
    element: str = "bezier",
    engine: str = "auto",
    drift: bool = False,
    energy: bool = False,
    reactions: bool = False,
) -> dict:
    """The mechanism in bezbeam, as :func:`exudyn_run`; ``drift``, ``energy``: also
    :meth:`BezbeamModel.drift` and :meth:`BezbeamModel.energy` at every step (at the
    times ``"t_all"``)."""
    from bezbeam.solver.dynamics import generalized_alpha

    dt, t_end = dt or mech.dt, t_end or mech.t_end
    model = bezbeam_model(mech, elements, element)
    every = dc.every(dt, mech.output)
    rows: dict[str, list] = {"t": []}
    drifts: list[float] = []
    energies: list[tuple[float, float]] = []
    t_all: list[float] = []
    start, cpu = time.perf_counter(), time.process_time()
    steps = iterations = 0
    rho = mech.rho_inf if rho_inf is None else rho_inf
    for state in generalized_alpha(model.problem, t_end, dt, rho_inf=rho, engine=engine):
        steps, iterations = state.step, iterations + state.iterations
        t_all.append(state.t)
        if drift:
            drifts.append(model.drift(state.q))
        if energy:
            energies.append(model.energy(state.q, state.v))
        if state.step % every == 0:
            rows["t"].append(round(state.t, 9))
            for name, value in model.positions(state.q).items():
                rows.setdefault(name, []).append(value)
            if reactions:  # Problem.reactions: the force of side a on side b of each joint
                forces = model.problem.reactions(state.q, state.v, state.qdd, state.t, state.multipliers)
                for name, value in forces.items():
                    if name.startswith("revolute"):
                        rows.setdefault(name, []).append(value)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    out: dict = {k: np.asarray(v) for k, v in rows.items()}
    out.update(wall_s=wall, cpu_s=cpu, steps=steps, iterations=iterations)
    parts = np.asarray(energies).reshape(-1, 2)
    out.update(t_all=np.asarray(t_all), drift=np.asarray(drifts), kinetic=parts[:, 0], energy=parts[:, 1])
    return signals(mech, out)


def parameters(mech: Mechanism) -> dict:
    """The mechanism's numbers, for the reference file."""
    return {
        "beam": {"start": list(mech.beam[0]), "end": list(mech.beam[1]), **vars(mech.section)},
        "bodies": [
            {
                "name": b.name,
                "mass": b.mass,
                "inertia": b.inertia,
                "centre": list(b.centre),
                "ends": [list(e) for e in b.ends],
            }
            for b in mech.bodies
        ],
        "joints": [
            {
                "kind": j.kind,
                "a": j.a,
                "b": j.b,
                "point": list(j.point),
                **({"direction": list(j.direction)} if j.direction else {}),
                **({"driven": True} if j.angle else {}),
            }
            for j in mech.joints
        ],
        "torques": [{"body": name, "torque": value} for name, value in mech.torques],
        "gravity": list(mech.gravity) if mech.gravity else None,
        "output": mech.output,
    }


def exudyn_timing(mech: Mechanism, elements: int, repeat: int) -> dict:
    """Best of ``repeat`` runs: its values and its time per step (the time loop alone)."""
    best = min((exudyn_run(mech, elements) for _ in range(repeat)), key=lambda r: r["wall_s"])
    best["ms_per_step"] = 1e3 * best["wall_s"] / best["steps"]
    best["newton_per_step"] = best["iterations"] / best["steps"]
    return best


def write_references(names: list[str], elements: int, output: Path, repeat: int) -> None:
    import exudyn_references as er

    data = json.loads(output.read_text()) if output.exists() else {}
    for name in names:
        mech = MECHANISMS[name]
        times = [round(mech.output * i, 9) for i in range(dc.steps_of(mech.output, mech.t_end) + 1)]
        entry, _ = er.study(
            name,
            study_module(mech),
            elements=elements,
            dt=mech.dt,
            t_end=mech.t_end,
            times=times,
            keys=mech.keys(),
            scenario_settings=(COARSE[-1], mech.dt),
            description=mech.description,
            quantity=mech.quantity,
        )
        entry["command"] = COMMAND
        entry["newton_absolute_tolerance"] = NEWTON_TOLERANCE
        entry["newton"] = (
            "full, residualMode = 1 (the Newton increment), relative and absolute tolerance 1e-10"
        )
        entry["parameters"] = parameters(mech)
        at_elements = {}
        for n in COARSE:
            run = exudyn_timing(mech, n, repeat)
            at_elements[str(n)] = {
                "values": {k: [float(x) for x in v] for k, v in er._values(run, mech.keys(), times).items()},
                "ms_per_step": round(run["ms_per_step"], 4),
                "newton_per_step": round(run["newton_per_step"], 3),
            }
            print(f"  {name}: N = {n}: {run['ms_per_step']:.3f} ms/step", flush=True)
        entry["at_elements"] = at_elements
        entry["timing_note"] = (
            f"ms_per_step: Exudyn's time loop (SolveDynamic) per step, best of {repeat}, one thread, on the"
            " project's 2-core machine shared with other jobs"
        )
        data[name] = entry
        output.write_text(json.dumps(data, indent=1) + "\n")
        print(f"wrote {name} into {output}: max error estimates {entry['max_error_estimate']}", flush=True)


def errors(mech: Mechanism, run: dict, entry: dict) -> dict[str, float]:
    """The largest difference of each signal of ``run`` from the stored reference (over
    the reference's times up to the run's end)."""
    keep = [i for i, t in enumerate(entry["times"]) if t <= run["t"][-1] + 1e-9]
    times = [entry["times"][i] for i in keep]
    return {
        k: float(np.abs(dc.at(run, k, times) - np.asarray(entry["values"][k])[keep]).max())
        for k in mech.keys()
    }


def reaction_table(names: list[str], elements: list[int], reference: int) -> None:
    """The revolute joints' reaction forces of both codes at each N against Exudyn's at
    ``reference`` elements (run here): the largest difference over the run (N)."""
    print(f"\nRevolute joint reactions: largest difference over the run from Exudyn at N = {reference} (N)")
    for name in names:
        mech = MECHANISMS[name]
        ref = exudyn_run(mech, reference, reactions=True)
        joints = [f"revolute{i}" for i, j in enumerate(mech.joints) if j.kind == "revolute"]
        size = max(float(np.abs(ref[k]).max()) for k in joints)
        print(
            f"{name} (largest reaction {size:.3f} N): "
            + ", ".join(f"{k}: {mech.joints[int(k[8:])].a}-{mech.joints[int(k[8:])].b}" for k in joints)
        )
        print(f"{'N':>5} {'code':>8} " + " ".join(f"{k:>10}" for k in joints))
        for n in elements:
            for code, run in (("exudyn", exudyn_run), ("bezbeam", bezbeam_run)):
                out = run(mech, n, reactions=True)
                cells = " ".join(f"{np.abs(out[k] - ref[k]).max():10.3e}" for k in joints)
                print(f"{n:>5} {code:>8} {cells}", flush=True)


def compare(names: list[str], elements: list[int], path: Path, repeat: int) -> None:
    """Both codes at each N against the stored Exudyn reference (``--references`` first),
    and the time per step (best of ``repeat``) of each code and their ratio."""
    stored = json.loads(path.read_text())
    for name in names:
        mech = MECHANISMS[name]
        if name not in stored:
            print(f"{name}: no reference in {path} (run --references first)")
            continue
        entry = stored[name]
        keys = mech.keys()
        print(
            f"\n{name}: largest error over t in [0, {mech.t_end:g}] s against Exudyn at N = {entry['elements']},"
            f" dt = {mech.dt:g} s (both codes at that dt); ms per step (the time loop, best of {repeat})"
        )
        print(
            f"{'code':>8} {'N':>5} "
            + " ".join(f"{k:>13}" for k in keys)
            + f" {'ms/step':>9} {'its':>5} {'ratio':>6}"
        )
        for n in elements:
            timing = {}
            for code, run in (("exudyn", exudyn_run), ("bezbeam", bezbeam_run)):
                try:
                    best = min((run(mech, n) for _ in range(repeat)), key=lambda r: r["wall_s"])
                except Exception as error:  # noqa: BLE001 - report and go on
                    print(f"{code:>8} {n:>5} {dc.CANNOT}: {type(error).__name__}: {error}")
                    continue
                timing[code] = 1e3 * best["wall_s"] / best["steps"]
                err = errors(mech, best, entry)
                ratio = (
                    f"{timing[code] / timing['exudyn']:6.2f}"
                    if code == "bezbeam" and "exudyn" in timing
                    else ""
                )
                print(
                    f"{code:>8} {n:>5} "
                    + " ".join(f"{err[k]:13.3e}" for k in keys)
                    + f" {timing[code]:9.4f} {best['iterations'] / best['steps']:5.2f} {ratio:>6}",
                    flush=True,
                )


def per_step(names: list[str], elements: list[int], steps: int, repeat: int) -> None:
    """Time per step of both codes over the first ``steps`` steps (the time loop alone,
    best of ``repeat``) and their ratio."""
    print(f"\nTime per step over the first {steps} steps, best of {repeat} (the time loop alone)")
    print(
        f"{'mechanism':>20} {'N':>4} {'bezbeam ms':>11} {'its':>5} {'Exudyn ms':>10} {'its':>5} {'ratio':>6}"
    )
    for name in names:
        mech = MECHANISMS[name]
        t_end = steps * mech.dt
        for n in elements:
            cells = []
            for run in (bezbeam_run, exudyn_run):
                best = min((run(mech, n, mech.dt, t_end) for _ in range(repeat)), key=lambda r: r["wall_s"])
                cells.append((1e3 * best["wall_s"] / best["steps"], best["iterations"] / best["steps"]))
            (b, bi), (e, ei) = cells
            print(f"{name:>20} {n:>4} {b:11.3f} {bi:5.2f} {e:10.4f} {ei:5.2f} {b / e:6.1f}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--mechanisms", nargs="+", choices=list(MECHANISMS), default=list(MECHANISMS))
    parser.add_argument("--references", action="store_true", help="write the Exudyn references")
    parser.add_argument(
        "--compare", action="store_true", help="the error table of both codes and the time ratio"
    )
    parser.add_argument("--reference", type=int, default=1024, help="elements of the converged reference")
    parser.add_argument("--elements", type=int, nargs="+", default=list(COARSE))
    parser.add_argument(
        "--per-step", type=int, metavar="STEPS", help="time per step over the first STEPS steps"
    )
    parser.add_argument(
        "--reactions",
        type=int,
        metavar="N_REF",
        help="the joints' reactions against Exudyn at N_REF elements",
    )
    parser.add_argument("--output", type=Path, default=REFERENCES)
    parser.add_argument(
        "--repeat",
        type=int,
        help="runs per timing, the best (default: 3 for Exudyn's in --references, 1 in --compare)",
    )
    args = parser.parse_args()
    try:
        label = dc.exudyn_label()
    except RuntimeError as error:
        parser.exit(1, f"{error}\n")
    print(f"Flexible mechanisms of issue 15; {label}, ObjectBeamGeometricallyExact2D", flush=True)
    if args.references:
        write_references(args.mechanisms, args.reference, args.output, args.repeat or 3)
    if args.per_step:
        per_step(args.mechanisms, args.elements, args.per_step, args.repeat or 3)
    if args.reactions:
        reaction_table(args.mechanisms, args.elements, args.reactions)
    if args.compare or not (args.references or args.per_step or args.reactions):
        compare(args.mechanisms, args.elements, args.output, args.repeat or 1)


if __name__ == "__main__":
    main()
