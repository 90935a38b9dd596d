"""Prescribed motion of supports, sliders, and rigid motions of the coordinates.

A support with a motion (``x(t)``, ``y(t)``: the node's displacement from its reference
position; ``angle(t)``: the rotation of the held cross-section, counter-clockwise) holds
its coordinates at the rigidly moved reference values. A held coordinate pair ``Q_j``
of the node at ``r0`` becomes

    b_j(t) = tau_j (r0 + s(t)) + R(theta(t)) (Q_j - tau_j r0)

with ``tau_j = 1`` for a point (a position, a Bézier control point) and ``0`` for a
vector (an ANCF gradient), ``s = (x, y)``. The constraints stay linear in ``q``; only
their right-hand sides ``b`` move, so the elimination ``q = Z u + q_p`` keeps its
``Z`` and ``q_p = P b`` (:class:`~bezbeam.solver.constraints.Elimination`) becomes

    q = Z u + h(t),   h = q_p + P (b(t) - b(0)),   h' = P b',   h'' = P b'',

exact from the motion functions' derivatives (the chain rule through ``R(theta)``:
``d/dt R w = theta' J R w``, ``d2/dt2 R w = theta'' J R w - theta'^2 R w``, ``J`` the
quarter turn). A slider holds ``n . (r - r0 - s(t)) = 0``, ``n`` the unit normal of
its direction: one row, rotation and the motion along the line free.

In the equations of motion the drive enters as the known force ``-Z^T M h''(t)`` on
the free coordinates, at the time of the inertia term (generalized-alpha enforces
``M qdd = f - Q`` at ``t_{n+1}``: the method stays second order), and through ``h(t)``
in the configuration. In a static analysis the motion is read at the static time and
scaled by the load factor, like the loads (``s = lambda s(t)``, ``theta = lambda theta(t)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..isogeo import sets
from .constraints import Elimination, LinearConstraint
from .loads import TimeFunction
from .mesh import BeamMesh


@dataclass(frozen=True)
class Motion:
    """Prescribed motion of a support: displacement ``x``, ``y`` (m) and rotation
    ``angle`` (rad, counter-clockwise) as time functions with their derivatives
    (:class:`bezbeam.solver.loads.TimeFunction`: a formula, a constant, ...); ``None``
    is zero."""

    x: TimeFunction | None = None
    y: TimeFunction | None = None
    angle: TimeFunction | None = None

    @property
    def functions(self) -> tuple[TimeFunction | None, TimeFunction | None, TimeFunction | None]:
        return self.x, self.y, self.angle

    def state(self, t: float) -> np.ndarray:
        """``(3, 3)``: rows value, rate, acceleration; columns x, y, angle."""
        out = np.zeros((3, 3))
        for k, f in enumerate((self.x, self.y, self.angle)):
            if f is not None:
                out[:, k] = f.derivatives(t)
        return out


QUARTER = np.array([[0.0, -1.0], [1.0, 0.0]])
"""The quarter turn ``J``: ``J (x, y) = (-y, x)``."""


def rotation(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def slider_constraint(mesh: BeamMesh, node: int, direction: tuple[float, float]) -> LinearConstraint:
    """``n . r = n . r0`` at ``node``: the node stays on the line through its reference
    position along ``direction`` (``ValueError`` for a zero direction)."""
    d = np.asarray(direction, dtype=float)
    length = float(np.hypot(d[0], d[1]))
    if not length > 0 or not np.isfinite(length):
        raise ValueError(f"a slider needs a direction of nonzero length, got {list(direction)}")
    n = QUARTER @ (d / length)
    ix, iy = (int(i) for i in mesh.node_dofs(node, ("position",)))
    return LinearConstraint((ix, iy), (float(n[0]), float(n[1])), float(n @ mesh.q0[[ix, iy]]))


@dataclass(frozen=True)
class DrivenSupport:
    """The rows ``rows`` (indices into the constraint list) of one driven support:
    ``b_k = tau_k e_k . (r0 + s) + e_k . R(theta) w_k``, each row's ``coeffs`` being
    ``(e0, e1, tau, w0, w1)``: its direction ``e``, whether it holds a point, and the held
    offset ``w`` from the node at ``r0``."""

    motion: Motion
    rows: np.ndarray
    coeffs: tuple[tuple[float, float, float, float, float], ...]
    r0: tuple[float, float]

    def rhs(self, t: float, scale: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``b, b', b''`` of the rows at ``t``; with ``scale`` (static) the values of the
        motion scaled by it and no rates. (Plain floats: a support has a few rows, and
        the compiled engine asks for them every step.)"""
        zero = (0.0, 0.0, 0.0)
        if scale == 0.0:  # the reference (the motion is not evaluated)
            fx = fy = fa = zero
        else:
            fx, fy, fa = (zero if f is None else f.derivatives(t) for f in self.motion.functions)
        if scale is not None:
            fx, fy, fa = ((scale * f[0], 0.0, 0.0) for f in (fx, fy, fa))
        (sx, sdx, sddx), (sy, sdy, sddy), (th, thd, thdd) = fx, fy, fa
        c, s = math.cos(th), math.sin(th)
        px, py = self.r0[0] + sx, self.r0[1] + sy
        k = len(self.coeffs)
        b, bd, bdd = np.empty(k), np.empty(k), np.empty(k)
        for i, (e0, e1, tau, w0, w1) in enumerate(self.coeffs):
            rw0, rw1 = c * w0 - s * w1, s * w0 + c * w1  # R w
            jr0, jr1 = -rw1, rw0  # J R w
            b[i] = tau * (e0 * px + e1 * py) + e0 * rw0 + e1 * rw1
            bd[i] = tau * (e0 * sdx + e1 * sdy) + thd * (e0 * jr0 + e1 * jr1)
            bdd[i] = (
                tau * (e0 * sddx + e1 * sddy)
                + e0 * (thdd * jr0 - thd * thd * rw0)
                + e1 * (thdd * jr1 - thd * thd * rw1)
            )
        return b, bd, bdd


