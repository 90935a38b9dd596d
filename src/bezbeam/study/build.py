"""Scenario -> solver problem: the mesh, section, material, supports, loads, joints and
sensors of a :class:`~bezbeam.io.scenario.Scenario` as a
:class:`~bezbeam.solver.problem.Problem`."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import vocabulary as V
from ..errors import FormulaDomainError, GeometryError, InputError
from ..io.scenario import Scenario, SupportSpec
from ..isogeo import as_chain, mesh_chains
from ..solver import loads as solver_loads
from ..solver.drives import Motion, rigid_velocity
from ..solver.graph import components
from ..solver.mass import PointMass
from ..solver.problem import Problem, Support
from ..solver.section import Material, Section

if TYPE_CHECKING:  # imported by the scenarios with torques on bodies
    from ..solver.bodies import BodyTorque


def build_problem(scenario: Scenario) -> Problem:
    """Build the solver problem of ``scenario`` (its sensors attached).

    Raises ``InputError`` (naming the scenario file) for geometry the solver cannot
    mesh, e.g. a corner in a C1 beam, and for contradicting supports.
    """
    file = str(scenario.path)
    try:
        chains = [as_chain(c) for c in scenario.curves]
        reference = mesh_chains(
            chains, elements=scenario.elements, max_length=scenario.max_length, continuity=scenario.continuity
        )
    except GeometryError as exc:
        raise InputError(file, "geometry", str(exc)) from None
    section = scenario_section(scenario)
    options: dict[str, Any]
    if scenario.elastic == "structural":
        options = {
            "curvature": scenario.curvature,
            "axial_strain": scenario.axial_strain,
            "penalty": scenario.penalty,
        }
        if scenario.retardation:
            options["retardation"] = scenario.retardation
    else:
        options = {"poisson_split": scenario.poisson_split}
    supports = [
        Support(reference.nearest_node(s.at), s.type, support_motion(s), s.direction)
        for s in scenario.supports
    ]
    loads: list[Any] = []
    torques: list[BodyTorque] = []
    bodies = [b.name for b in scenario.bodies]
    for ld in scenario.loads:
        time = time_function(ld.time, scenario.t_end if scenario.analysis == "dynamic" else 1.0)
        if ld.type == "torque":
            from ..solver.bodies import BodyTorque

            assert ld.body is not None
            torques.append(BodyTorque(bodies.index(ld.body), ld.torque, time))
        elif ld.type == "gravity":
            loads.append(solver_loads.Gravity(ld.g, time))
        elif ld.type == "distributed":
            beam = None if ld.curve is None else scenario.curve_names.index(ld.curve)
            loads.append(solver_loads.DistributedLoad(ld.q, ld.pressure, beam, time))
        else:
            loads.append(solver_loads.PointLoad(reference.nearest_node(ld.at), ld.force, ld.moment, time))
    joints = find_joints(scenario, reference)
    extra: dict[str, Any] = {}
    if scenario.bodies or scenario.body_joints or scenario.springs or torques:
        from .mechanism import build_mechanism  # (a problem of beams alone is built as before)

        mechanism = build_mechanism(scenario, reference)
        extra = {
            "bodies": mechanism.bodies,
            "body_joints": mechanism.joints,
            "springs": mechanism.springs,
            "torques": torques,
        }
    try:
        problem = Problem(
            reference,
            scenario.element,
            section,
            scenario.elastic,
            options,
            supports,
            loads,
            joints=joints,
            masses=[PointMass(reference.nearest_node(m.at), m.mass, m.inertia) for m in scenario.masses],
            **extra,
        )
    except (GeometryError, ValueError) as exc:  # e.g. contradicting supports, a too thick curved section
        raise InputError(file, "model", str(exc)) from None
    problem.sensors = [problem.sensor(name, at) for name, at in scenario.sensors]
    return problem


def support_motion(spec: SupportSpec) -> Motion | None:
    """The solver's :class:`~bezbeam.solver.drives.Motion` of a support (``None``: held);
    its time functions are the formulas parsed with the file."""
    return Motion(**spec.motion) if spec.motion else None


def check_initial_motion(scenario: Scenario, problem: Problem) -> None:
    """A dynamic run starts from the reference (or, with ``static = true``, from the
    equilibrium with the supports where their motions put them at ``t = 0``): a motion
    that is not zero at ``t = 0`` would make the held coordinates jump, so without a
    static start it is an ``InputError`` naming the key."""
    if scenario.initial.static:
        return
    size = float(problem.mesh.lengths.sum())
    for i, support in enumerate(problem.supports):
        if support.motion is None:
            continue
        try:
            values = support.motion.state(0.0)[0]
        except FormulaDomainError as exc:
            raise InputError(str(scenario.path), f"support[{i}].motion", str(exc)) from None
        for key, value, scale in zip(V.MOTION_KEYS, values, (size, size, 1.0)):
            if abs(value) > 1e-12 * scale:
                raise InputError(
                    str(scenario.path),
                    f"support[{i}].motion.{key}",
                    f"is {value:.6g} at t = 0: the beam starts at its reference, so a motion starts"
                    " at 0 (or set [initial] static = true to start in equilibrium with it)",
                )


def initial_velocity(scenario: Scenario, problem: Problem) -> np.ndarray | None:
    """The initial velocities of every coordinate from ``[initial]``'s rigid velocity
    field (``None`` without one), at the initial configuration (the reference, the
    driven coordinates at ``t = 0``).

    The field must move the supports as they move: at rest where a support holds, at
    a drive's velocity where it drives (e.g. a clamp spun at ``w`` and a field turning
    at ``w`` about it); else an ``InputError`` naming the support -- the velocities are
    not projected silently.
    """
    init = scenario.initial
    if not init.moving:
        return None
    q = problem.expand(problem.elimination.reduce(problem.q0), 0.0)
    n = problem.mesh.ndof
    v = rigid_velocity(problem.mesh, q[:n], init.velocity, init.angular_velocity, init.center)
    if problem.ndof > n:  # rigid bodies: the field at their centres and turning their (c, s),
        poses = q[n:].reshape(-1, 4)  # plus their own velocity and angular velocity
        w, (cx, cy) = init.angular_velocity, init.center
        field = np.column_stack(
            [
                init.velocity[0] - w * (poses[:, 1] - cy),
                init.velocity[1] + w * (poses[:, 0] - cx),
                -w * poses[:, 3],
                w * poses[:, 2],
            ]
        )
        v = np.concatenate([v, field.reshape(-1)]) + problem.v0
    mismatch = np.abs(problem.velocity_mismatch(v, 0.0))
    scale = max(float(np.abs(v).max()), 1e-30)
    bad = np.nonzero(mismatch > 1e-9 * scale)[0]
    if bad.size:
        row = int(bad[0])
        owner = next((i for i, rows in enumerate(problem.support_rows) if row in rows), None)
        where = "a joint" if owner is None else f"support[{owner}] ({problem.supports[owner].kind})"
        raise InputError(
            str(scenario.path),
            "initial",
            f"the velocity field moves {where} at {mismatch[row]:.3g} m/s against what it holds;"
            " start the field so that the supports keep still, or give them a matching motion",
        )
    return v


def scenario_section(scenario: Scenario) -> Section:
    """The solver's section of a scenario: its resultants, or its rectangle and material."""
    r = scenario.resultants
    if r is not None:
        return Section(r.EA, r.kGA, r.EI, r.rhoA, r.rhoI, height=scenario.height)
    assert scenario.E is not None and scenario.rho is not None
    material = Material(scenario.E, scenario.nu, scenario.rho)
    if scenario.area is not None and scenario.inertia is not None:
        return Section.area_inertia(scenario.area, scenario.inertia, material, scenario.shear_coefficient)
    assert scenario.height is not None and scenario.width is not None
    return Section.rectangle(scenario.height, scenario.width, material, scenario.shear_coefficient)


