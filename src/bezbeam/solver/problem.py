"""A beam problem: mesh, elastic model, mass, supports, loads and sensors, assembled."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..isogeo import ReferenceMesh, closest_point
from .assembly import Assembler
from .constraints import SUPPORTS, Elimination, LinearConstraint, eliminate, support_constraints
from .drives import Drive, Motion, driven_support, slider_constraint
from .elastic import elastic_model
from .joints import joint_constraints
from .loads import LoadSet
from .mass import PointMass, gravity_force, mass_matrix, point_mass_gravity, point_mass_matrix
from .mechanism import Mechanism, driven_body_support, joint_rows, unit_rows
from .mesh import BeamMesh, build_mesh
from .quadratic import QuadraticConstraints, independent
from .section import Section

if TYPE_CHECKING:  # .bodies is imported by the problems with bodies (a beam's run makes none)
    from .bodies import Attachment, BodyJoint, BodyTorque, RigidBody, Spring


@dataclass(frozen=True)
class Support:
    """``kind`` (pin, clamp, fixed, slider) at ``node``; a slider's line runs along
    ``direction``; ``motion`` prescribes the support's displacement and rotation in
    time (:mod:`bezbeam.solver.drives`; ``None``: held at the reference)."""

    node: int
    kind: str
    motion: Motion | None = None
    direction: tuple[float, float] | None = None


@dataclass(frozen=True)
class Sensor:
    """A named point on the axis: element and ``xi``."""

    name: str
    element: int
    xi: float


def support_rows_of(mesh: BeamMesh, support: Support) -> list[LinearConstraint]:
    """The constraint rows of one support (``ValueError`` for a motion it cannot take)."""
    m = support.motion
    if support.kind == "slider":
        if support.direction is None:
            raise ValueError("a slider needs a direction")
        if m is not None and m.angle is not None:
            raise ValueError("a slider lets the section turn: its motion takes x and y, not angle")
        return [slider_constraint(mesh, support.node, support.direction)]
    if support.kind not in SUPPORTS:
        raise ValueError(f"unknown support {support.kind!r}; use one of {(*SUPPORTS, 'slider')}")
    if m is not None and m.angle is not None and support.kind == "pin":
        raise ValueError("a pin lets the section turn: its motion takes x and y, not angle (use a clamp)")
    return support_constraints(mesh, support.node, support.kind)


def pad_square(K: sp.spmatrix, n: int) -> sp.csr_matrix:
    """A square sparse matrix of the beam DOFs as one of all ``n`` coordinates (zero rows
    and columns appended)."""
    K = sp.csr_matrix(K)
    if K.shape[0] == n:
        return K
    indptr = np.concatenate([K.indptr, np.full(n - K.shape[0], K.indptr[-1], dtype=K.indptr.dtype)])
    return sp.csr_matrix((K.data, K.indices, indptr), shape=(n, n))


class Problem:
    """Everything a solver needs, with the sparse structures built once.

    Parameters
    ----------
    reference
        Reference mesh (nets and lengths) of the beam.
    element
        ``"bezier"`` or ``"ancf"``.
    section
        The section resultants (:class:`~bezbeam.solver.section.Section`): stiffness,
        mass and rotary inertia per length; a rectangle of a material is one.
    model
        ``"structural"`` or ``"continuum"``; ``model_options`` go to its constructor.
    supports, loads
        Boundary conditions and loads (:mod:`bezbeam.solver.loads`).
    constraints
        Extra linear constraints on the global DOFs.
    joints
        ``(node_a, node_b, kind)`` joints between beams (:mod:`bezbeam.solver.joints`).
    masses
        Attached masses (:class:`~bezbeam.solver.mass.PointMass`): part of ``M`` and of
        the gravity force. Material damping is the model's ``retardation``
        (``model_options``).
    bodies, body_joints, springs, torques
        Rigid bodies (:mod:`bezbeam.solver.bodies`; their ``x, y, c, s`` follow the beam
        DOFs in ``q``, so :attr:`ndof` exceeds ``mesh.ndof``), the joints between bodies,
        beam nodes and ground, spring-dampers and torques on bodies. Joints linear in
        ``q`` are eliminated with the supports; the quadratic rest is
        :attr:`quadratic` (Lagrange multipliers, :mod:`bezbeam.solver.quadratic`).
    """

    def __init__(
        self,
        reference: ReferenceMesh,
        element: str,
        section: Section,
        model: str = "structural",
        model_options: dict | None = None,
        supports: list[Support] | None = None,
        loads: list | None = None,
        constraints: list[LinearConstraint] | None = None,
        joints: list[tuple[int, int, str]] | None = None,
        masses: list[PointMass] | None = None,
        bodies: list[RigidBody] | None = None,
        body_joints: list[BodyJoint] | None = None,
        springs: list[Spring] | None = None,
        torques: list[BodyTorque] | None = None,
    ) -> None:
        self.reference = reference
        self.mesh: BeamMesh = build_mesh(reference, element)
        self.bodies: list[RigidBody] = list(bodies or [])
        self.body_joints: list[BodyJoint] = list(body_joints or [])
        self.springs: list[Spring] = list(springs or [])
        self.torques: list[BodyTorque] = list(torques or [])
        self.mechanism = Mechanism(self.mesh, self.bodies)
        self._ndof = self.mechanism.ndof
        self._q0 = np.concatenate([self.mesh.q0, self.mechanism.reference()]) if self.bodies else self.mesh.q0
        self.section, self.model_name = section, model
        self.model = elastic_model(model, self.mesh, section, **(model_options or {}))
        self.measure = "jacobian" if model == "continuum" else "arc"
        self.masses: list[PointMass] = list(masses or [])
        self.M = mass_matrix(self.mesh, section, measure=self.measure)
        if self.masses:
            self.M = (self.M + point_mass_matrix(self.mesh, self.masses)).tocsr()
        if self.bodies:
            d = self.mechanism.mass_diagonal()
            on = np.flatnonzero(d)  # sp.diags(d), whose constructor asks numpy.ma, keeps these
            self.M = sp.block_diag(
                (self.M, sp.csr_matrix((d[on], (on, on)), shape=(d.size, d.size))), format="csr"
            )
        self.supports: list[Support] = list(supports or [])
        self.joints: list[tuple[int, int, str]] = list(joints or [])
        rows: list[LinearConstraint] = list(constraints or [])
        support_rows: list[tuple[Support, list[int]]] = []
        for s in supports or []:
            first = len(rows)
            rows += support_rows_of(self.mesh, s)
            support_rows.append((s, list(range(first, len(rows)))))
        for node_a, node_b, kind in joints or []:
            rows += joint_constraints(self.mesh, node_a, node_b, kind)
        size = float(self.mesh.lengths.sum())
        mech_rows = joint_rows(self.mechanism, self.body_joints, size)
        rows += mech_rows.linear
        driven = [
            driven_support(self.mesh, s.node, s.motion, k, rows)
            for s, k in support_rows
            if s.motion is not None
        ]
        for node, motion in mech_rows.driven_nodes:  # a driven revolute on a beam node: a turned clamp
            first = len(rows)
            rows += support_rows_of(self.mesh, Support(node, "clamp", motion))
            driven.append(driven_support(self.mesh, node, motion, list(range(first, len(rows))), rows))
        for body_rows, motion, coeffs in mech_rows.driven_bodies:
            first = len(rows)
            rows += body_rows
            driven.append(driven_body_support(list(range(first, len(rows))), motion, coeffs))
        self.constraints = rows
        self.support_rows: list[list[int]] = [k for _, k in support_rows]
        """The constraint rows of each support, in :attr:`supports`' order."""
        self.elimination: Elimination = eliminate(self._ndof, rows)
        self.drive = Drive(self.mesh, self.elimination, driven)
        self.quadratic = QuadraticConstraints(
            independent(unit_rows(self.mechanism) + mech_rows.quadratic, self.elimination.Z, self._q0),
            self.elimination.Z,
        )
        """The quadratic constraints held by multipliers (none without bodies)."""
        mech = self.mechanism
        self.loads = LoadSet(
            self.mesh,
            loads or [],
            lambda g: self._pad_vector(
                gravity_force(self.mesh, section, g, measure=self.measure)
                + point_mass_gravity(self.mesh, self.masses, g),
                mech.gravity(g),
            ),
            ndof=self._ndof,
            torques=[
                ((int(mech.dofs(k.body)[2]), int(mech.dofs(k.body)[3])), float(k.torque), k.time)
                for k in self.torques
            ],
        )
        self.sensors: list[Sensor] = []
        self._operators: dict[tuple[int, float], sp.csr_matrix] = {}
        self._operators_of: dict[tuple[tuple[int, float], ...], sp.csr_matrix] = {}
        self.gravity_force = sum((vec for vec, _ in self.loads.gravity), np.zeros(self._ndof))
        if self.spring_dampers:  # built (and checked: ValueError) with the problem, not at the first step
            from .springs import SpringForces

            self._spring_forces = SpringForces(self, self.springs, self.body_joints)

    def _pad_vector(self, beam: np.ndarray, bodies: np.ndarray) -> np.ndarray:
        return np.concatenate([beam, bodies]) if self.bodies else beam

    @property
    def ndof(self) -> int:
        """All coordinates: the beam DOFs, then ``x, y, c, s`` per body."""
        return self._ndof

    @property
    def q0(self) -> np.ndarray:
        """The reference coordinates (the bodies' ``position`` and ``(cos, sin)(angle)``)."""
        return self._q0

    @property
    def v0(self) -> np.ndarray:
        """The initial velocities of the bodies (``velocity``, ``angular_velocity``; the
        beams at rest)."""
        if not self.bodies:
            return np.zeros(self._ndof)
        return np.concatenate([np.zeros(self.mesh.ndof), self.mechanism.velocity()])

    def attachment_point(self, att: Attachment) -> tuple[sp.csr_matrix, np.ndarray]:
        """``D`` ``(2, ndof)`` sparse and ``d`` ``(2,)``: the attachment's position is
        ``r = D q + d`` (a beam node: its point operator; a body point: ``(x + c p_x -
        s p_y, y + s p_x + c p_y)`` with ``p = R(angle0)^T (point - position)``; ground:
        ``D = 0``, ``d = point``)."""
        return self.mechanism.point(att)

    def attachment_rotation(self, att: Attachment) -> tuple[sp.csr_matrix, np.ndarray]:
        """``E`` ``(2, ndof)`` sparse and ``e`` ``(2,)``: the attachment's rotation vector
        ``E q + e`` (a body: its ``(c, s)``; a beam node: its section director ``r_y``, the
        vector of a point mass's rotary inertia; ground: ``(1, 0)``)."""
        return self.mechanism.rotation(att)

    @cached_property
    def size(self) -> float:
        """The structure's size (m): the beams' length, with rigid bodies plus the
        diagonal of the box around the bodies' centres and joints' points."""
        size = float(self.mesh.lengths.sum())
        if not self.bodies:
            return size
        pts = np.array(
            [b.position for b in self.bodies] + [a.point for j in self.body_joints for a in (j.a, j.b)], float
        )
        return size + float(np.hypot(*(pts.max(axis=0) - pts.min(axis=0))))

    @cached_property
    def newton_map(self) -> sp.csr_matrix:
        """What a Newton correction is measured on (a length): the Bézier control nets,
        and every body's ``x, y`` and ``c, s`` times the structure's size."""
        nets = self.mesh.nets_map
        if not self.bodies:
            return nets
        size = self.size
        scale = np.tile([1.0, 1.0, size, size], len(self.bodies))
        m = self.mechanism
        body = sp.csr_matrix(
            (scale, (np.arange(len(scale)), m.offset + np.arange(len(scale)))), shape=(len(scale), self._ndof)
        )
        return sp.vstack([m.pad(nets), body]).tocsr()

    @property
    def spring_dampers(self) -> bool:
        """Whether there are spring-dampers (translational, or at revolute joints)."""
        return bool(self.springs) or any(j.stiffness or j.damping for j in self.body_joints)

    @property
    def damped(self) -> bool:
        """Whether forces depend on velocities (material or spring damping)."""
        return (
            self.retardation > 0.0
            or any(s.damping for s in self.springs)
            or any(j.damping for j in self.body_joints)
        )

    @cached_property
    def rest_residual(self) -> float:
        """Norm of the reduced internal force at the reference: zero but for round-off
        (large when the structure is small and far from the origin), a floor no Newton
        residual falls below."""
        r, _, _ = self.static_residual(self.elimination.reduce(self.q0), 0.0, tangent=False)
        return float(np.linalg.norm(r))

    @cached_property
    def constraint_matrix(self) -> sp.csr_matrix:
        """``A`` of the constraints ``A q = b`` (rows in :attr:`constraints`' order)."""
        rows = [i for i, c in enumerate(self.constraints) for _ in c.dofs]
        cols = [d for c in self.constraints for d in c.dofs]
        vals = [v for c in self.constraints for v in c.coeffs]
        return sp.csr_matrix((vals, (rows, cols)), shape=(len(self.constraints), self.ndof))

    def expand(self, u: np.ndarray, t: float = 0.0, scale: float = 1.0) -> np.ndarray:
        """Full coordinates ``Z u + h(t)`` of free ones, the drives at ``t`` (in a static
        analysis their values scaled by the load factor ``scale``)."""
        return self.elimination.Z @ u + self.drive.values(t, scale)

    @cached_property
    def M_free(self) -> sp.csc_matrix:
        Z = self.elimination.Z
        return (Z.T @ self.M @ Z).tocsc()

    @cached_property
    def _free_assembler(self) -> Assembler:
        """Assembly of element forces and tangents into the free coordinates: the element
        map ``E Z`` (:meth:`static_residual`)."""
        return Assembler(self.mesh.assembler.E @ self.elimination.Z)

    @property
    def retardation(self) -> float:
        """The elastic model's Kelvin-Voigt retardation time (0: undamped)."""
        return float(getattr(self.model, "retardation", 0.0))

    def internal(
        self, q: np.ndarray, tangent: bool = True, v: np.ndarray | None = None, rate_scale: float = 0.0
    ) -> tuple[float, np.ndarray, sp.csr_matrix | None]:
        """Strain energy, internal force ``dW/dq`` and tangent (sparse) at ``q``; with the
        velocities ``v`` the force includes the material damping and the tangent its
        matrix times ``rate_scale`` (``d v/d q`` of the step; see
        :meth:`~bezbeam.solver.elastic.StructuralModel.element_forces`)."""
        velocity = None if v is None or not self.retardation else self.mesh.element_dofs(v)
        out = self.model.element_forces(self.mesh.element_dofs(q), tangent, velocity, rate_scale)
        asm = self.mesh.assembler
        K = asm.matrix(out.tangent) if out.tangent is not None else None
        if not self.bodies and not self.spring_dampers:
            return out.energy, asm.vector(out.force), K
        energy, force = (
            out.energy,
            self._pad_vector(asm.vector(out.force), np.zeros(self._ndof - self.mesh.ndof)),
        )
        if K is not None:
            K = pad_square(K, self._ndof)
        if self.spring_dampers:
            try:
                from .springs import spring_forces
            except ImportError:  # pragma: no cover - until the spring-dampers land
                raise ValueError("spring-dampers need bezbeam.solver.springs") from None
            e, f, Ks = spring_forces(self, q, v, tangent, rate_scale)
            energy, force = energy + e, force + f
            if K is not None and Ks is not None:
                K = (K + Ks).tocsr()
        return energy, force, K

    def static_residual(
        self, u: np.ndarray, scale: float, t: float = 0.0, tangent: bool = True
    ) -> tuple[np.ndarray, sp.csc_matrix | None, float]:
        """Reduced residual ``Z^T (Q_int - f_ext)`` and tangent at free coordinates ``u``.

        A beam without bodies and spring-dampers is assembled straight into the free
        coordinates (:attr:`_free_assembler`): the same sums, without forming the full
        tangent and the products ``Z^T K Z``."""
        Z = self.elimination.Z
        q = self.expand(u, t, scale)
        if not self.bodies and not self.spring_dampers:
            out = self.model.element_forces(self.mesh.element_dofs(q), tangent)
            f, Kf = self.loads.force(q, t, scale, tangent)
            zf = Z.T @ f
            free = self._free_assembler
            r = free.vector(out.force) - zf
            if out.tangent is None:
                return r, None, float(np.linalg.norm(zf))
            K_free = free.matrix_csc(out.tangent)
            if Kf is not None:
                K_free = (K_free - Z.T @ Kf @ Z).tocsc()
            return r, K_free, float(np.linalg.norm(zf))
        _, Q, K = self.internal(q, tangent)
        f, Kf = self.loads.force(q, t, scale, tangent)
        r = Z.T @ (Q - f)
        f_norm = float(np.linalg.norm(Z.T @ f))
        if K is None:
            return r, None, f_norm
        if Kf is not None:
            K = K - Kf
        return r, (Z.T @ K @ Z).tocsc(), f_norm

    def velocity_mismatch(self, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``A v - b'(t)`` per constraint row: how far the velocities ``v`` of all
        coordinates are from what the supports, sliders, drives and joints allow."""
        bd = np.zeros(len(self.constraints))
        if self.drive.active:
            bd[self.drive.rows] = self.drive.rhs(t)[1]
        return self.constraint_matrix @ v - bd

    def constraint_error(self, q: np.ndarray, t: float = 0.0) -> float:
        """How far ``q`` is off the constraints at ``t``: the largest ``|A q - b(t)|`` of
        the linear rows (supports, joints, drives) and ``|g_i|/scale_i`` of the quadratic
        ones (:attr:`quadratic`)."""
        b = np.array([c.rhs for c in self.constraints], float)
        if self.drive.active:
            b[self.drive.rows] += self.drive.rhs(t)[0]
        linear = float(np.abs(self.constraint_matrix @ q - b).max()) if len(b) else 0.0
        return max(linear, self.quadratic.error(q))

    def reactions(
        self,
        q: np.ndarray,
        v: np.ndarray | None,
        qdd: np.ndarray | None,
        t: float = 0.0,
        multipliers: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Per body joint (by name) the force ``(Fx, Fy)`` (N, global) that side ``b``
        receives from side ``a`` at the state ``q, v, qdd`` (full coordinates;
        ``multipliers`` of :attr:`quadratic`'s rows as a dynamic state carries them, or
        ``None``: fitted), and for fixed, prismatic and driven revolute joints the moment
        about ``b``'s point, ``(Fx, Fy, M)``; ``v = qdd = None``: a static state
        (:func:`bezbeam.solver.reactions.joint_reactions`)."""
        from .reactions import joint_reactions

        return joint_reactions(self, q, v, qdd, multipliers, t)

    def sensor(self, name: str, point: np.ndarray | tuple[float, float] | str) -> Sensor:
        """A sensor at ``"start"``, ``"end"`` or the axis point nearest ``[x, y]``."""
        n = self.mesh.n_elements
        if isinstance(point, str):
            return Sensor(name, 0, 0.0) if point == "start" else Sensor(name, n - 1, 1.0)
        element, t, _ = closest_point(self.reference.pieces, np.asarray(point, float))
        return Sensor(name, element, t)

    def positions(self, q: np.ndarray, sensors: list[Sensor]) -> np.ndarray:
        """Axis positions ``(len(sensors), 2)`` of the sensors at ``q``."""
        return self.positions_of(q[None], sensors)[0]

    def positions_of(self, qs: np.ndarray, sensors: list[Sensor]) -> np.ndarray:
        """Axis positions ``(m, len(sensors), 2)`` of the sensors at the rows of ``qs``
        (``(m, ndof)``): one sparse product on the matrix of states, the same sums as one
        per state (each row of the operator summed in its order, a column at a time)."""
        if not sensors:
            return np.zeros((len(qs), 0, 2))
        keys = tuple((s.element, s.xi) for s in sensors)
        stacked = self._operators_of.get(keys)
        if stacked is None:  # the sensors' rows in one matrix: one product a call, the same sums
            stacked = sp.vstack([self._position_operator(*key) for key in keys], format="csr")
            self._operators_of[keys] = stacked
        return np.asarray(stacked @ qs[:, : self.mesh.ndof].T).T.reshape(len(qs), len(sensors), 2)

    def _position_operator(self, element: int, xi: float) -> sp.csr_matrix:
        """The point operator of an axis point, built once (sensors are read every step)."""
        key = (element, xi)
        if key not in self._operators:
            self._operators[key] = self.mesh.point_operator(element, xi)
        return self._operators[key]

    def nearest_node(self, point: np.ndarray | tuple[float, float] | str) -> int:
        """Node index of ``"start"``, ``"end"`` or the node nearest ``[x, y]``."""
        return self.reference.nearest_node(point)

    def energies(
        self, q: np.ndarray, v: np.ndarray | None = None, strain: Callable[[np.ndarray], float] | None = None
    ) -> dict[str, float]:
        """Kinetic, gravitational (zero at the reference) and strain energy; ``strain``
        computes the strain energy instead of :meth:`internal` (e.g.
        :meth:`bezbeam.solver.dynamics.Engine.strain_energy`)."""
        strains = None if strain is None else (lambda qs: [strain(q) for q in qs])
        return self.energies_of(q[None], None if v is None else v[None], strains)[0]

    def energies_of(
        self,
        qs: np.ndarray,
        vs: np.ndarray | None = None,
        strains: Callable[[np.ndarray], list[float]] | None = None,
    ) -> list[dict[str, float]]:
        """:meth:`energies` of the rows of ``qs`` (and ``vs``), ``(m, ndof)``; ``strains``
        the strain energies of the rows (e.g.
        :meth:`bezbeam.solver.dynamics.Engine.strain_energies`). The mass times the
        velocities is one sparse product on the matrix of states (the same sums as one
        per state); each state's dot products are its own, of contiguous rows: a stack
        of ``(1, n) @ (n, 1)`` products, which NumPy's ``matmul`` computes row by row
        with the dot of two vectors, the function of ``v @ m`` (so the same sums)."""
        if strains is None:
            strain = [float(self.internal(q, tangent=False)[0]) for q in qs]
        else:
            strain = [float(e) for e in strains(qs)]
        if vs is None:
            kinetic = [0.0] * len(qs)
        else:
            mv = np.ascontiguousarray(np.asarray(self.M @ vs.T).T)
            kinetic = (0.5 * np.matmul(vs[:, None, :], mv[:, :, None])[:, 0, 0]).tolist()
        g = self.gravity_force
        gravity = (-np.matmul(g[None, None, :], (qs - self.q0)[:, :, None])[:, 0, 0]).tolist()
        return [
            {"kinetic": k, "gravitational": w, "strain": e, "total": k + w + e}
            for k, w, e in zip(kinetic, gravity, strain)
        ]
