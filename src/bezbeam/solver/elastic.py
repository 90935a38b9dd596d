"""Elastic force models with analytic tangents, vectorised over elements x points.

Every term is a strain energy ``W = 1/2 sum_points dV gamma^T D gamma`` where the
strain vector ``gamma`` (``m`` components) is a function of a small kinematic vector
``z = N e`` at each point (``k`` components, e.g. ``z = (r_x, r_y)``). A term
supplies ``gamma``, ``d gamma/dz`` (``(n, q, m, k)``) and ``d2 gamma/dz2``
(``(n, q, m, k, k)``); :func:`energy_terms` turns them into the element energy,
force ``dW/de`` and tangent ``d2W/de2``. Element DOF vectors ``e`` are ``(n, 6, 2)``
(see :mod:`bezbeam.solver.shapes`); forces are ``(n, 12)``, tangents ``(n, 12, 12)``.

Models
------
``structural``
    Elastic line (Gerstmayr, Matikainen, Mikkola 2008) on the axis ``y = 0``, with
    ``t2 = r_y/|r_y|`` and ``t1`` = ``t2`` turned by -90 degrees:
    axial ``Gamma1 = t1.r_x/s0' - Gamma1_0``, shear ``Gamma2 = t2.r_x/s0' - Gamma2_0``
    (``s0' = |r0_x|``: per unit reference arc length), both at ``points`` Gauss
    points (3; 2 leave a zero-energy mode).

    Axial strain (``axial_strain``):

    * ``"mean"`` (default): the energy of the element-mean axial strain
      ``g = sum dv Gamma1 / L0``, ``1/2 (1 - b) EA L0 g^2``, plus the fraction
      ``b = min(1, hourglass (EI/EA) / L0^2)`` (``hourglass`` 1000) of the pointwise
      energy. A C1 mesh shares each node's tangent ``r_x`` between two elements; a
      curved element bent inextensibly by ``phi`` wants nodal tangents of length
      ``1 + phi^2/48``, so two neighbours bent differently disagree by about
      ``phi0 (dphi_1 - dphi_2) / 24`` about a reference of bend ``phi0``, and the
      pointwise axial strain charges that misfit with ``EA`` (membrane locking: a deep
      arch with ``r_g/R = 1e-4`` at 40 elements 18 % too stiff). The tangent lengths
      change only the linear and quadratic parts of the axial strain, which the mean
      does not see. Without ``b`` they would be free (a straight beam's nodal tangent
      lengths are zero-energy modes); ``b`` gives them an axial stiffness
      ``hourglass`` times the element's bending stiffness ``EI/L0^2`` and costs the
      misfit only ``b (L0/r_g)^2 phi0^2 / 576`` of the bending energy
      (:func:`mean_axial_term`).
    * ``"gauss"``: the pointwise axial strain at the Gauss points, fully (the model
      before 2026-12-16; required by ``axial_stabilization``).

    Membrane and shear locking in curved states: a cubic element bent into a
    circular arc cannot keep a constant speed, nor its tangent exactly normal to the
    linearly interpolated director, so pure bending carries a spurious quadratic
    axial strain (``phi^2/48 P2``, ``phi`` the element's bend angle) and a linear
    shear strain (``-3 phi^3/160 P1``) that cost ``EA`` and ``kGA``: a slender
    cantilever rolled up by an end moment stays open by 0.13 L at L/h = 1000 with 16
    elements. With ``membrane_correction`` (default) these arc strains, functions of
    the nodal director angle change, are subtracted from the axial and shear
    strains at the Gauss points (an assumed-strain correction with its exact
    tangent): the roll-up closes to 3e-6 L, and no zero-energy mode appears because
    every strain stays fully integrated. ``axial_stabilization = c`` integrates the axial
    term selectively instead: ``1 - beta`` at 2 Gauss points (blind to that
    quadratic part) and ``beta = min(1, c (h/L0)^2)`` at the full points, which gives
    the one global zero-energy mode of the 2-point part (every nodal ``r_x``
    stretched alike) the stiffness ``12 c EI/L0^2``, as hourglass control does. It
    cures the locking of slender beams in bending, but under axial strains larger
    than ``beta`` the compressive geometric stiffness overcomes it (the flexible
    pendulum fails), so it is off by default.
    Bending (``curvature``):

    * ``"mean"`` (default): the element-mean curvature
      ``(dtheta - dtheta0)/L0``, ``dtheta`` the angle between the nodal directors,
      ``L0`` the element's reference arc length. It is the exact integral of the
      pointwise ``(r_y x r_yx)/|r_y|^2`` over the element, so only the non-uniform
      part that the linear director interpolation adds (its length dips to
      ``cos(dtheta/2)`` mid-element) is projected away.
    * ``"gauss"``: the pointwise curvature at ``bending_points`` Gauss points.

    The cross-section penalty ``1/2 k (1/2 (|r_y|^2 - |r0_y|^2))^2`` acts at the two
    nodes only (trapezoidal weights ``L0/2``), where ``r_y`` is a nodal vector: at
    interior points the interpolated director shortens as it turns and the penalty
    locks bending. ``k = penalty * EA * max(1, (rhoI / rhoA) / (EI / EA))``: the director
    length is a coordinate with the inertia ``rhoI`` and its mode has
    ``omega^2 ~ 1.5 k / rhoI``; the factor (1 for a rectangle of one material) keeps that
    spurious mode as high as in the rectangle with the same ``EA``, ``EI`` and ``rhoA``
    when a section's rotary inertia is larger (with ``k = EA`` the flying spaghetti's
    director breathes at 6 Hz and its path is off by 0.05 m after 10 s). ``EA``, ``kGA``,
    ``EI``, ``rhoA``, ``rhoI`` come from the :class:`~bezbeam.solver.section.Section`.
    Material damping (``retardation = tau``): Kelvin-Voigt on the strain rates, the
    axial, shear and bending stresses ``D (gamma + tau gamma')`` with
    ``gamma' = (d gamma/d e) e'``; rigid motions have ``gamma' = 0``.
``continuum``
    Plane-stress St. Venant-Kirchhoff with ``F = J J0^-1`` and Green-Lagrange strain,
    Gauss ``nx x ny`` points, ``dV0 = width det J0 dx dy``. With ``poisson_split``
    (default) the nu-free part ``diag(E, E, G)`` is integrated fully and the Poisson
    part at the axis (Nachbagauer, Gruber, Gerstmayr 2012).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..isogeo.vec import cross2, dot2, perp
from ..vocabulary import AXIAL_HOURGLASS, AXIAL_STRAIN, AXIAL_STRAINS, CURVATURES, MODELS
from .mesh import BeamMesh
from .quadrature import gauss, gauss_2d
from .section import Section

# A strain with its gradient and (optional) Hessian w.r.t. the kinematic vector z.
Strain = tuple[np.ndarray, np.ndarray, "np.ndarray | None"]

# a x d = a^T B d (B turns d by -90 degrees); a . d = a^T I d.
_B_CROSS = np.array([[0.0, 1.0], [-1.0, 0.0]])
_ROT90 = np.array([[0.0, -1.0], [1.0, 0.0]])
_I2 = np.eye(2)


@dataclass(frozen=True)
class ElementForces:
    """Energy, forces ``(n, 12)`` and tangents ``(n, 12, 12)`` of every element."""

    energy: float
    force: np.ndarray
    tangent: np.ndarray | None


@dataclass(frozen=True)
class Damping:
    """Kelvin-Voigt damping of a force evaluation: element velocities ``velocity``
    ``(n, 12)``, retardation ``tau`` (s) and ``scale = d e'/d e`` (the integrator's
    ``gamma/(beta h)``; 0 outside an implicit step)."""

    velocity: np.ndarray
    tau: float
    scale: float = 0.0


def interpolation(*rows: np.ndarray) -> np.ndarray:
    """``N`` with ``z = N e``: each scalar shape array ``(n, q, 6)`` gives 2 rows of ``z``."""
    blocks = [np.einsum("eqi,cd->eqcid", r, _I2).reshape(*r.shape[:2], 2, 12) for r in rows]
    return np.concatenate(blocks, axis=2)


def energy_terms(
    N: np.ndarray,
    gamma: np.ndarray,
    grad: np.ndarray,
    hess: np.ndarray | None,
    D: np.ndarray,
    dv: np.ndarray,
    tangent: bool = True,
    rate: Damping | None = None,
) -> ElementForces:
    """Energy, force and tangent of ``1/2 sum dV gamma^T D gamma`` with ``z = N e``.

    Shapes: ``N (n, q, k, 12)``, ``gamma (n, q, m)``, ``grad (n, q, m, k)``,
    ``hess (n, q, m, k, k)``, ``D (m, m)`` or per element ``(n, 1, m, m)``, ``dv (n, q)``.

    With ``rate`` (:class:`Damping`) the stress is Kelvin-Voigt's ``D (gamma + tau
    gamma')``, ``gamma' = grad N e'``: the force gains the damping force, the geometric
    part of the tangent uses the whole stress, and the material part ``grad^T D grad`` is
    scaled by ``1 + tau rate_scale`` (``rate_scale = d e'/d e`` of the integrator: the
    damping matrix ``tau N^T grad^T D grad N``; the derivative of ``gamma'`` through
    ``grad`` is left out). The energy stays the strain energy.
    """
    D = np.broadcast_to(D, gamma.shape[:2] + D.shape[-2:])
    stress = (gamma[..., None, :] @ D)[..., 0, :]
    energy = 0.5 * float(np.sum(dv * np.sum(gamma * stress, axis=-1)))
    material = 1.0
    if rate is not None:
        zd = _apply(N, rate.velocity)  # (n, q, k)
        gamma_rate = (grad @ zd[..., None])[..., 0]
        stress = ((gamma + rate.tau * gamma_rate)[..., None, :] @ D)[..., 0, :]
        material = 1.0 + rate.tau * rate.scale
    dw_dz = (stress[..., None, :] @ grad)[..., 0, :] * dv[..., None]  # (n, q, k)
    n, q, k = dw_dz.shape
    force = (dw_dz.reshape(n, 1, q * k) @ N.reshape(n, q * k, 12))[:, 0]
    if not tangent:
        return ElementForces(energy, force, None)
    assert hess is not None, "the tangent needs the strain Hessian"
    gt = np.swapaxes(grad, -1, -2)
    m = stress.shape[-1]
    geometric = (stress[..., None, :] @ hess.reshape(n, q, m, k * k))[..., 0, :].reshape(n, q, k, k)
    kz = material * (gt @ D @ grad) + geometric
    kn = (kz * dv[..., None, None]) @ N  # (n, q, k, 12)
    stiffness = np.swapaxes(N.reshape(n, q * k, 12), 1, 2) @ kn.reshape(n, q * k, 12)
    return ElementForces(energy, force, stiffness)


def _apply(N: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """``z = N e`` for every element and point: ``(n, q, k, 12) x (n, 12) -> (n, q, k)``."""
    return (N @ flat[:, None, :, None])[..., 0]


def _add(a: ElementForces, b: ElementForces) -> ElementForces:
    t = None if a.tangent is None or b.tangent is None else a.tangent + b.tangent
    return ElementForces(a.energy + b.energy, a.force + b.force, t)


def _bilinear_over_norm(
    a: np.ndarray, d: np.ndarray, B: np.ndarray, scale: np.ndarray, hessian: bool = True
) -> Strain:
    """``f = a^T B d / (|d| scale)``, its gradient and Hessian w.r.t. ``z = (a, d)``."""
    Bd = d @ B.T
    Bta = a @ B
    u = dot2(a, Bd)
    rho2 = dot2(d, d)
    rho = np.sqrt(rho2)
    inv = 1.0 / (rho * scale)
    f = u * inv
    ga = Bd * inv[..., None]
    gd = (Bta - (u / rho2)[..., None] * d) * inv[..., None]
    grad = np.concatenate([ga, gd], axis=-1)
    if not hessian:
        return f, grad, None
    i3 = inv / rho2
    dd = d[..., :, None] * d[..., None, :]
    h_ad = B * inv[..., None, None] - Bd[..., :, None] * d[..., None, :] * i3[..., None, None]
    h_dd = (
        -(Bta[..., :, None] * d[..., None, :] + d[..., :, None] * Bta[..., None, :]) * i3[..., None, None]
        - (u * i3)[..., None, None] * _I2
        + (3.0 * u * i3 / rho2)[..., None, None] * dd
    )
    hess = np.zeros(f.shape + (4, 4))
    hess[..., :2, 2:] = h_ad
    hess[..., 2:, :2] = np.swapaxes(h_ad, -1, -2)
    hess[..., 2:, 2:] = h_dd
    return f, grad, hess


def mean_axial_term(
    N: np.ndarray,
    gamma: np.ndarray,
    grad: np.ndarray,
    hess: np.ndarray | None,
    dv: np.ndarray,
    weight: np.ndarray,
    tangent: bool = True,
    rate: Damping | None = None,
) -> ElementForces:
    """``1/2 w_e L0 g^2`` of the element-mean axial strain ``g = sum dv Gamma1 / L0``
    (``L0 = sum dv``), from the line strains at the Gauss points: ``N``, ``gamma``,
    ``grad``, ``hess`` as in :func:`energy_terms` (axial strain first), ``weight (n,)``.
    With ``rate`` the mean axial force is Kelvin-Voigt's ``w (g + tau g')`` with
    ``g' = b . e' / L0``, treated as in :func:`energy_terms`.

    The mean cannot see the linear and quadratic parts of the axial strain that the
    nodal tangent lengths carry, so a curved element bends without the membrane
    stiffness that a tangent length shared by two elements of different bend would
    impose (membrane locking; module docstring)."""
    L0 = np.sum(dv, axis=1)
    mean = np.sum(dv * gamma[..., 0], axis=1) / L0
    B = (grad[..., 0:1, :] @ N)[..., 0, :]  # (n, q, 12): d Gamma1 / de at the points
    b = np.einsum("eq,eqj->ej", dv, B)
    energy = 0.5 * float(np.sum(weight * mean * mean * L0))
    s, material = weight * mean, 1.0  # the mean axial force
    if rate is not None:
        s = weight * (mean + rate.tau * np.einsum("ej,ej->e", b, rate.velocity) / L0)
        material = 1.0 + rate.tau * rate.scale
    force = s[:, None] * b
    if not tangent:
        return ElementForces(energy, force, None)
    assert hess is not None, "the tangent needs the strain Hessian"
    # sum_q dv N^T H N as two matrix products (one 4-operand einsum was ~85 % of a solve)
    n, q, k = N.shape[:3]
    hn = (hess[..., 0, :, :] * dv[..., None, None]) @ N  # (n, q, k, 12)
    geometric = np.swapaxes(N.reshape(n, q * k, 12), 1, 2) @ hn.reshape(n, q * k, 12)
    stiffness = (material * weight / L0)[:, None, None] * b[:, :, None] * b[:, None, :]
    stiffness = stiffness + s[:, None, None] * geometric
    return ElementForces(energy, force, stiffness)


def _angle_gradient(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gradient and Hessian of the angle of ``d``: ``perp(d)/|d|^2`` and its derivative."""
    rho2 = dot2(d, d)
    g = perp(d) / rho2[..., None]
    h = _ROT90 / rho2[..., None, None] - 2.0 * g[..., :, None] * d[..., None, :] / rho2[..., None, None]
    return g, h