def check_static(scenario: Scenario, problem: Problem) -> None:
    """Refuse, before any step, a static problem the supports do not hold: parts (beams
    joined by joints) that no support reaches, named; then a mechanism (the tangent at
    the reference is singular, e.g. a single pin lets the structure turn)."""
    from scipy.sparse.linalg import splu

    file = str(scenario.path)
    counts = np.asarray(problem.reference.beam_elements)
    first = np.r_[0, np.cumsum(counts + 1)[:-1]]
    n = len(counts)

    def beam_of(node: int) -> int:
        return int(np.searchsorted(first, node, side="right") - 1)

    bodies = list(getattr(problem, "bodies", ()))
    ground = n + len(bodies)  # the parts' graph: beams, then bodies, then ground

    def part_of(side: Any) -> int:
        if side.kind == "node":
            return beam_of(int(side.node))
        return n + int(side.body) if side.kind == "body" else ground

    links = [(beam_of(a), beam_of(b)) for a, b, _ in problem.joints]
    links += [(part_of(j.a), part_of(j.b)) for j in getattr(problem, "body_joints", ())]
    links += [(part_of(j.a), part_of(j.b)) for j in getattr(problem, "springs", ())]
    links += [(beam_of(s.node), ground) for s in problem.supports]
    pairs = np.array(links, dtype=int).reshape(-1, 2)
    parts, label = components(ground + 1, pairs[:, 0], pairs[:, 1])
    held = {int(label[ground])}
    free = [b for b in range(ground) if int(label[b]) not in held]
    if free:
        names = [
            scenario.curve_names[b]
            if b < min(n, len(scenario.curve_names))
            else (bodies[b - n].name if b >= n else f"curve{b}")
            for b in free
        ]
        shown = ", ".join(repr(x) for x in names[:6]) + (
            f" and {len(names) - 6} more" if len(names) > 6 else ""
        )
        k = len({int(label[b]) for b in free})
        what = "curves and bodies" if bodies else "curves"
        if not any(int(label[b]) == int(label[ground]) for b in range(ground)):
            parts -= 1  # ground alone is no part
        raise InputError(
            file,
            "support",
            f"{k} of {parts} connected parts have no support, a static load cannot be carried:"
            f" {what} {shown}; add a [[support]] on each (or import with --loops outer or --loops clamp)",
        )
    if bodies:  # mechanisms with multipliers: the static solver says whether they are held
        return
    # With rigid joints a part is held by a clamp (or fixed), or by pins at two places; a
    # single pin lets it turn. Pin joints may leave mechanisms inside: then the tangent
    # at rest says (its pivots; tiny elements make this test coarse, so only then).
    singular = False
    for part in held:
        mine = [s for s in problem.supports if int(label[beam_of(s.node)]) == part]
        places = {tuple(np.round(problem.reference.node_positions[s.node], 12)) for s in mine}
        if {s.kind for s in mine} == {"pin"} and len(places) < 2:
            singular = True
    sliders = any(s.kind == "slider" for s in problem.supports)
    if not singular and (sliders or any(kind == "pin" for _, _, kind in problem.joints)):
        u0 = problem.elimination.reduce(problem.q0)
        _, K, _ = problem.static_residual(u0, 0.0)
        assert K is not None
        try:
            pivots = np.abs(splu(K.tocsc()).U.diagonal())
            singular = not pivots.min() > 1e-13 * pivots.max()
        except RuntimeError:  # "Factor is exactly singular"
            singular = True
    if singular:
        raise InputError(
            file,
            "support",
            "the supports let the structure move without deforming (a mechanism: the stiffness at rest"
            " is singular), e.g. a single pin lets it turn; clamp it, or add supports",
        )


