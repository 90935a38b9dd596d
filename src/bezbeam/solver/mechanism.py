"""Rigid bodies and their joints assembled on the full coordinates (the design is in
:mod:`bezbeam.solver.bodies`).

The full vector ``q`` holds the beam DOFs (``mesh.ndof``), then ``x, y, c, s`` per body.
Every attachment is a linear map of ``q``: a point ``r = D q + d`` and a rotation vector
``e = E q + e0`` (:class:`Mechanism`). A joint becomes

- linear rows (:class:`~bezbeam.solver.constraints.LinearConstraint`), eliminated with
  the supports: positions equal (revolute, fixed, the slide of a prismatic on ground),
  rotations equal where linear (a body's ``(c, s)`` turned by a constant angle from
  another body's or held at ground's; a beam director held on ground);
- driven rows (a revolute with ground on one side and a body or a beam node on the
  other, turned by ``angle(t)``): the body's ``(c, s) = (cos, sin)(theta0 + angle(t))``
  or the node's clamp with a motion, both through :class:`~bezbeam.solver.drives.Drive`;
- quadratic rows ``g = 1/2 q^T H q + a^T q - b`` (:class:`QuadraticRow`): the unit
  rotation vector of a body ``(|e|^2 - 1)/2``, the alignment of a beam's section
  director with a body in a fixed joint ``cross(R(e) w, r_y)``, and the slide of a
  prismatic joint between two bodies ``n_a . (r_b - r_a)``; held by Lagrange
  multipliers (:mod:`bezbeam.solver.quadratic`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .constraints import LinearConstraint
from .drives import QUARTER, DrivenSupport, Motion
from .joints import joint_constraints
from .mesh import BeamMesh

if TYPE_CHECKING:  # .bodies is imported by the problems with bodies (a beam's run makes none)
    from .bodies import Attachment, BodyJoint, RigidBody

BODY_DOFS = 4
"""Coordinates of a rigid body: ``x, y, c, s``."""

ATTACHMENTS = ("node", "body", "ground")
BODY_JOINTS = ("revolute", "prismatic", "fixed")


@dataclass(frozen=True, eq=False)
class QuadraticRow:
    """``g(q) = 1/2 q^T H q + a . q - b`` (``H`` sparse symmetric); ``scale`` is the size
    of ``g`` at which it counts as held (1 for an angle-like row, a length for a slide)."""

    name: str
    H: sp.csr_matrix
    a: np.ndarray
    b: float
    scale: float = 1.0


class Negated:
    """``-f(t)``: a time function and its derivatives, negated."""

    def __init__(self, f: object) -> None:
        self.f = f

    def __call__(self, t: float) -> float:
        return -float(self.f(t))  # type: ignore[operator]

    def derivatives(self, t: float) -> tuple[float, float, float]:
        a, b, c = self.f.derivatives(t)  # type: ignore[attr-defined]
        return -a, -b, -c


def bilinear(
    name: str, A: sp.spmatrix, alpha: np.ndarray, B: sp.spmatrix, beta: np.ndarray, gamma: float, scale: float
) -> QuadraticRow:
    """The row ``(A q + alpha) . (B q + beta) - gamma`` (``A``, ``B`` of shape ``(2, ndof)``)."""
    A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    H = (A.T @ B + B.T @ A).tocsr()
    H.sum_duplicates()
    a = np.asarray(B.T @ alpha + A.T @ beta).ravel()
    return QuadraticRow(name, H, a, float(gamma - alpha @ beta), scale)


def rows_of(D: sp.spmatrix, rhs: np.ndarray) -> list[LinearConstraint]:
    """One :class:`LinearConstraint` per row of ``D q = rhs`` (rows without entries dropped)."""
    D = sp.csr_matrix(D)
    D.sum_duplicates()
    out = []
    for i in range(D.shape[0]):
        lo, hi = D.indptr[i], D.indptr[i + 1]
        keep = D.data[lo:hi] != 0
        if keep.any():
            out.append(
                LinearConstraint(
                    tuple(int(c) for c in D.indices[lo:hi][keep]),
                    tuple(float(v) for v in D.data[lo:hi][keep]),
                    float(rhs[i]),
                )
            )
    return out


class Mechanism:
    """The bodies of a problem on the full coordinates: their mass, gravity, reference
    coordinates, and the linear maps of attachments (:meth:`point`, :meth:`rotation`)."""

    def __init__(self, mesh: BeamMesh, bodies: list[RigidBody]) -> None:
        self.mesh, self.bodies = mesh, bodies
        self.offset = mesh.ndof
        self.ndof = mesh.ndof + BODY_DOFS * len(bodies)
        for b in bodies:
            if not (b.mass > 0 and math.isfinite(b.mass)) or not (b.inertia > 0 and math.isfinite(b.inertia)):
                raise ValueError(f"body {b.name!r} needs a positive mass and inertia")

    def dofs(self, body: int) -> np.ndarray:
        """The coordinates ``x, y, c, s`` of body ``body``."""
        if not 0 <= body < len(self.bodies):
            raise ValueError(f"no body {body}: there are {len(self.bodies)}")
        return self.offset + BODY_DOFS * body + np.arange(BODY_DOFS)

    def reference(self) -> np.ndarray:
        """``x, y, c, s`` of every body at the reference, stacked."""
        return np.array(
            [(*b.position, math.cos(b.angle), math.sin(b.angle)) for b in self.bodies], float
        ).reshape(-1)

    def velocity(self) -> np.ndarray:
        """The bodies' initial rates ``x', y', c', s' = -s w, c w``, stacked."""
        return np.array(
            [
                (*b.velocity, -math.sin(b.angle) * b.angular_velocity, math.cos(b.angle) * b.angular_velocity)
                for b in self.bodies
            ],
            float,
        ).reshape(-1)

    def mass_diagonal(self) -> np.ndarray:
        return np.array([(b.mass, b.mass, b.inertia, b.inertia) for b in self.bodies], float).reshape(-1)

    def gravity(self, g: np.ndarray) -> np.ndarray:
        """``m g`` on every body's ``x, y``."""
        return np.array([(b.mass * g[0], b.mass * g[1], 0.0, 0.0) for b in self.bodies], float).reshape(-1)

    def pad(self, A: sp.spmatrix) -> sp.csr_matrix:
        """A ``(k, mesh.ndof)`` map of the beam DOFs as a map of the full coordinates."""
        A = sp.csr_matrix(A)
        return sp.csr_matrix((A.data, A.indices, A.indptr), shape=(A.shape[0], self.ndof))

    def local(self, body: int, point: tuple[float, float]) -> np.ndarray:
        """The body-frame offset ``p = R(angle0)^T (point - position)`` of a reference point."""
        b = self.bodies[body]
        c, s = math.cos(b.angle), math.sin(b.angle)
        dx, dy = point[0] - b.position[0], point[1] - b.position[1]
        return np.array([c * dx + s * dy, -s * dx + c * dy])

    def turn(self, body: int, w: np.ndarray) -> sp.csr_matrix:
        """``(2, ndof)``: the map ``q -> R(e) w`` of a body-frame vector ``w``."""
        ix, iy, ic, is_ = self.dofs(body)
        return sp.csr_matrix(
            ([w[0], -w[1], w[1], w[0]], ([0, 0, 1, 1], [ic, is_, ic, is_])), shape=(2, self.ndof)
        )

    def point(self, att: Attachment) -> tuple[sp.csr_matrix, np.ndarray]:
        """``D, d`` with the attachment's position ``r = D q + d``."""
        if att.kind == "ground":
            return sp.csr_matrix((2, self.ndof)), np.asarray(att.point, float).copy()
        if att.kind == "node":
            element, xi = self.mesh.node_location(self._node(att))
            return self.pad(self.mesh.point_operator(element, xi, "S")), np.zeros(2)
        if att.kind == "body":
            body = self._body(att)
            ix, iy, _, _ = self.dofs(body)
            D = self.turn(body, self.local(body, att.point)) + sp.csr_matrix(
                ([1.0, 1.0], ([0, 1], [ix, iy])), shape=(2, self.ndof)
            )
            return D.tocsr(), np.zeros(2)
        raise ValueError(f"unknown attachment {att.kind!r}; use one of {ATTACHMENTS}")

    def rotation(self, att: Attachment) -> tuple[sp.csr_matrix, np.ndarray]:
        """``E, e0`` with the attachment's rotation vector ``e = E q + e0``: a body's
        ``(c, s)``, a beam node's section director ``r_y``, ground's ``(1, 0)``."""
        if att.kind == "ground":
            return sp.csr_matrix((2, self.ndof)), np.array([1.0, 0.0])
        if att.kind == "node":
            element, xi = self.mesh.node_location(self._node(att))
            return self.pad(self.mesh.point_operator(element, xi, "Sy")), np.zeros(2)
        if att.kind == "body":
            _, _, ic, is_ = self.dofs(self._body(att))
            return sp.csr_matrix(([1.0, 1.0], ([0, 1], [ic, is_])), shape=(2, self.ndof)), np.zeros(2)
        raise ValueError(f"unknown attachment {att.kind!r}; use one of {ATTACHMENTS}")

    def _node(self, att: Attachment) -> int:
        if att.node is None or not 0 <= att.node < self.mesh.n_nodes:
            raise ValueError(f"attachment at {list(att.point)}: no beam node {att.node}")
        return int(att.node)

    def _body(self, att: Attachment) -> int:
        if att.body is None or not 0 <= att.body < len(self.bodies):
            raise ValueError(f"attachment at {list(att.point)}: no body {att.body}")
        return int(att.body)

    def angle0(self, att: Attachment) -> float:
        """Reference angle of an attachment's rotation vector."""
        E, e0 = self.rotation(att)
        q0 = np.concatenate([self.mesh.q0, self.reference()])
        e = E @ q0 + e0
        return math.atan2(e[1], e[0])