class Drive:
    """The prescribed part ``h(t)`` of ``q = Z u + h(t)`` and its rates, for the
    supports in ``driven``; with none, ``h = q_p`` and the rates vanish (``active``
    is ``False``)."""

    def __init__(self, mesh: BeamMesh, elimination: Elimination, driven: list[DrivenSupport]) -> None:
        self.q_p = elimination.q_p
        self.ndof = elimination.Z.shape[0]  # all coordinates (beams, then rigid bodies)
        self.supports = driven
        rows = np.concatenate([d.rows for d in driven]) if driven else np.zeros(0, dtype=int)
        self.rows = rows
        P = elimination.P if elimination.P is not None else sp.csr_matrix((self.ndof, 0))
        self.P = P[:, rows].tocsr() if rows.size else sp.csr_matrix((self.ndof, 0))
        """``(ndof, k)``: the driven rows' right-hand sides to ``h``."""
        self.b0 = np.concatenate([d.rhs(0.0, 0.0)[0] for d in driven]) if driven else np.zeros(0)
        self.dofs = sets.unique(self.P.nonzero()[0])
        """The coordinates a drive moves."""
        self._last: tuple[tuple[float, float | None], tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None

    @property
    def active(self) -> bool:
        return bool(self.supports)

    def rhs(self, t: float, scale: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``b - b(0 motion), b', b''`` of the driven rows (see :meth:`DrivenSupport.rhs`);
        the last one is kept (a step asks for the same time in every Newton iteration)."""
        if not self.supports:
            z = np.zeros(0)
            return z, z, z
        key, last = (t, scale), self._last  # read once: the solve loop's thread may ask too
        if last is not None and last[0] == key:
            return last[1]
        if len(self.supports) == 1:
            b, bd, bdd = self.supports[0].rhs(t, scale)
        else:
            parts = [d.rhs(t, scale) for d in self.supports]
            b, bd, bdd = (np.concatenate([p[i] for p in parts]) for i in range(3))
        out = (b - self.b0, bd, bdd)
        self._last = (key, out)
        return out

    def values(self, t: float, scale: float = 1.0) -> np.ndarray:
        """``h`` at ``t`` (a static load factor ``scale`` scales the motion's values)."""
        if not self.supports:
            return self.q_p
        db, _, _ = self.rhs(t, None if scale == 1.0 else scale)
        return self.q_p + self.P @ db

    def rates(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``h, h', h''`` at ``t``."""
        if not self.supports:
            z = np.zeros(self.ndof)
            return self.q_p, z, z
        db, bd, bdd = self.rhs(t)
        return self.q_p + self.P @ db, self.P @ bd, self.P @ bdd


def driven_support(
    mesh: BeamMesh, node: int, motion: Motion, rows: list[int], constraints: list[LinearConstraint]
) -> DrivenSupport:
    """:class:`DrivenSupport` of the support at ``node`` whose rows are ``rows`` of
    ``constraints``: single-coordinate rows hold a coordinate, a two-coordinate row is
    a slider's (its coefficients the normal, on the position)."""
    pos = mesh.node_dofs(node, ("position",))
    r0 = mesh.q0[pos].astype(float)
    points = mesh.point_pairs
    coeffs = []
    for k in rows:
        c = constraints[k]
        if len(c.dofs) == 1:  # holds one coordinate: x or y of a point or a vector
            i = c.dofs[0]
            e = np.eye(2)[i % 2]
            tau = 1.0 if points[i // 2] else 0.0
            w = mesh.q0[2 * (i // 2) : 2 * (i // 2) + 2] - tau * r0
        else:  # a slider: the normal on the position
            e, tau, w = np.array(c.coeffs, dtype=float), 1.0, np.zeros(2)
        coeffs.append((float(e[0]), float(e[1]), tau, float(w[0]), float(w[1])))
    return DrivenSupport(motion, np.asarray(rows, dtype=int), tuple(coeffs), (float(r0[0]), float(r0[1])))


def rigid_velocity(
    mesh: BeamMesh,
    q: np.ndarray,
    velocity: tuple[float, float] = (0.0, 0.0),
    angular_velocity: float = 0.0,
    center: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """The coordinates' velocity of the rigid velocity field ``r' = v + w J (r - c)`` at
    the configuration ``q``: a point moves with the field, a vector turns (``d' = w J d``).
    Rigid bodies' coordinates after the beam DOFs (``x, y, c, s`` each) move alike: the
    centre a point, ``(c, s)`` a vector."""
    pairs = q.reshape(-1, 2)
    points = mesh.point_pairs
    if len(q) > mesh.ndof:
        points = np.concatenate([points, np.tile([True, False], (len(q) - mesh.ndof) // 4)])
    points = points[:, None]
    rel = pairs - np.where(points, np.asarray(center, float), 0.0)
    out = angular_velocity * rel @ QUARTER.T + np.where(points, np.asarray(velocity, float), 0.0)
    return out.reshape(-1)
