"""Joint reactions: the force (and moment) a joint passes from its side ``a`` to side ``b``.

The constraints exert on the system the generalised force

    C = M q'' + Q(q, q') - f(q, t)

(``Q`` internal forces, springs and dampers included; ``f`` the external loads), the
sum over the constraint rows of their gradients times multipliers:
``C = A^T nu + G(q)^T lam`` (``A`` the linear rows, eliminated in the solvers; ``G`` the
gradients of the quadratic rows, held by multipliers). ``nu`` is recovered by least
squares on the columns the rows touch (``A`` is constant: its pseudo-inverse is built
once); the quadratic multipliers are the solver's ``lam`` or, without them, fitted with
``nu``. A joint's part ``C_j`` (its own rows times their multipliers), on the coordinates
of side ``b``, is what ``b`` receives: its virtual work under a unit rigid translation of
``b`` is the force ``F``, under a unit rigid rotation of ``b`` about its point the moment

    M = sum over b's coordinate pairs of  (p_i - r_b) x C_i   (points p_i)
                                        +  d_i x C_i         (vectors d_i)

(a point moves with a rigid motion, a vector only turns: a body's centre and ``(c, s)``,
a Bézier control point, an ANCF gradient). For a body this is the force at the joint's
point and the moment about it; for a beam node, the moment on its cross-section (the
point moment's work ``M dtheta``). Where side ``b`` is ground, side ``a``'s reaction is
taken with the opposite sign and the moment carried to ``b``'s point.

A rotational spring-damper at a joint is not a reaction (it is in ``Q``); a drive's
moment is. Where the rows of the joints and supports are redundant (a statically
indeterminate mechanism) the reactions are not unique: the least squares gives the one
of least norm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .bodies import BodyJoint

WITH_MOMENT = ("fixed", "prismatic")
"""Joint kinds whose reaction includes a moment (a revolute joint's only when driven)."""


@dataclass(frozen=True)
class _Side:
    """The reported side of a joint: its coordinate pairs and its point."""

    pairs: np.ndarray  # coordinate pairs of the side (those it shares with the other left out)
    points: np.ndarray  # (len(pairs),) bool: a point (moves with a translation) or a vector
    D: sp.csr_matrix  # the side's point r = D q + d
    d: np.ndarray
    sign: float  # +1: side b; -1: side a (b is ground)
    b_point: np.ndarray  # b's point when b is ground (the moment is carried there)


class JointReactions:
    """The reactions of ``joints``, with what does not change built once.

    Parameters
    ----------
    source
        Has ``ndof``, ``attachment_point(att)`` and ``attachment_rotation(att)`` (the
        :class:`~bezbeam.solver.problem.Problem`).
    joints
        The joints to report.
    A
        ``(rows, ndof)`` linear constraint matrix (supports, joints, drives: all rows).
    linear_rows, quadratic_rows
        Per joint, its rows of ``A`` and of the quadratic constraints.
    point_pairs
        ``(ndof / 2,)``: whether each coordinate pair is a point (a translation moves
        it: a position, a Bézier control point, a body's centre) or a vector (a
        rotation turns it: an ANCF gradient, a body's ``(c, s)``).
    moments
        Per joint, whether its reaction has a moment (default: :data:`WITH_MOMENT`
        and driven revolute joints).
    """

    def __init__(
        self,
        source: Any,
        joints: Sequence[BodyJoint],
        A: sp.csr_matrix,
        linear_rows: Sequence[Sequence[int]],
        quadratic_rows: Sequence[Sequence[int]],
        point_pairs: np.ndarray,
        moments: Sequence[bool] | None = None,
    ) -> None:
        self.ndof = int(source.ndof)
        self.joints = list(joints)
        self.names = [j.name for j in self.joints]
        self.linear_rows = [np.asarray(r, dtype=int) for r in linear_rows]
        self.quadratic_rows = [np.asarray(r, dtype=int) for r in quadratic_rows]
        self.point_pairs = np.asarray(point_pairs, bool)
        self.moments = (
            list(moments)
            if moments is not None
            else [
                j.kind in WITH_MOMENT or (j.kind == "revolute" and j.angle is not None) for j in self.joints
            ]
        )
        A = sp.csr_matrix(A)
        self.A = A
        self.n_linear = A.shape[0]
        self.cols = np.unique(A.indices) if A.nnz else np.zeros(0, dtype=int)
        AT = A[:, self.cols].toarray().T if A.shape[0] else np.zeros((0, 0))
        self.pinv = np.linalg.pinv(AT) if AT.size else np.zeros((AT.shape[1], AT.shape[0]))
        self.sides = [self._side(source, j) for j in self.joints]

    def _side(self, source: Any, joint: BodyJoint) -> _Side:
        if joint.a.kind == "ground" and joint.b.kind == "ground":
            raise ValueError(f"joint {joint.name!r} joins ground to ground")
        report, other, sign = (
            (joint.b, joint.a, 1.0) if joint.b.kind != "ground" else (joint.a, joint.b, -1.0)
        )

        def pairs_of(att: Any) -> np.ndarray:
            D, _ = source.attachment_point(att)
            E, _ = source.attachment_rotation(att)
            cols = np.union1d(sp.csr_matrix(D).indices, sp.csr_matrix(E).indices)
            return np.unique(cols // 2)

        pairs = np.setdiff1d(pairs_of(report), pairs_of(other))
        D, d = source.attachment_point(report)
        return _Side(
            pairs,
            self.point_pairs[pairs],
            sp.csr_matrix(D),
            np.asarray(d, float),
            sign,
            np.asarray(other.point, float),
        )

    def multipliers(
        self, C: np.ndarray, G: Any = None, lam: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``nu`` of the linear rows and the forces ``G^T diag(lam)`` of the quadratic
        rows (``(n_quadratic, ndof)`` rows; ``None`` without quadratic rows) such that
        ``C = A^T nu + sum of those rows``, least squares."""
        C = np.asarray(C, float)
        if G is None or sp.csr_matrix(G).shape[0] == 0:
            return self.pinv @ C[self.cols], None
        G = sp.csr_matrix(G)
        if lam is not None:
            rows = sp.diags(np.asarray(lam, float)) @ G
            rest = C - G.T @ lam
            return self.pinv @ rest[self.cols], sp.csr_matrix(rows)
        cols = np.union1d(self.cols, np.unique(G.indices))
        stacked = sp.vstack([self.A, G], format="csr")[:, cols].toarray().T
        sol = np.linalg.lstsq(stacked, C[cols], rcond=None)[0]
        nu, lam_fit = sol[: self.n_linear], sol[self.n_linear :]
        return nu, sp.csr_matrix(sp.diags(lam_fit) @ G)

    def __call__(
        self, q: np.ndarray, C: np.ndarray, G: Any = None, lam: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Per joint name: ``(Fx, Fy)``, or ``(Fx, Fy, M)`` with a moment, that side
        ``b`` receives from side ``a`` (the moment about ``b``'s point)."""
        nu, quad = self.multipliers(C, G, lam)
        out: dict[str, np.ndarray] = {}
        pairs_q = q.reshape(-1, 2)
        for j, name in enumerate(self.names):
            side = self.sides[j]
            rows = self.linear_rows[j]
            Cj = np.zeros(self.ndof)
            if len(rows):
                Cj += self.A[rows].T @ nu[rows]
            if quad is not None and len(self.quadratic_rows[j]):
                Cj += np.asarray(quad[self.quadratic_rows[j]].sum(axis=0)).ravel()
            # virtual work of the side's part under a unit translation and a unit rotation
            # about its point: the force and the moment it receives
            C2 = Cj.reshape(-1, 2)[side.pairs]
            r = side.D @ q + side.d
            rel = pairs_q[side.pairs] - np.where(side.points[:, None], r, 0.0)
            F = C2[side.points].sum(axis=0)
            M = float(np.sum(rel[:, 0] * C2[:, 1] - rel[:, 1] * C2[:, 0]))
            if side.sign < 0:  # b is ground: it receives the opposite of what a receives
                lever = r - side.b_point
                M = -(M + lever[0] * F[1] - lever[1] * F[0])
                F = -F
            out[name] = np.array([F[0], F[1], M]) if self.moments[j] else F
        return out