PAIRWISE_POINTS = 512
"""Up to this many beam ends, :func:`_close_pairs` compares all pairs (NumPy); above, it
builds a k-d tree (scipy.spatial, whose import costs more than the comparison: a tenth
of a second and more of every run's start-up)."""


def _close_pairs(points: np.ndarray, radius: float) -> np.ndarray:
    """``(k, 2)`` index pairs ``i < j`` of the points within ``radius`` of each other."""
    if len(points) > PAIRWISE_POINTS:
        from scipy.spatial import cKDTree

        return cKDTree(points).query_pairs(radius, output_type="ndarray")
    d = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1))
    i, j = np.nonzero(np.triu(d <= radius, k=1))
    return np.stack([i, j], axis=1)


def find_joints(scenario: Scenario, reference: Any) -> list[tuple[int, int, str]]:
    """Joints between the beams: end nodes that coincide (1e-9 of the structure's size).

    Every such meeting is a rigid joint unless a ``[[joint]]`` there says ``pin``; a
    ``[[joint]]`` that is at no meeting of beams is an error. Several beams meeting at
    one point are all joined to the first.
    """
    file = str(scenario.path)
    positions = reference.node_positions
    size = float(np.ptp(positions, axis=0).max()) or 1.0
    counts = np.asarray(reference.beam_elements)
    first = np.r_[0, np.cumsum(counts + 1)[:-1]]
    ends = np.stack([first, first + counts], axis=1).reshape(-1)
    pairs = _close_pairs(positions[ends], 1e-9 * size)
    _, label = components(len(ends), pairs[:, 0], pairs[:, 1])
    by_label: dict[int, list[int]] = {}
    for i, g in enumerate(label.tolist()):  # in order: the first end of a meeting holds the others
        by_label.setdefault(g, []).append(int(ends[i]))
    groups = [g for g in by_label.values() if len(g) > 1]
    kinds = {}
    for i, j in enumerate(scenario.joints):
        hit = [
            k
            for k, g in enumerate(groups)
            if np.linalg.norm(positions[g[0]] - np.array(j.at)) <= V.JOINT_TOLERANCE * size
        ]
        if not hit:
            raise InputError(file, f"{j.key or f'joint[{i}]'}.at", f"no two curves meet at {list(j.at)}")
        kinds[hit[0]] = j.type
    return [(g[0], other, kinds.get(k, "rigid")) for k, g in enumerate(groups) for other in g[1:]]


def time_function(spec: dict, ramp_duration: float) -> Any:
    """The solver's time function of a parsed ``time`` spec; a ramp without its own
    duration lasts ``ramp_duration``; an expression is its formula, parsed at load."""
    kind = spec["type"]
    if kind == "expression":
        return spec["formula"]
    if kind == "constant":
        return solver_loads.constant
    if kind == "ramp":
        return solver_loads.Ramp(spec.get("duration", ramp_duration))
    if kind == "sine":
        return solver_loads.Sine(
            spec["frequency"], spec.get("amplitude", 1.0), spec.get("phase", 0.0), spec.get("offset", 0.0)
        )
    return solver_loads.Table(spec["t"], spec["f"])
