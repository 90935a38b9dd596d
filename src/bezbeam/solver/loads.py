"""External loads: gravity, point forces, point moments and distributed loads, with time
functions.

A point moment ``M`` at a node does the virtual work ``M dtheta`` with ``theta`` the
angle of the cross-section director ``d = r_y`` there, so its generalised force is
``M L^T perp(d)/|d|^2`` (``L`` the linear map from DOFs to ``d``): the moment turns
the cross-section, as in the element kinematics, and has a symmetric tangent
(it is conservative: potential ``-M theta``). A point force at a node acts on the
node's position, which is a coordinate in both bases.

:func:`moment_terms` is that force and tangent in the director's components, plain
Python on floats: :meth:`LoadSet.force` calls it, and the compiled engine's kernels
compile this very function with numba, so the formula is written once.

**Time functions.** A time function is a callable ``f(t) -> float`` with a method
``derivatives(t) -> (f, df/dt, d2f/dt2)`` (:class:`TimeFunction`): :data:`constant`,
:class:`Ramp`, :class:`Sine`, :class:`Table` here, and a formula in ``t``
(:class:`bezbeam.formula.Formula`, exact symbolic derivatives). A load multiplies its
vector by ``f(t)``; a prescribed motion also needs the rates. At a kink (the end of a
ramp, a table's breakpoint) the derivatives are those of the piece that starts there
(the right derivatives), as ``where(t < a, ...)`` of a formula gives.

A distributed load (:class:`DistributedLoad`) on the whole structure or on one beam has
two parts. ``q = (qx, qy)`` (N per metre of *reference* arc length, fixed direction)
gives the consistent nodal vector ``integral S^T q |r0_x| dx`` (a constant vector times
the time function, like gravity). ``pressure = p`` (N/m, a follower load) acts along
``perp(r_x)``, the current tangent turned by +90 degrees, with the magnitude ``p`` per
unit of *current* length: ``f = p integral S^T perp(r_x) dx`` is linear in ``q``,
``f = p P q`` with the constant sparse matrix ``P = integral S^T ROT90 S_x dx``, and its
load stiffness ``df/dq = p P``. Positive ``p`` pushes toward the left of the curve's
direction (the side of the reference normal and the director ``r_y``): inward on a
counter-clockwise closed curve, i.e. an external pressure. ``P`` is symmetric but for
the two ends of each loaded curve (``P - P^T = [S^T ROT90 S]`` at the ends: a pressure
on a closed curve is conservative, on an open one it is not).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from .mesh import BeamMesh
from .quadrature import gauss


class TimeFunction(Protocol):
    """A time function: ``f(t)``, and ``derivatives(t) -> (f, df/dt, d2f/dt2)``."""

    def __call__(self, t: float, /) -> float: ...

    def derivatives(self, t: float, /) -> tuple[float, float, float]: ...


@dataclass(frozen=True)
class Constant:
    """The constant time function ``value``."""

    value: float = 1.0

    def __call__(self, t: float) -> float:
        return self.value

    def derivatives(self, t: float) -> tuple[float, float, float]:
        return self.value, 0.0, 0.0


constant = Constant(1.0)
"""The constant time function 1 (the default of every load; the compiled engine
recognises it by identity)."""


def load_sum(
    terms: Sequence[tuple[np.ndarray, TimeFunction]], t: float, size: int, scale: float = 1.0
) -> np.ndarray:
    """``sum scale time(t) vec`` over the ``(vec, time)`` terms: the force of the loads
    that do not depend on the configuration (gravity, point forces), in whatever
    coordinates the vectors are (full, or reduced by a solver)."""
    f = np.zeros(size)
    for vec, time in terms:
        f += scale * time(t) * vec
    return f


def moment_terms(m: float, d0: float, d1: float) -> tuple[float, float, float, float, float]:
    """Force and tangent of a moment ``m`` on the director ``d = (d0, d1)``: ``f = m g``
    with ``g = dtheta/dd = perp(d)/|d|^2``, and ``df/dd = m H`` with the (symmetric)
    Hessian ``H = ROT90/|d|^2 - 2 g d^T/|d|^2`` of the director angle. Returns
    ``(f0, f1, H00, H01, H11)`` (``H10 = H01``), the ``H`` entries times ``m``."""
    rho2 = d0 * d0 + d1 * d1
    g0, g1 = -d1 / rho2, d0 / rho2
    return (
        m * g0,
        m * g1,
        m * (-2.0 * g0 * d0 / rho2),
        m * ((-1.0 - 2.0 * g0 * d1) / rho2),
        m * (-2.0 * g1 * d1 / rho2),
    )


@dataclass(frozen=True)
class Ramp:
    """``t / duration`` up to ``duration``, then 1."""

    duration: float

    def __call__(self, t: float) -> float:
        return min(max(t / self.duration, 0.0), 1.0) if self.duration > 0 else 1.0

    def derivatives(self, t: float) -> tuple[float, float, float]:
        rising = self.duration > 0 and 0.0 <= t < self.duration
        return self(t), 1.0 / self.duration if rising else 0.0, 0.0


@dataclass(frozen=True)
class Sine:
    """``amplitude * sin(2 pi frequency t + phase) + offset``."""

    frequency: float
    amplitude: float = 1.0
    phase: float = 0.0
    offset: float = 0.0

    def __call__(self, t: float) -> float:
        return self.amplitude * np.sin(2 * np.pi * self.frequency * t + self.phase) + self.offset

    def derivatives(self, t: float) -> tuple[float, float, float]:
        w = 2 * math.pi * self.frequency
        s, c = math.sin(w * t + self.phase), math.cos(w * t + self.phase)
        a = self.amplitude
        return self(t), a * w * c, -a * w * w * s


@dataclass(frozen=True)
class Table:
    """Piecewise-linear table ``(t_i, f_i)``, held constant outside."""

    t: tuple[float, ...]
    f: tuple[float, ...]

    def __call__(self, t: float) -> float:
        # np.interp's formula on the piece found by bisection: a scalar in a fraction of
        # np.interp's time (a table is read once or twice a step)
        i = bisect.bisect_right(self.t, t) - 1  # the piece [t_i, t_i+1) that holds t
        if i < 0:
            return float(self.f[0])
        if i >= len(self.t) - 1:
            return float(self.f[-1])
        slope = (self.f[i + 1] - self.f[i]) / (self.t[i + 1] - self.t[i])
        return float(slope * (t - self.t[i]) + self.f[i])

    def derivatives(self, t: float) -> tuple[float, float, float]:
        i = bisect.bisect_right(self.t, t) - 1  # the piece [t_i, t_i+1) that holds t
        if i < 0 or i >= len(self.t) - 1:
            return self(t), 0.0, 0.0
        slope = (self.f[i + 1] - self.f[i]) / (self.t[i + 1] - self.t[i])
        return self(t), slope, 0.0


@dataclass(frozen=True)
class PointLoad:
    """Force ``(fx, fy)`` and moment at ``node``, scaled by ``time(t)``."""

    node: int
    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0
    time: TimeFunction = field(default=constant)


@dataclass(frozen=True)
class DistributedLoad:
    """``q = (qx, qy)`` N per metre of reference length and/or a follower ``pressure`` N/m
    (positive toward the left of the curve's direction) on beam ``beam`` (``None``: every
    beam), scaled by ``time(t)`` (see the module docstring)."""

    q: tuple[float, float] = (0.0, 0.0)
    pressure: float = 0.0
    beam: int | None = None
    time: TimeFunction = field(default=constant)


DISTRIBUTED_POINTS = 5
"""Gauss points per element of the distributed loads (the pressure matrix is exact from 3)."""


def distributed_operators(mesh: BeamMesh, beam: int | None) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
    """The pieces of a distributed load on ``beam`` (``None``: all): the vectors
    ``integral S^T |r0_x| dx`` for a unit load along x and along y (global DOFs), and
    the pressure matrix ``P = integral S^T ROT90 S_x dx`` (sparse, global DOFs)."""
    xi, w = gauss(DISTRIBUTED_POINTS)
    s = mesh.shapes(xi, 0.0 * xi)
    r0x = np.einsum("eqi,eic->eqc", s.Sx, mesh.e0)
    dx = w[None, :] * mesh.lengths[:, None]  # (n, q)
    keep = np.zeros(mesh.n_elements)
    if beam is None:
        keep[:] = 1.0
    else:
        counts = mesh.beam_elements
        start = sum(counts[:beam])
        keep[start : start + counts[beam]] = 1.0
    dx = dx * keep[:, None]
    unit = np.einsum("eq,eqi->ei", dx * np.linalg.norm(r0x, axis=-1), s.S)
    vectors = []
    for c in range(2):
        blocks = np.zeros((mesh.n_elements, 6, 2))
        blocks[:, :, c] = unit
        vectors.append(mesh.assembler.vector(blocks))
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    scalar = np.einsum("eq,eqi,eqj->eij", dx, s.S, s.Sx)
    blocks = np.einsum("eij,cd->eicjd", scalar, rot).reshape(-1, 12, 12)
    P = mesh.assembler.matrix(blocks).copy()  # a copy: the assembler's index arrays are shared
    P.eliminate_zeros()
    return vectors[0], vectors[1], P


@dataclass(frozen=True)
class Gravity:
    """Uniform gravity ``g`` (m/s^2), scaled by ``time(t)``."""

    g: tuple[float, float]
    time: TimeFunction = field(default=constant)


class LoadSet:
    """Loads of one mesh, with their operators built once.

    Parameters
    ----------
    mesh
        The beam.
    loads
        ``Gravity``, ``PointLoad`` and ``DistributedLoad`` items.
    gravity_unit
        Callable ``g -> generalised gravity force`` (from the mass module).
    """

    def __init__(
        self,
        mesh: BeamMesh,
        loads: list,
        gravity_unit: Callable[[np.ndarray], np.ndarray],
        ndof: int | None = None,
        torques: Sequence[tuple[tuple[int, int], float, TimeFunction]] = (),
    ) -> None:
        self.ndof = mesh.ndof if ndof is None else ndof
        pad = self.ndof > mesh.ndof

        def vec(v: np.ndarray) -> np.ndarray:
            return np.concatenate([v, np.zeros(self.ndof - len(v))]) if pad and len(v) < self.ndof else v

        def op(A: sp.csr_matrix) -> sp.csr_matrix:
            if not pad:
                return A
            A = sp.csr_matrix(A)
            return sp.csr_matrix((A.data, A.indices, A.indptr), shape=(A.shape[0], self.ndof))

        self.gravity = [
            (vec(gravity_unit(np.asarray(ld.g, float))), ld.time) for ld in loads if isinstance(ld, Gravity)
        ]
        self.forces: list[tuple[np.ndarray, TimeFunction]] = []
        self.moments: list[tuple[sp.csr_matrix, float, TimeFunction]] = []
        self.pressures: list[tuple[sp.csr_matrix, float, TimeFunction]] = []
        self.torques = list(torques)
        """Torques on rigid bodies: ``((c, s) coordinates, torque, time)``."""
        for ld in loads:
            if isinstance(ld, DistributedLoad):
                ux, uy, P = distributed_operators(mesh, ld.beam)
                if any(ld.q):
                    self.forces.append((vec(ld.q[0] * ux + ld.q[1] * uy), ld.time))
                if ld.pressure:
                    P = op(P)
                    if pad:
                        P = sp.csr_matrix(
                            (
                                P.data,
                                P.indices,
                                np.concatenate([P.indptr, np.full(self.ndof - mesh.ndof, P.indptr[-1])]),
                            ),
                            shape=(self.ndof, self.ndof),
                        )
                    self.pressures.append((P, float(ld.pressure), ld.time))
                continue
            if not isinstance(ld, PointLoad):
                continue
            element, xi = mesh.node_location(ld.node)
            if any(ld.force):
                P = mesh.point_operator(element, xi, "S")
                self.forces.append((vec(P.T @ np.asarray(ld.force, float)), ld.time))
            if ld.moment:
                self.moments.append((op(mesh.point_operator(element, xi, "Sy")), float(ld.moment), ld.time))

    @property
    def applied(self) -> list[tuple[np.ndarray, TimeFunction]]:
        """The ``(vec, time)`` terms that do not depend on the configuration (see
        :func:`load_sum`): gravity, point forces and fixed distributed loads."""
        return self.gravity + self.forces

    @property
    def follower(self) -> bool:
        """Whether the load depends on the configuration (moments, pressures and torques
        on bodies do)."""
        return bool(self.moments) or bool(self.pressures) or bool(self.torques)

    def force(
        self, q: np.ndarray, t: float = 0.0, scale: float = 1.0, tangent: bool = True
    ) -> tuple[np.ndarray, sp.spmatrix | None]:
        """External force at ``q`` and its derivative ``df/dq`` (sparse, or ``None``)."""
        f = load_sum(self.applied, t, self.ndof, scale)
        K = None
        for L, moment, time in self.moments:
            d = L @ q
            # NumPy scalars: a zero director gives inf/nan (Newton fails), as in the kernels
            f0, f1, h00, h01, h11 = moment_terms(scale * time(t) * moment, d[0], d[1])
            f += L.T @ np.array([f0, f1])
            if tangent:
                part = L.T @ sp.csr_matrix(np.array([[h00, h01], [h01, h11]])) @ L
                K = part if K is None else K + part
        for P, pressure, time in self.pressures:
            p = scale * time(t) * pressure
            f += p * (P @ q)
            if tangent:
                K = p * P if K is None else K + p * P
        for (ic, is_), torque, time in self.torques:
            # tau times the gradient of the body's angle atan2(s, c): (-s, c)/|e|^2, and
            # its symmetric Hessian (a conservative torque, potential -tau theta)
            m = scale * time(t) * torque
            c, s = float(q[ic]), float(q[is_])
            r2 = c * c + s * s
            f[ic] -= m * s / r2
            f[is_] += m * c / r2
            if tangent:
                hcc, hcs = 2 * c * s / (r2 * r2), (s * s - c * c) / (r2 * r2)
                part = sp.csr_matrix(
                    (m * np.array([hcc, hcs, hcs, -hcc]), ([ic, ic, is_, is_], [ic, is_, ic, is_])),
                    shape=(self.ndof, self.ndof),
                )
                K = part if K is None else K + part
        return f, K