def director_angle_change(d_a: np.ndarray, d_b: np.ndarray) -> np.ndarray:
    """Signed angle from director ``d_a`` to ``d_b`` (in ``(-pi, pi]``)."""
    return np.arctan2(cross2(d_a, d_b), dot2(d_a, d_b))


def penalty_scale(section: Section) -> float:
    """``max(1, (rhoI / rhoA) / (EI / EA))``: the cross-section penalty in units of ``EA``
    for a section whose rotary inertia exceeds that of its rectangle (module docstring)."""
    return max(1.0, (section.rhoI * section.EA) / (section.rhoA * section.EI))


class StructuralModel:
    """Elastic-line shear beam (see module docstring)."""

    def __init__(
        self,
        mesh: BeamMesh,
        section: Section,
        points: int = 3,
        curvature: str = "mean",
        bending_points: int = 2,
        penalty: float = 1.0,
        axial_stabilization: float | None = None,
        membrane_correction: bool = True,
        retardation: float = 0.0,
        axial_strain: str = AXIAL_STRAIN,
        hourglass: float = AXIAL_HOURGLASS,
    ) -> None:
        if curvature not in CURVATURES:
            raise ValueError(f"unknown curvature {curvature!r}; use one of {CURVATURES}")
        if axial_strain not in AXIAL_STRAINS:
            raise ValueError(f"unknown axial_strain {axial_strain!r}; use one of {AXIAL_STRAINS}")
        if axial_stabilization is not None and axial_strain != "gauss":
            raise ValueError(
                'axial_stabilization integrates the pointwise axial strain: use axial_strain = "gauss"'
            )
        if not (np.isfinite(hourglass) and hourglass > 0):
            raise ValueError(f"hourglass must be positive and finite, got {hourglass!r}")
        if not retardation >= 0.0:
            raise ValueError(f"retardation must not be negative, got {retardation}")
        self.mesh, self.curvature, self.axial_strain = mesh, curvature, axial_strain
        self.retardation = float(retardation)
        self._station_cache: dict[bytes, tuple[Any, np.ndarray, dict]] = {}  # see _stations
        self.membrane_correction = membrane_correction
        self.D_line = np.diag([section.EA, section.kGA])
        self.EI = section.EI
        self.k_penalty = penalty * section.EA * penalty_scale(section)
        l, e0 = mesh.lengths, mesh.e0
        # Shear and a fraction beta of the axial stiffness at `points` Gauss points; the
        # rest of the axial stiffness at 2 points (see the module docstring).
        ea, kga = self.D_line[0, 0], self.D_line[1, 1]
        self.line_sets = [self._line_set(points, np.diag([ea, kga]))]
        self.length0 = np.sum(self.line_sets[0]["dv"], axis=1)  # reference arc length of each element
        if axial_stabilization is not None:
            beta = np.minimum(1.0, axial_stabilization * (section.height / self.length0) ** 2)
            self.axial_beta = beta
            full = np.zeros((len(beta), 1, 2, 2))
            full[:, 0, 0, 0], full[:, 0, 1, 1] = beta * ea, kga
            reduced = np.zeros_like(full)
            reduced[:, 0, 0, 0] = (1.0 - beta) * ea
            self.line_sets[0]["D"] = full
            self.line_sets.append(self._line_set(2, reduced))
        # Element-mean axial strain: the fraction `axial_local` of the pointwise axial
        # energy stays (hourglass control), the rest is that of the element mean.
        self.axial_local = np.ones(len(self.length0))
        if axial_strain == "mean":
            self.axial_local = np.minimum(1.0, hourglass * (section.EI / ea) / self.length0**2)
            local = np.zeros((len(self.length0), 1, 2, 2))
            local[:, 0, 0, 0], local[:, 0, 1, 1] = self.axial_local * ea, kga
            self.line_sets[0]["D"] = local
        # Nodal directors (bending "mean", penalty).
        ends = mesh.shapes(np.array([0.0, 1.0]), np.zeros(2))
        self.N_nodes = interpolation(ends.Sy[:, :1], ends.Sy[:, 1:])  # z = (dA, dB), (n, 1, 4, 12)
        dn = np.einsum("eqi,eic->eqc", ends.Sy, e0)
        self.theta0 = director_angle_change(dn[:, 0], dn[:, 1])
        self.arc_p0 = self.arc_strains(self.theta0)[0]
        self.dir2_0 = dot2(dn, dn)  # (n, 2)
        if curvature == "gauss":
            xb, wb = gauss(bending_points)
            sb = mesh.shapes(xb, 0.0 * xb)
            self.N_bend = interpolation(sb.Sy, sb.Sxy)
            self.ds_bend = np.linalg.norm(np.einsum("eqi,eic->eqc", sb.Sx, e0), axis=-1)
            self.dv_bend = wb[None, :] * l[:, None] * self.ds_bend
            z0 = np.einsum("eqkj,ej->eqk", self.N_bend, e0.reshape(-1, 12))
            self.kappa0 = self._gauss_curvature(z0[..., :2], z0[..., 2:])[0]

    def _line_set(self, points: int, D: np.ndarray) -> dict:
        """Gauss points on the axis with their interpolation, weights and reference strains."""
        xg, wg = gauss(points)
        s = self.mesh.shapes(xg, 0.0 * xg)
        r0x = np.einsum("eqi,eic->eqc", s.Sx, self.mesh.e0)
        d0 = np.einsum("eqi,eic->eqc", s.Sy, self.mesh.e0)
        ds = np.linalg.norm(r0x, axis=-1)
        out = {
            "x": xg,
            "N": interpolation(s.Sx, s.Sy),
            "ds": ds,
            "dv": wg[None, :] * self.mesh.lengths[:, None] * ds,
            "D": D,
            "gamma0": 0.0,
            "P2": 1.0 - 6.0 * xg + 6.0 * xg * xg,
            "P1": 2.0 * xg - 1.0,
        }
        out["gamma0"] = self._line_strain(r0x, d0, out)[0]
        return out

    @staticmethod
    def _line_strain(a: np.ndarray, d: np.ndarray, where: dict, hessian: bool = True) -> Strain:
        f1, g1, h1 = _bilinear_over_norm(a, d, _B_CROSS, where["ds"], hessian)
        f2, g2, h2 = _bilinear_over_norm(a, d, _I2, where["ds"], hessian)
        gamma = np.stack([f1, f2], axis=-1) - where["gamma0"]
        hess = np.stack([h1, h2], axis=-3) if h1 is not None and h2 is not None else None
        return gamma, np.stack([g1, g2], axis=-2), hess

    def _gauss_curvature(self, d: np.ndarray, dx: np.ndarray) -> Strain:
        """``kappa = (d x d_x) / (|d|^2 s0')`` with gradient and Hessian w.r.t. ``(d, d_x)``."""
        Bdx = dx @ _B_CROSS.T
        Btd = d @ _B_CROSS
        u = dot2(d, Bdx)
        rho2 = dot2(d, d)
        inv = 1.0 / (rho2 * self.ds_bend)
        f = u * inv
        gd = (Bdx - (2 * u / rho2)[..., None] * d) * inv[..., None]
        gx = Btd * inv[..., None]
        i4 = inv / rho2
        dd = d[..., :, None] * d[..., None, :]
        h_dd = (
            -2
            * (Bdx[..., :, None] * d[..., None, :] + d[..., :, None] * Bdx[..., None, :])
            * i4[..., None, None]
            - (2 * u * i4)[..., None, None] * _I2
            + (8 * u * i4 / rho2)[..., None, None] * dd
        )
        h_dx = _B_CROSS * inv[..., None, None] - 2 * d[..., :, None] * Btd[..., None, :] * i4[..., None, None]
        hess = np.zeros(f.shape + (4, 4))
        hess[..., :2, :2] = h_dd
        hess[..., :2, 2:] = h_dx
        hess[..., 2:, :2] = np.swapaxes(h_dx, -1, -2)
        return f, np.concatenate([gd, gx], axis=-1), hess

    @staticmethod
    def arc_strains(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Spurious strains of a cubic element bent into a circular arc of angle ``phi``.

        Returns ``(c, c', c'')``, each ``(2, ...)``: the shifted-Legendre ``P2``
        coefficient of the axial strain and the ``P1`` coefficient of the shear strain
        of the Hermite cubic through the arc's end points, with end tangents along the
        arc and of the length that makes the mean axial strain zero, and the director
        interpolated linearly between the nodal normals (the pure-bending state the
        element should reach without strain). Series fitted to dense Gauss sums
        (tests/test_solver_arc_strain.py): ``phi^2/48 + phi^4/1300`` and
        ``-(3 phi^3/160 + phi^5/4320)``, within 0.2 % for ``|phi| <= 0.8``.
        """
        p = np.stack([phi**2 / 48.0 + phi**4 / 1300.0, -(3.0 * phi**3 / 160.0 + phi**5 / 4320.0)])
        dp = np.stack([phi / 24.0 + phi**3 / 325.0, -(9.0 * phi**2 / 160.0 + phi**4 / 864.0)])
        ddp = np.stack([1.0 / 24.0 + 3.0 * phi**2 / 325.0 + 0 * phi, -(9.0 * phi / 80.0 + phi**3 / 216.0)])
        return p, dp, ddp

    def _correct_membrane(
        self,
        ls: dict,
        N: np.ndarray,
        gamma: np.ndarray,
        grad: np.ndarray,
        hess: np.ndarray | None,
        d_a: np.ndarray,
        d_b: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """Subtract the strains a circular arc must carry (see :meth:`arc_strains`)."""
        n, q = gamma.shape[:2]
        phi = director_angle_change(d_a, d_b)
        p, dp, ddp = self.arc_strains(phi)
        p0 = self.arc_p0
        ga, ha = _angle_gradient(d_a)
        gb, hb = _angle_gradient(d_b)
        gphi = np.concatenate([-ga, gb], axis=-1)  # (n, 4)
        hphi = np.zeros((n, 4, 4))
        hphi[:, :2, :2], hphi[:, 2:, 2:] = -ha, hb
        shape = np.stack([ls["P2"], ls["P1"]])  # (2, q): axial P2, shear P1
        gamma = gamma - np.einsum("me,mq->eqm", p - p0, shape)
        grad8 = np.zeros((n, q, 2, 8))
        grad8[..., :4] = grad
        grad8[..., 4:] = -np.einsum("me,mq,ek->eqmk", dp, shape, gphi)
        if "N8" not in ls:  # constant: line interpolation followed by the nodal directors
            ls["N8"] = np.concatenate([N, np.broadcast_to(self.N_nodes, (n, q, 4, 12))], axis=2)
        N8 = ls["N8"]
        if hess is None:
            return N8, gamma, grad8, None
        hess8 = np.zeros((n, q, 2, 8, 8))
        hess8[..., :4, :4] = hess
        h_nodes = np.einsum("me,ek,el->mekl", ddp, gphi, gphi) + np.einsum("me,ekl->mekl", dp, hphi)
        hess8[..., 4:, 4:] = -np.einsum("mekl,mq->eqmkl", h_nodes, shape)
        return N8, gamma, grad8, hess8

    def strains_at(self, e: np.ndarray, xi: np.ndarray) -> dict[str, np.ndarray]:
        """Axial strain, shear strain and curvature at axis points ``xi``, each ``(n, len(xi))``.

        The curvature and the axial strain are the ones the model uses: the element
        means for ``"mean"`` (the axial mean over the Gauss points, without the arc-strain
        correction), the pointwise values for ``"gauss"`` (all minus the reference).
        """
        xi = np.asarray(xi, dtype=float)
        s, d0, where = self._stations(xi)
        a = np.einsum("eqi,eic->eqc", s.Sx, e)
        d = np.einsum("eqi,eic->eqc", s.Sy, e)
        gamma = self._line_strain(a, d, where, False)[0]  # the values only: no Hessian
        if self.axial_strain == "mean":
            ls = self.line_sets[0]
            z = _apply(ls["N"], e.reshape(-1, 12))
            axial = self._line_strain(z[..., :2], z[..., 2:], ls, False)[0][..., 0]
            mean = np.sum(ls["dv"] * axial, axis=1) / self.length0
            gamma = gamma.copy()
            gamma[..., 0] = mean[:, None]
        if self.curvature == "mean":
            ends = self._stations(np.array([0.0, 1.0]))[0]
            dn = np.einsum("eqi,eic->eqc", ends.Sy, e)
            kappa = (director_angle_change(dn[:, 0], dn[:, 1]) - self.theta0) / self.length0
            kappa = np.repeat(kappa[:, None], len(xi), axis=1)
        else:
            dx = np.einsum("eqi,eic->eqc", s.Sxy, e)
            dx0 = np.einsum("eqi,eic->eqc", s.Sxy, self.mesh.e0)
            rho2, rho2_0 = dot2(d, d), dot2(d0, d0)
            kappa = (cross2(d, dx) / rho2 - cross2(d0, dx0) / rho2_0) / where["ds"]
        return {"axial_strain": gamma[..., 0], "shear_strain": gamma[..., 1], "curvature": kappa}

    def _stations(self, xi: np.ndarray) -> tuple[Any, np.ndarray, dict]:
        """Shapes, reference directors, ``ds``, ``gamma0`` at axis points ``xi``, once per ``xi``."""
        cached = self._station_cache.get(key := xi.tobytes())
        if cached is None:
            s = self.mesh.shapes(xi, 0.0 * xi)
            r0x, d0 = (np.einsum("eqi,eic->eqc", S, self.mesh.e0) for S in (s.Sx, s.Sy))
            where = {"ds": np.linalg.norm(r0x, axis=-1), "gamma0": 0.0}
            where["gamma0"] = self._line_strain(r0x, d0, where, False)[0]
            if len(self._station_cache) >= 4:  # a caller's other stations: bounded
                self._station_cache.clear()
            cached = self._station_cache[key] = (s, d0, where)
        return cached

    def element_forces(
        self, e: np.ndarray, tangent: bool = True, velocity: np.ndarray | None = None, rate_scale: float = 0.0
    ) -> ElementForces:
        """Energy, forces and tangents of all elements at element DOFs ``e`` ``(n, 6, 2)``.

        With element ``velocity`` (same shape) and a ``retardation``, the axial, shear and
        bending stresses are Kelvin-Voigt's ``D (gamma + tau gamma')`` (the cross-section
        penalty is not damped) and the material tangent is scaled by
        ``1 + tau rate_scale`` (:func:`energy_terms`). A rigid motion has ``gamma' = 0``
        exactly (the strains are invariant under rotation), so it is not damped.
        """
        flat = e.reshape(-1, 12)
        rate = None
        if velocity is not None and self.retardation > 0.0:
            rate = Damping(np.asarray(velocity).reshape(-1, 12), self.retardation, rate_scale)
        out = None
        zn = _apply(self.N_nodes, flat)[:, 0]  # (n, 4): dA, dB
        d_a, d_b = zn[:, :2], zn[:, 2:]
        for i, ls in enumerate(self.line_sets):
            z = _apply(ls["N"], flat)
            gamma, grad, hess = self._line_strain(z[..., :2], z[..., 2:], ls, tangent)
            N = ls["N"]
            if i == 0 and self.membrane_correction:
                N, gamma, grad, hess = self._correct_membrane(ls, N, gamma, grad, hess, d_a, d_b)
            part = energy_terms(N, gamma, grad, hess, ls["D"], ls["dv"], tangent, rate)
            if i == 0 and self.axial_strain == "mean":
                weight = (1.0 - self.axial_local) * self.D_line[0, 0]
                part = _add(part, mean_axial_term(N, gamma, grad, hess, ls["dv"], weight, tangent, rate))
            out = part if out is None else _add(out, part)
        assert out is not None
        if self.curvature == "mean":
            ga, ha = _angle_gradient(d_a)
            gb, hb = _angle_gradient(d_b)
            kappa = (director_angle_change(d_a, d_b) - self.theta0) / self.length0
            grad_k = np.concatenate([-ga, gb], axis=-1) / self.length0[:, None]
            hess_k = np.zeros((len(kappa), 4, 4))
            hess_k[:, :2, :2] = -ha / self.length0[:, None, None]
            hess_k[:, 2:, 2:] = hb / self.length0[:, None, None]
            bend = energy_terms(
                self.N_nodes,
                kappa[:, None, None],
                grad_k[:, None, None],
                hess_k[:, None, None],
                np.array([[self.EI]]),
                self.length0[:, None],
                tangent,
                rate,
            )
        else:
            zb = np.einsum("eqkj,ej->eqk", self.N_bend, flat)
            kappa, gk, hk = self._gauss_curvature(zb[..., :2], zb[..., 2:])
            assert hk is not None
            bend = energy_terms(
                self.N_bend,
                (kappa - self.kappa0)[..., None],
                gk[..., None, :],
                hk[..., None, :, :],
                np.array([[self.EI]]),
                self.dv_bend,
                tangent,
                rate,
            )
        out = _add(out, bend)
        # Cross-section penalty at both nodes of every element: z = (dA, dB).
        eps = 0.5 * (np.stack([dot2(d_a, d_a), dot2(d_b, d_b)], axis=-1) - self.dir2_0)  # (n, 2)
        grad_p = np.zeros((len(eps), 2, 4))
        grad_p[:, 0, :2], grad_p[:, 1, 2:] = d_a, d_b
        hess_p = np.zeros((len(eps), 2, 4, 4))
        hess_p[:, 0, :2, :2] = _I2
        hess_p[:, 1, 2:, 2:] = _I2
        half = 0.5 * self.length0[:, None, None]
        pen = energy_terms(
            self.N_nodes,
            eps[:, None],
            grad_p[:, None],
            hess_p[:, None],
            self.k_penalty * np.eye(2),
            half[..., 0],
            tangent,
        )
        return _add(out, pen)


class ContinuumModel:
    """Plane-stress St. Venant-Kirchhoff continuum element (see module docstring)."""

    def __init__(
        self,
        mesh: BeamMesh,
        section: Section,
        nx: int = 4,
        ny: int = 2,
        poisson_split: bool = True,
        retardation: float = 0.0,
    ) -> None:
        if retardation:
            raise ValueError("retardation (Kelvin-Voigt damping) needs the structural model")
        material, width = section.material, section.width
        if material is None or width is None:
            raise ValueError(
                "the continuum model needs E and nu and the section's width: build the section "
                "with Section.rectangle or Section.area_inertia (resultants describe the structural model only)"
            )
        self.mesh = mesh
        E, nu = material.E, material.nu
        plane = E / (1 - nu * nu) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
        self.plane = plane
        terms = []
        if poisson_split:
            free = np.diag([E, E, material.G])
            terms.append((free, gauss_2d(nx, ny, section.height)))
            xg, wg = gauss(nx)
            terms.append((plane - free, (xg, 0.0 * xg, wg * section.height)))
        else:
            terms.append((plane, gauss_2d(nx, ny, section.height)))
        self.terms = []
        for D, (xi, y, w) in terms:
            s = mesh.shapes(xi, y)
            r0x = np.einsum("eqi,eic->eqc", s.Sx, mesh.e0)
            r0y = np.einsum("eqi,eic->eqc", s.Sy, mesh.e0)
            J0 = np.stack([r0x, r0y], axis=-1)  # columns r0_x, r0_y
            det = np.linalg.det(J0)
            if np.any(det <= 0):
                raise ValueError("reference Jacobian is not positive: section too thick for the curvature")
            G = np.linalg.inv(J0)
            dv = width * det * w[None, :] * mesh.lengths[:, None]
            self.terms.append((D, interpolation(s.Sx, s.Sy), G, dv))

    @staticmethod
    def _strain(z: np.ndarray, G: np.ndarray) -> Strain:
        """Green-Lagrange ``(E11, E22, 2 E12)`` and derivatives w.r.t. ``z = (r_x, r_y)``."""
        J = np.stack([z[..., :2], z[..., 2:]], axis=-1)  # (n, q, 2 comps, 2 cols)
        F = J @ G
        C = np.swapaxes(F, -1, -2) @ F
        gamma = np.stack([0.5 * (C[..., 0, 0] - 1), 0.5 * (C[..., 1, 1] - 1), C[..., 0, 1]], axis=-1)
        # d E_kl / d J_:c = 1/2 (G_ck F_:l + G_cl F_:k): z index 2c + comp.
        F1, F2 = F[..., :, 0], F[..., :, 1]
        G1, G2 = G[..., :, 0], G[..., :, 1]  # (n, q, c)

        def g(Ga: np.ndarray, Fa: np.ndarray) -> np.ndarray:
            return (Ga[..., :, None] * Fa[..., None, :]).reshape(*Ga.shape[:-1], 4)

        grad = np.stack([g(G1, F1), g(G2, F2), g(G1, F2) + g(G2, F1)], axis=-2)

        def h(Ga: np.ndarray, Gb: np.ndarray) -> np.ndarray:
            outer = Ga[..., :, None] * Gb[..., None, :]
            return np.einsum("eqcd,ij->eqcidj", outer, _I2).reshape(*Ga.shape[:-1], 4, 4)

        hess = np.stack([h(G1, G1), h(G2, G2), h(G1, G2) + h(G2, G1)], axis=-3)
        return gamma, grad, hess

    def strains_at(self, e: np.ndarray, xi: np.ndarray, y: np.ndarray) -> dict[str, np.ndarray]:
        """Green-Lagrange ``E11, E22, E12`` and the von Mises value of the plane-stress
        second Piola-Kirchhoff stress at points ``(xi, y)``, each ``(n, len(xi))``."""
        s = self.mesh.shapes(xi, y)
        J0 = np.stack(
            [np.einsum("eqi,eic->eqc", s.Sx, self.mesh.e0), np.einsum("eqi,eic->eqc", s.Sy, self.mesh.e0)],
            axis=-1,
        )
        z = np.concatenate([np.einsum("eqi,eic->eqc", s.Sx, e), np.einsum("eqi,eic->eqc", s.Sy, e)], axis=-1)
        gamma = self._strain(z, np.linalg.inv(J0))[0]
        S = gamma @ self.plane.T
        mises = np.sqrt(S[..., 0] ** 2 - S[..., 0] * S[..., 1] + S[..., 1] ** 2 + 3 * S[..., 2] ** 2)
        return {"E11": gamma[..., 0], "E22": gamma[..., 1], "E12": 0.5 * gamma[..., 2], "von_mises": mises}

    def element_forces(
        self, e: np.ndarray, tangent: bool = True, velocity: np.ndarray | None = None, rate_scale: float = 0.0
    ) -> ElementForces:
        """Energy, forces and tangents of all elements at element DOFs ``e`` ``(n, 6, 2)``
        (undamped: ``velocity`` and ``rate_scale`` are ignored)."""
        flat = e.reshape(-1, 12)
        out = None
        for D, N, G, dv in self.terms:
            z = _apply(N, flat)
            gamma, grad, hess = self._strain(z, G)
            part = energy_terms(N, gamma, grad, hess, D, dv, tangent)
            out = part if out is None else _add(out, part)
        assert out is not None
        return out


def elastic_model(
    name: str, mesh: BeamMesh, section: Section, **options: object
) -> StructuralModel | ContinuumModel:
    """The elastic force model ``name`` (``"structural"`` or ``"continuum"``)."""
    if name == "structural":
        return StructuralModel(mesh, section, **options)  # type: ignore[arg-type]
    if name == "continuum":
        return ContinuumModel(mesh, section, **options)  # type: ignore[arg-type]
    raise ValueError(f"unknown elastic model {name!r}; use one of {MODELS}")
