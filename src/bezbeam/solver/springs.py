"""Spring-dampers between attachments: translational ones and rotational ones at revolute joints.

Both act through linear maps of the full coordinates ``q`` (beam DOFs, then ``x, y, c,
s`` per body), built once from the problem (:class:`SpringForces`):

- a translational spring-damper (:class:`~bezbeam.solver.bodies.Spring`) between
  ``r_a = D_a q + d_a`` and ``r_b = D_b q + d_b``: ``r = r_b - r_a``, ``l = |r|``,
  ``n = r / l``; tension ``f = k (l - l0) + c l'`` with ``l' = n . r'``; energy
  ``k (l - l0)^2 / 2`` (damping stores none); the force on ``q`` is
  ``(D_b - D_a)^T f n`` (internal-force sign: ``dW/dq`` plus the damping force). Its
  tangent per spring is the standard ``2 x 2`` matrix ``k n n^T + (f / l)(I - n n^T)``
  (material + geometric), the damping's ``c n (r'^T (I - n n^T) / l)`` (the line turns)
  and, times the step's ``dv/dq``, ``c n n^T``.
- a rotational spring-damper at a revolute :class:`~bezbeam.solver.bodies.BodyJoint`
  with ``stiffness``/``damping``: the rotation vectors ``e_a = E_a q + e_a0``,
  ``e_b = E_b q + e_b0`` (a body's ``(c, s)``, a beam node's section director, ground
  ``(1, 0)``; need not be unit), ``phi = atan2(e_a x e_b', e_a . e_b')`` with ``e_b'``
  the side ``b`` turned back by its reference angle relative to ``a``, so ``phi = 0``
  at the reference; moment ``k phi + c phi'``, energy ``k phi^2 / 2``. The gradient of
  the angle of a vector ``e`` is ``J e / |e|^2`` (``J`` the quarter turn), its Hessian
  ``(J - 2 J e e^T / |e|^2) / |e|^2``.

The angle is taken in ``(-pi, pi]`` about the reference: a joint turned by more than half
a turn from its reference winds back (the spring's moment jumps from ``k pi`` to
``-k pi``). ``q`` holds only ``(c, s)`` of a body, so no function of ``q`` alone can count
turns; a winding spring needs a state carried from step to step (not done).

The per-call work is vectorised over the springs; the tangent's sparsity and the map
from the per-spring blocks (both kinds) to its entries are built once
(:class:`_BlockAssembly`): one sparse product and one matrix a call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError
from .bodies import Attachment, BodyJoint, Spring

SHORT = 1e-12
"""A spring shorter than this times its size (free length, or its reference distance,
or 1) has no direction: :class:`~bezbeam.errors.SolverError`."""

_J = np.array([[0.0, -1.0], [1.0, 0.0]])


class AttachmentSource(Protocol):
    """What :class:`SpringForces` needs from a problem."""

    @property
    def ndof(self) -> int: ...

    @property
    def q0(self) -> np.ndarray: ...

    def attachment_point(self, att: Attachment) -> tuple[Any, np.ndarray]: ...

    def attachment_rotation(self, att: Attachment) -> tuple[Any, np.ndarray]: ...


class _BlockAssembly:
    """``K = sum over parts of W^T blockdiag(B_1 .. B_n) W`` for dense ``m x m`` blocks
    ``B_i`` (each part its own ``W`` and ``m``), with the sparsity of ``K`` and the linear
    map from the blocks' entries to ``K.data`` built once: per call one sparse
    matrix-vector product."""

    def __init__(self, parts: Sequence[tuple[sp.csr_matrix, int]], ndof: int) -> None:
        rows, cols, weight, entry = [], [], [], []
        offset = 0
        for W, m in parts:
            W = sp.csr_matrix(W)
            W.sum_duplicates()
            n = W.shape[0] // m
            for s in range(n):
                for a in range(m):
                    ra = W.getrow(s * m + a)
                    for b in range(m):
                        rb = W.getrow(s * m + b)
                        if not ra.nnz or not rb.nnz:
                            continue
                        i, j = np.meshgrid(ra.indices, rb.indices, indexing="ij")
                        rows.append(i.ravel())
                        cols.append(j.ravel())
                        weight.append(np.outer(ra.data, rb.data).ravel())
                        entry.append(np.full(i.size, offset + (s * m + a) * m + b))
            offset += n * m * m
        if rows:
            r, c = np.concatenate(rows), np.concatenate(cols)
            w, e = np.concatenate(weight), np.concatenate(entry)
        else:
            r = c = e = np.zeros(0, dtype=int)
            w = np.zeros(0)
        pattern = sp.csr_matrix((np.ones(len(r)), (r, c)), shape=(ndof, ndof))
        pattern.sum_duplicates()
        pattern.sort_indices()
        # position of each (r, c) in the pattern's data
        key = r.astype(np.int64) * ndof + c
        pr = np.repeat(np.arange(ndof), np.diff(pattern.indptr)).astype(np.int64)
        pattern_key = pr * ndof + pattern.indices
        slot = np.searchsorted(pattern_key, key)
        self.map = sp.csr_matrix((w, (slot, e)), shape=(pattern.nnz, offset))
        self.indices, self.indptr = pattern.indices.copy(), pattern.indptr.copy()
        self.shape = (ndof, ndof)

    def matrix(self, blocks: Sequence[np.ndarray]) -> sp.csr_matrix:
        """The sum for the parts' ``blocks`` (each ``(n, m, m)``, in the parts' order)."""
        data = self.map @ np.concatenate([b.ravel() for b in blocks])
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)


def _stack(ops: Sequence[tuple[Any, np.ndarray]], ndof: int) -> tuple[sp.csr_matrix, np.ndarray]:
    """The ``(2, ndof)`` operators and ``(2,)`` offsets stacked into one map."""
    if not ops:
        return sp.csr_matrix((0, ndof)), np.zeros(0)
    W = sp.vstack([sp.csr_matrix(D) for D, _ in ops], format="csr")
    return W, np.concatenate([np.asarray(d, float).ravel() for _, d in ops])


def _check(what: str, stiffness: float, damping: float) -> None:
    for name, value in (("stiffness", stiffness), ("damping", damping)):
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{what}: its {name} must be a finite number >= 0, not {value}")


def _angle_gradient(e: np.ndarray, what: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Gradient ``(n, 2)`` and Hessian ``(n, 2, 2)`` of the angle of the vectors ``e``."""
    ee = np.einsum("ni,ni->n", e, e)
    bad = ee <= SHORT**2
    if bad.any():
        raise SolverError(
            f"rotational spring {what[int(np.argmax(bad))]!r}: a rotation vector of zero length"
        )
    Je = e @ _J.T
    g = Je / ee[:, None]
    H = (_J[None] - 2.0 * Je[:, :, None] * e[:, None, :] / ee[:, None, None]) / ee[:, None, None]
    return g, H