@dataclass
class JointRows:
    """What the body joints add: linear rows, the node supports driven by a joint
    (``(node, motion)``: a clamp turned by ``motion``), the bodies' driven rows (as
    :class:`DrivenSupport` without their row indices yet: ``(rows, coeffs)``) and
    quadratic rows."""

    linear: list[LinearConstraint]
    driven_nodes: list[tuple[int, Motion]]
    driven_bodies: list[tuple[list[LinearConstraint], Motion, tuple]]
    quadratic: list[QuadraticRow]


def joint_rows(mech: Mechanism, joints: list[BodyJoint], size: float) -> JointRows:
    """The rows of every joint (``ValueError`` for a joint this solver cannot hold)."""
    out = JointRows([], [], [], [])
    for j in joints:
        _joint(mech, j, out, size)
    return out


def _joint(mech: Mechanism, j: BodyJoint, out: JointRows, size: float) -> None:
    a, b = j.a, j.b
    kinds = {a.kind, b.kind}
    where = f"joint {j.name!r}"
    if j.kind not in BODY_JOINTS:
        raise ValueError(f"{where}: unknown kind {j.kind!r}; use one of {BODY_JOINTS}")
    if a.kind == "ground" and b.kind == "ground":
        raise ValueError(f"{where}: both sides are ground")
    if j.angle is not None and j.kind != "revolute":
        raise ValueError(f"{where}: only a revolute joint is driven by an angle")
    Da, da = mech.point(a)
    Db, db = mech.point(b)
    mesh = mech.mesh

    def positions() -> None:
        out.linear.extend(rows_of(Db - Da, da - db))

    if j.kind == "revolute":
        if j.angle is not None:
            if "ground" not in kinds:
                raise ValueError(f"{where}: a driven revolute joint needs ground on one side")
            other, sign = (b, 1.0) if a.kind == "ground" else (a, -1.0)
            motion = Motion(angle=j.angle if sign > 0 else Negated(j.angle))
            if other.kind == "node":  # the clamp of the node, turned
                out.driven_nodes.append((mech._node(other), motion))
                return
            positions()
            theta0 = mech.angle0(other)
            _, _, ic, is_ = mech.dofs(mech._body(other))
            c0, s0 = math.cos(theta0), math.sin(theta0)
            rows = [LinearConstraint((int(ic),), (1.0,), c0), LinearConstraint((int(is_),), (1.0,), s0)]
            coeffs = ((1.0, 0.0, 0.0, c0, s0), (0.0, 1.0, 0.0, c0, s0))
            out.driven_bodies.append((rows, motion, coeffs))
            return
        if a.kind == "node" and b.kind == "node":
            out.linear.extend(joint_constraints(mesh, mech._node(a), mech._node(b), "pin"))
            return
        positions()
        return
    if j.kind == "fixed":
        if a.kind == "node" and b.kind == "node":
            out.linear.extend(joint_constraints(mesh, mech._node(a), mech._node(b), "rigid"))
            return
        positions()
        if kinds == {"node", "ground"}:  # the director held: a clamp
            node = a if a.kind == "node" else b
            E, _ = mech.rotation(node)
            out.linear.extend(rows_of(E, E @ _q0(mech)))
            return
        if kinds == {"body"} or kinds == {"body", "ground"}:
            _rotations_equal(mech, a, b, out)
            return
        # a node and a body: the director stays along the body's turned reference director
        node, body = (a, b) if a.kind == "node" else (b, a)
        E, _ = mech.rotation(node)
        d0 = E @ _q0(mech)
        k = mech._body(body)
        th0 = mech.bodies[k].angle
        w = np.array(
            [math.cos(th0) * d0[0] + math.sin(th0) * d0[1], -math.sin(th0) * d0[0] + math.cos(th0) * d0[1]]
        )
        w = w / np.linalg.norm(w)
        # cross(R(e) w, r_y) = (R(e) w) . (J^T r_y)
        out.quadratic.append(
            bilinear(
                f"{j.name}.alignment", mech.turn(k, w), np.zeros(2), QUARTER.T @ E, np.zeros(2), 0.0, 1.0
            )
        )
        return
    # prismatic
    if j.direction is None:
        raise ValueError(f"{where}: a prismatic joint needs a direction")
    d = np.asarray(j.direction, float)
    length = float(np.hypot(*d))
    if not length > 0 or not math.isfinite(length):
        raise ValueError(f"{where}: a prismatic joint needs a direction of nonzero length")
    n = QUARTER @ (d / length)
    if "ground" in kinds:
        out.linear.extend(rows_of(sp.csr_matrix(n[None, :]) @ (Db - Da), np.array([n @ (da - db)])))
        other = b if a.kind == "ground" else a
        E, _ = mech.rotation(other)
        out.linear.extend(rows_of(E, E @ _q0(mech)))  # the rotation held at the reference
        return
    if kinds != {"body"}:
        raise ValueError(
            f"{where}: a prismatic joint between a beam node and a moving part is not supported;"
            " put it between two bodies or a body (or node) and ground"
        )
    _rotations_equal(mech, a, b, out)
    ka = mech._body(a)
    n_local = mech.local(ka, (mech.bodies[ka].position[0] + n[0], mech.bodies[ka].position[1] + n[1]))
    gamma = float(n @ (np.asarray(b.point, float) - np.asarray(a.point, float)))
    out.quadratic.append(
        bilinear(f"{j.name}.slide", mech.turn(ka, n_local), np.zeros(2), Db - Da, db - da, gamma, size)
    )


