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

from ..isogeo import sets
from .bodies import BodyJoint
from .graph import components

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
        A.sum_duplicates()
        self.A = A
        self.n_linear = A.shape[0]
        # The rows fall apart into groups sharing no coordinate (a support, a joint, a
        # loop of joints): A^T nu = C splits into one small least squares per group, and
        # only the groups of the reported joints' rows are solved.
        self.row_group, self.col_group = _groups(A)
        joint_rows = np.concatenate([np.zeros(0, dtype=int), *self.linear_rows])
        self.groups = sets.unique(self.row_group[joint_rows])
        self.rows, self.cols = self._select(self.groups)
        AT = A[self.rows][:, self.cols].toarray().T
        self.pinv = np.linalg.pinv(AT) if AT.size else np.zeros((AT.shape[1], AT.shape[0]))
        self.sides = [self._side(source, j) for j in self.joints]
        self.side_cols = [np.column_stack([2 * s.pairs, 2 * s.pairs + 1]).ravel() for s in self.sides]
        self.side_rows = [A[r][:, c].toarray() for r, c in zip(self.linear_rows, self.side_cols)]
        """Per joint: its rows of ``A`` on the reported side's coordinates (dense)."""

    def _side(self, source: Any, joint: BodyJoint) -> _Side:
        if joint.a.kind == "ground" and joint.b.kind == "ground":
            raise ValueError(f"joint {joint.name!r} joins ground to ground")
        report, other, sign = (
            (joint.b, joint.a, 1.0) if joint.b.kind != "ground" else (joint.a, joint.b, -1.0)
        )

        def pairs_of(att: Any) -> np.ndarray:
            D, _ = source.attachment_point(att)
            E, _ = source.attachment_rotation(att)
            cols = sets.union(sp.csr_matrix(D).indices, sp.csr_matrix(E).indices)
            return sets.unique(cols // 2)

        pairs = sets.difference(pairs_of(report), pairs_of(other))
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
        """``nu`` of the linear rows and ``lam`` of the quadratic ones (``None`` without)
        with ``C = A^T nu + G^T lam``: ``lam`` as given (or fitted with ``nu``), ``nu``
        by least squares."""
        C = np.asarray(C, float)
        nu = np.zeros(self.n_linear)
        if G is None or G.shape[0] == 0:
            nu[self.rows] = self.pinv @ C[self.cols]
            return nu, None
        Gd = G.toarray() if sp.issparse(G) else np.asarray(G, float)
        if lam is not None:
            lam = np.asarray(lam, float)
            rest = C - Gd.T @ lam
            nu[self.rows] = self.pinv @ rest[self.cols]
            return nu, lam
        # fitted: the quadratic rows couple the groups whose coordinates they touch
        g_cols = np.flatnonzero(np.abs(Gd).sum(axis=0))
        touched = self.col_group[g_cols]
        rows, cols = self._select(sets.union(self.groups, touched[touched >= 0]))
        cols = sets.union(cols, g_cols)
        stacked = np.vstack([self.A[rows][:, cols].toarray(), Gd[:, cols]]).T
        sol = np.linalg.lstsq(stacked, C[cols], rcond=None)[0]
        nu[rows] = sol[: len(rows)]
        return nu, sol[len(rows) :]

    def _select(self, groups: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rows and the columns of ``groups``."""
        return np.flatnonzero(sets.member(self.row_group, groups)), np.flatnonzero(
            sets.member(self.col_group, groups)
        )

    def __call__(
        self, q: np.ndarray, C: np.ndarray, G: Any = None, lam: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Per joint name: ``(Fx, Fy)``, or ``(Fx, Fy, M)`` with a moment, that side
        ``b`` receives from side ``a`` (the moment about ``b``'s point); ``G`` the
        quadratic rows' gradients ``(count, ndof)`` at ``q`` and ``lam`` their
        multipliers, with ``C = A^T nu + G^T lam``."""
        nu, lam_ = self.multipliers(C, G, lam)
        Gd = None if lam_ is None else (G.toarray() if sp.issparse(G) else np.asarray(G, float))
        out: dict[str, np.ndarray] = {}
        pairs_q = q.reshape(-1, 2)
        for j, name in enumerate(self.names):
            side = self.sides[j]
            rows = self.linear_rows[j]
            # the joint's part on the side's coordinates
            C2 = (self.side_rows[j].T @ nu[rows]).reshape(-1, 2)
            qrows = self.quadratic_rows[j]
            if Gd is not None and lam_ is not None and len(qrows):
                C2 = C2 + (Gd[np.ix_(qrows, self.side_cols[j])].T @ lam_[qrows]).reshape(-1, 2)
            # its virtual work under a unit translation and a unit rotation of the side
            # about its point: the force and the moment the side receives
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


def _groups(A: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray]:
    """Group labels of the rows and columns of ``A`` (connected through shared columns;
    a column no row touches: -1)."""
    n_rows, n_cols = A.shape
    if not n_rows:
        return np.zeros(0, dtype=int), np.full(n_cols, -1)
    pattern = sp.csr_matrix((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape)
    rows = np.repeat(np.arange(n_rows), np.diff(pattern.indptr))
    _, label = components(n_rows + n_cols, rows, n_rows + pattern.indices)
    cols = label[n_rows:].copy()
    cols[np.diff(pattern.tocsc().indptr) == 0] = -1
    return label[:n_rows], cols


def joint_row_indices(problem: Any) -> tuple[list[list[int]], list[list[int]]]:
    """Per body joint of ``problem``, its rows of :attr:`Problem.constraints` and of
    :attr:`Problem.quadratic` (a quadratic row is the joint's when named
    ``"<joint>.<what>"``; one the problem dropped as dependent is nobody's).

    The linear rows are those the joint makes on its own
    (:func:`~bezbeam.solver.mechanism.joint_rows`, a driven beam node's clamp, a driven
    body's ``(c, s)``), found among the problem's rows; where rows are equal (a support
    and a joint holding the same coordinates) the joint takes the later one.
    """
    from .constraints import support_constraints
    from .mechanism import joint_rows

    size = float(problem.mesh.lengths.sum())
    where: dict[Any, list[int]] = {}
    for i, row in enumerate(problem.constraints):
        where.setdefault(row, []).append(i)
    linear: list[list[int]] = []
    for j in problem.body_joints:
        own = joint_rows(problem.mechanism, [j], size)
        rows = list(own.linear)
        for node, _ in own.driven_nodes:  # held as a clamp turned by the drive
            rows += support_constraints(problem.mesh, node, "clamp")
        for body_rows, _, _ in own.driven_bodies:
            rows += body_rows
        found = []
        for row in rows:
            left = where.get(row)
            if not left:
                raise ValueError(f"joint {j.name!r}: a row of it is not among the problem's constraints")
            found.append(left.pop())
        linear.append(sorted(found))
    names = list(problem.quadratic.names)
    quadratic = [[i for i, n in enumerate(names) if n.startswith(f"{j.name}.")] for j in problem.body_joints]
    return linear, quadratic


def reactions_of(problem: Any) -> JointReactions:
    """The problem's :class:`JointReactions`, built on first use and kept on it."""
    rx = getattr(problem, "_joint_reactions", None)
    if rx is None:
        linear, quadratic = joint_row_indices(problem)
        pairs = np.concatenate([problem.mesh.point_pairs, np.tile([True, False], len(problem.bodies))])
        rx = JointReactions(problem, problem.body_joints, problem.constraint_matrix, linear, quadratic, pairs)
        problem._joint_reactions = rx
    return rx


def joint_reactions(
    problem: Any,
    q: np.ndarray,
    v: np.ndarray | None,
    qdd: np.ndarray | None,
    lam: np.ndarray | None = None,
    t: float = 0.0,
) -> dict[str, np.ndarray]:
    """Per body joint of ``problem`` (by name): the force ``(Fx, Fy)`` (and for fixed,
    prismatic and driven revolute joints the moment, ``(Fx, Fy, M)``, about ``b``'s
    point) that side ``b`` receives from side ``a``, at the full state ``q, v, q''`` and
    time ``t``. ``lam`` are the solver's multipliers of :attr:`Problem.quadratic`
    (``M q'' + Q - f + G^T lam`` in the span of the linear rows; ``None``: fitted with
    them). ``qdd = None``, ``v = None``: a static state."""
    if not problem.body_joints:
        return {}
    rx = reactions_of(problem)
    _, Q, _ = problem.internal(q, tangent=False, v=v)
    f, _ = problem.loads.force(q, t, 1.0, tangent=False)
    C = Q - f if qdd is None else problem.M @ qdd + Q - f
    G = problem.quadratic.full_gradient(q) if problem.quadratic.count else None
    return rx(q, C, G, None if lam is None or G is None else -np.asarray(lam, float))
