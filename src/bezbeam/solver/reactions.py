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
of side ``b``, is a force ``F`` at ``b``'s point and a moment ``M`` on ``b``'s rotation:

    C_j|b = D_b^T F + E_b^T (J e / |e|^2) M + E_b^T e s

(``r = D q + d`` the point, ``e = E q + e0`` the rotation vector, ``J`` the quarter turn;
``s`` a force along ``e`` that does no work on a rigid rotation, the part that keeps
``|e|`` where it is), solved by least squares. Where side ``b`` is ground, side ``a``'s
reaction is taken with the opposite sign (and the moment carried to ``b``'s point).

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

_J = np.array([[0.0, -1.0], [1.0, 0.0]])

WITH_MOMENT = ("fixed", "prismatic")
"""Joint kinds whose reaction includes a moment (a revolute joint's only when driven)."""


@dataclass(frozen=True)
class _Side:
    """The reported side of a joint: its point and rotation operators on its columns."""

    cols: np.ndarray  # its coordinates (those of the other side left out)
    basis_D: np.ndarray  # (len(cols), 2): D^T on cols
    E_cols: np.ndarray  # (len(cols), 2): E^T on cols
    D: sp.csr_matrix  # the point r = D q + d
    d: np.ndarray
    E: sp.csr_matrix  # the rotation vector e = E q + e0
    e: np.ndarray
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
        moments: Sequence[bool] | None = None,
    ) -> None:
        self.ndof = int(source.ndof)
        self.joints = list(joints)
        self.names = [j.name for j in self.joints]
        self.linear_rows = [np.asarray(r, dtype=int) for r in linear_rows]
        self.quadratic_rows = [np.asarray(r, dtype=int) for r in quadratic_rows]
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
        self.AT = AT
        self.pinv = np.linalg.pinv(AT) if AT.size else np.zeros((AT.shape[1], AT.shape[0]))
        self.sides = [self._side(source, j) for j in self.joints]

    def _side(self, source: Any, joint: BodyJoint) -> _Side:
        if joint.a.kind == "ground" and joint.b.kind == "ground":
            raise ValueError(f"joint {joint.name!r} joins ground to ground")
        report, other, sign = (
            (joint.b, joint.a, 1.0) if joint.b.kind != "ground" else (joint.a, joint.b, -1.0)
        )
        D, d = source.attachment_point(report)
        E, e = source.attachment_rotation(report)
        Dr, Er = sp.csr_matrix(D), sp.csr_matrix(E)
        dr, er = np.asarray(d, float), np.asarray(e, float)
        Do, _ = source.attachment_point(other)
        Eo, _ = source.attachment_rotation(other)
        own = np.union1d(Dr.indices, Er.indices)
        theirs = np.union1d(sp.csr_matrix(Do).indices, sp.csr_matrix(Eo).indices)
        cols = np.setdiff1d(own, theirs)
        return _Side(
            cols,
            Dr[:, cols].toarray().T,
            Er[:, cols].toarray().T,
            Dr,
            dr,
            Er,
            er,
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
        for j, name in enumerate(self.names):
            side = self.sides[j]
            rows = self.linear_rows[j]
            Cj = np.zeros(self.ndof)
            if len(rows):
                Cj += self.A[rows].T @ nu[rows]
            if quad is not None and len(self.quadratic_rows[j]):
                Cj += np.asarray(quad[self.quadratic_rows[j]].sum(axis=0)).ravel()
            e = side.E @ q + side.e
            ee = float(e @ e)
            basis = np.column_stack([side.basis_D, side.E_cols @ (_J @ e) / ee, side.E_cols @ e])
            F0, F1, M, _ = np.linalg.lstsq(basis, Cj[side.cols], rcond=None)[0]
            F = np.array([F0, F1])
            if side.sign < 0:  # b is ground: it receives the opposite of what a receives
                lever = side.D @ q + side.d - side.b_point
                M = -(M + lever[0] * F[1] - lever[1] * F[0])
                F = -F
            out[name] = np.array([F[0], F[1], M]) if self.moments[j] else F
        return out