def _q0(mech: Mechanism) -> np.ndarray:
    return np.concatenate([mech.mesh.q0, mech.reference()])


def _rotations_equal(mech: Mechanism, a: Attachment, b: Attachment, out: JointRows) -> None:
    """``e_b = R(phi0) e_a`` of two bodies (``phi0`` their reference angle between), or a
    body's ``e`` held at its reference against ground."""
    if a.kind == "ground" or b.kind == "ground":
        body = b if a.kind == "ground" else a
        E, _ = mech.rotation(body)
        out.linear.extend(rows_of(E, E @ _q0(mech)))
        return
    Ea, _ = mech.rotation(a)
    Eb, _ = mech.rotation(b)
    phi = mech.angle0(b) - mech.angle0(a)
    R = sp.csr_matrix(np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]]))
    out.linear.extend(rows_of(Eb - R @ Ea, np.zeros(2)))


def unit_rows(mech: Mechanism) -> list[QuadraticRow]:
    """``(|e|^2 - 1)/2 = 0`` of every body."""
    rows = []
    for k, body in enumerate(mech.bodies):
        _, _, ic, is_ = mech.dofs(k)
        E = sp.csr_matrix(([1.0, 1.0], ([0, 1], [ic, is_])), shape=(2, mech.ndof))
        row = bilinear(f"{body.name}.unit", E, np.zeros(2), E, np.zeros(2), 1.0, 1.0)
        rows.append(QuadraticRow(row.name, 0.5 * row.H, 0.5 * row.a, 0.5 * row.b, 1.0))
    return rows


def driven_body_support(rows: list[int], motion: Motion, coeffs: tuple) -> DrivenSupport:
    """The :class:`DrivenSupport` of a body's driven ``(c, s)`` rows (indices ``rows``)."""
    return DrivenSupport(motion, np.asarray(rows, dtype=int), coeffs, (0.0, 0.0))