class SpringForces:
    """The translational and rotational spring-dampers of a problem, with their maps
    built once; :meth:`__call__` gives energy, force and tangent at ``q, v``."""

    def __init__(
        self,
        problem: AttachmentSource,
        springs: Sequence[Spring] = (),
        joints: Sequence[BodyJoint] = (),
    ) -> None:
        ndof = problem.ndof
        self.ndof = ndof
        self.springs = list(springs)
        for s in self.springs:
            _check(f"spring {s.name!r}", s.stiffness, s.damping)
            if s.length is not None and not (math.isfinite(s.length) and s.length >= 0.0):
                raise ValueError(
                    f"spring {s.name!r}: its free length must be a finite number >= 0, not {s.length}"
                )
        for j in joints:
            if j.stiffness or j.damping:
                _check(f"joint {j.name!r}", j.stiffness, j.damping)
                if j.kind != "revolute":
                    raise ValueError(
                        f"joint {j.name!r}: a rotational spring-damper needs a revolute joint, not {j.kind!r}"
                    )
        ops = []
        for s in self.springs:
            Da, da = problem.attachment_point(s.a)
            Db, db = problem.attachment_point(s.b)
            ops.append((sp.csr_matrix(Db) - sp.csr_matrix(Da), np.asarray(db, float) - np.asarray(da, float)))
        self.R, self.r0 = _stack(ops, ndof)
        ref = np.array([s.b.point for s in self.springs], float).reshape(-1, 2) - np.array(
            [s.a.point for s in self.springs], float
        ).reshape(-1, 2)
        ref_length = np.linalg.norm(ref, axis=1)
        self.k = np.array([s.stiffness for s in self.springs], float)
        self.c = np.array([s.damping for s in self.springs], float)
        self.l0 = np.array(
            [r if s.length is None else s.length for s, r in zip(self.springs, ref_length)], float
        )
        self.short = SHORT * np.maximum(np.maximum(self.l0, ref_length), 1.0)
        # a spring of zero free length and no damping needs no direction: k r
        self.needs_direction = (self.l0 > 0.0) | (self.c != 0.0)
        self.RT = self.R.T.tocsr()

        self.rotary = [j for j in joints if j.kind == "revolute" and (j.stiffness or j.damping)]
        q0 = np.asarray(problem.q0, float)
        rot_ops = []
        for j in self.rotary:
            Ea, ea = problem.attachment_rotation(j.a)
            Eb, eb = problem.attachment_rotation(j.b)
            Ea, Eb = sp.csr_matrix(Ea), sp.csr_matrix(Eb)
            a0 = Ea @ q0 + np.asarray(ea, float)
            b0 = Eb @ q0 + np.asarray(eb, float)
            ref_angle = np.arctan2(a0[0] * b0[1] - a0[1] * b0[0], a0 @ b0)
            back = np.array([[np.cos(ref_angle), np.sin(ref_angle)], [-np.sin(ref_angle), np.cos(ref_angle)]])
            rot_ops.append((Ea, np.asarray(ea, float)))
            rot_ops.append((sp.csr_matrix(back) @ Eb, back @ np.asarray(eb, float)))
        self.W, self.w0 = _stack(rot_ops, ndof)
        self.kr = np.array([j.stiffness for j in self.rotary], float)
        self.cr = np.array([j.damping for j in self.rotary], float)
        self.WT = self.W.T.tocsr()
        self.assembly = _BlockAssembly([(self.R, 2), (self.W, 4)], ndof)

    @property
    def active(self) -> bool:
        return bool(self.springs or self.rotary)

    def lengths(self, q: np.ndarray) -> np.ndarray:
        """Current length of each translational spring."""
        return np.linalg.norm((self.R @ q + self.r0).reshape(-1, 2), axis=1)

    def angles(self, q: np.ndarray) -> np.ndarray:
        """Rotation ``phi`` (rad, in ``(-pi, pi]``) of each rotational spring from its reference."""
        x = (self.W @ q + self.w0).reshape(-1, 2, 2)
        a, b = x[:, 0], x[:, 1]
        return np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ni,ni->n", a, b))

    def __call__(
        self, q: np.ndarray, v: np.ndarray | None = None, tangent: bool = True, rate_scale: float = 0.0
    ) -> tuple[float, np.ndarray, sp.csr_matrix | None]:
        """Energy, force ``dW/dq`` plus the damping force, and its tangent
        ``d force/dq + rate_scale d force/dv`` (``None`` without ``tangent``)."""
        energy = 0.0
        force = np.zeros(self.ndof)
        blocks = [np.zeros((len(self.springs), 2, 2)), np.zeros((len(self.rotary), 4, 4))]
        if self.springs:
            e, f, B = self._translational(q, v, tangent, rate_scale)
            energy, force, blocks[0] = energy + e, force + f, B
        if self.rotary:
            e, f, B = self._rotational(q, v, tangent, rate_scale)
            energy, force, blocks[1] = energy + e, force + f, B
        return energy, force, self.assembly.matrix(blocks) if tangent else None

    def _translational(
        self, q: np.ndarray, v: np.ndarray | None, tangent: bool, rate_scale: float
    ) -> tuple[float, np.ndarray, np.ndarray]:
        r = (self.R @ q + self.r0).reshape(-1, 2)
        length = np.linalg.norm(r, axis=1)
        bad = self.needs_direction & (length <= self.short)
        if bad.any():
            name = self.springs[int(np.argmax(bad))].name
            raise SolverError(f"spring {name!r} has zero length (its ends meet): it has no direction")
        safe = np.where(length > 0.0, length, 1.0)
        n = r / safe[:, None]
        k, c, l0 = self.k, self.c, self.l0
        stretch = length - l0
        energy = 0.5 * float(k @ stretch**2)
        ratio = np.where(length > 0.0, l0 / safe, 0.0)  # l0 / l, 0 where l0 = 0
        elastic = (k * (1.0 - ratio))[:, None] * r  # k (l - l0) n, exact at l = 0 when l0 = 0
        rate = None
        if v is not None and c.any():
            rate = (self.R @ v).reshape(-1, 2)
            ldot = np.einsum("ni,ni->n", n, rate)
            vec = elastic + (c * ldot)[:, None] * n
        else:
            ldot = np.zeros(len(k))
            vec = elastic
        force = self.RT @ vec.ravel()
        if not tangent:
            return energy, force, np.zeros((len(k), 2, 2))
        nn = n[:, :, None] * n[:, None, :]
        eye = np.eye(2)[None]
        # elastic: k nn^T + k (l - l0)/l (I - nn^T) = k [ (l0/l) nn^T + (1 - l0/l) I ]
        B = k[:, None, None] * (ratio[:, None, None] * nn + (1.0 - ratio)[:, None, None] * eye)
        if rate is not None:
            # damping c l' n: d/dr = c l'/l (I - nn^T) + c n (r'^T (I - nn^T)) / l; d/dr' = c nn^T
            inv = np.where(length > 0.0, 1.0 / safe, 0.0)
            P = eye - nn
            Pr = np.einsum("nij,nj->ni", P, rate)
            B = (
                B
                + (c * ldot * inv)[:, None, None] * P
                + (c * inv)[:, None, None] * n[:, :, None] * Pr[:, None, :]
            )
        if rate_scale and c.any():
            B = B + (rate_scale * c)[:, None, None] * nn
        return energy, force, B

    def _rotational(
        self, q: np.ndarray, v: np.ndarray | None, tangent: bool, rate_scale: float
    ) -> tuple[float, np.ndarray, np.ndarray]:
        x = (self.W @ q + self.w0).reshape(-1, 2, 2)
        a, b = x[:, 0], x[:, 1]
        phi = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ni,ni->n", a, b))
        names = [j.name for j in self.rotary]
        ga, Ha = _angle_gradient(a, names)
        gb, Hb = _angle_gradient(b, names)
        grad = np.concatenate([-ga, gb], axis=1)  # d phi / d(a, b): (n, 4)
        k, c = self.kr, self.cr
        energy = 0.5 * float(k @ phi**2)
        rate = None
        if v is not None and c.any():
            rate = (self.W @ v).reshape(-1, 4)
            phidot = np.einsum("ni,ni->n", grad, rate)
        else:
            phidot = np.zeros(len(k))
        moment = k * phi + c * phidot
        force = self.WT @ (moment[:, None] * grad).ravel()
        if not tangent:
            return energy, force, np.zeros((len(k), 4, 4))
        H = np.zeros((len(k), 4, 4))
        H[:, :2, :2] = -Ha
        H[:, 2:, 2:] = Hb
        B = moment[:, None, None] * H + k[:, None, None] * grad[:, :, None] * grad[:, None, :]
        if rate is not None:
            dphidot = np.einsum("nij,nj->ni", H, rate)  # d phi'/dx (H symmetric)
            B = B + c[:, None, None] * grad[:, :, None] * dphidot[:, None, :]
        if rate_scale and c.any():
            B = B + (rate_scale * c)[:, None, None] * grad[:, :, None] * grad[:, None, :]
        return energy, force, B


def spring_forces(
    problem: Any, q: np.ndarray, v: np.ndarray | None, tangent: bool, rate_scale: float = 0.0
) -> tuple[float, np.ndarray, sp.csr_matrix | None]:
    """Energy, force and tangent of the problem's spring-dampers at ``q, v`` (the
    problem's :class:`SpringForces`, built on first use and kept on the problem)."""
    forces = getattr(problem, "_spring_forces", None)
    if forces is None:
        forces = SpringForces(problem, getattr(problem, "springs", ()), getattr(problem, "body_joints", ()))
        problem._spring_forces = forces
    return forces(q, v, tangent, rate_scale)
