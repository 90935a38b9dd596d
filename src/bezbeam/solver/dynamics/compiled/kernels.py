"""numba kernels of the compiled engine (:mod:`bezbeam.solver.dynamics.compiled`).

Importing this module imports numba, with ``NUMBA_CACHE_DIR`` set first to
:func:`bezbeam.solver.dynamics.compiled.cache_dir` unless the user chose one; where the
ahead-of-time extensions of these sources are installed (:mod:`.aot`), it imports no
numba and the kernels called from Python run those extensions. The
formulas are those of :class:`bezbeam.solver.elastic.StructuralModel` (default
options: mean curvature, nodal penalty, optional arc-strain correction), written
point by point; the tests hold the two implementations equal to round-off.

Element DOFs are six 2D vectors ``V_j`` per element (the element's node vectors: ANCF
``r, r_x, r_y`` of both nodes, or the Bézier position, handle and director); the
shape-function values passed in are already composed with the element's gather, so
``r_x = sum_j Sx_j V_j``. Element forces and tangents are ``(n, 12)`` and
``(n, 12, 12)`` with DOF ``2 j + c``.

Banded matrices are symmetric, stored by columns of their lower triangle:
``band[j, k] = A[j + k, j]`` for ``k = 0..b``.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys
import types
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp

from ... import loads
from .. import alpha as ga
from ..alpha import AlphaParameters, Newton, StepState
from . import aot, cache_dir

# With ahead-of-time extensions of these very sources (:mod:`.aot`), the kernels are
# Deferred: a call runs the extension, and numba is imported only if a call's types are
# not among those exported (then the whole module is compiled by the JIT, as without).
_EXPORTED = aot.load()
if _EXPORTED is not None:
    njit = aot.deferred_njit
else:
    if "numba" not in sys.modules:  # numba reads its cache directory when it is imported
        os.environ.setdefault("NUMBA_CACHE_DIR", str(cache_dir()))
    from numba import njit

# -- the arrays the kernels take, as named tuples -----------------------------------------
# Inside compiled code a named tuple is a struct read by field name, at no cost. From
# Python, numba's dispatcher types a plain tuple in C but a named one in Python (about
# 0.3 µs an array, each call), so the kernel called from Python, ga_run, receives them
# as plain() tuples and names them again. (They are defined here, not in a module of
# their own, because numba's cache would not see a change of their fields there.)


class Csr(NamedTuple):
    """A CSR matrix as its three arrays (``int64`` ``indptr``, ``indices``)."""

    indptr: np.ndarray
    indices: np.ndarray
    data: np.ndarray


class ModelArrays(NamedTuple):
    """The structural model of :func:`.kernels.structural_forces`, per element and point."""

    Sx: np.ndarray
    """``(n, q, 6)`` axial-derivative shapes at the axis Gauss points, composed with the gather."""
    Sy: np.ndarray
    """``(n, q, 6)`` director shapes at the points."""
    Sn: np.ndarray
    """``(n, 2, 6)`` director shapes at both nodes."""
    ds: np.ndarray
    """``(n, q)`` reference arc length per unit of the element coordinate."""
    dv: np.ndarray
    """``(n, q)`` integration weights."""
    gamma0: np.ndarray
    """``(n, q, 2)`` reference line strains."""
    legendre: np.ndarray
    """``(2, q)``: P2 and P1 at the points."""
    elem: np.ndarray
    """``(n, 7)``: theta0, L0, ``|d0_A|^2``, ``|d0_B|^2``, arc P2 and P1 coefficients at the
    reference, and the fraction of the pointwise axial energy (the rest is that of the
    element-mean axial strain; 1 for ``axial_strain = "gauss"``)."""
    stiff: np.ndarray
    """EA, kGA, EI, k (penalty), tau (the Kelvin-Voigt retardation; 0: undamped)."""
    correct: bool
    """Whether the arc-strain correction is on."""


class ElementMap(NamedTuple):
    """Element DOF ``r = 2 (6 e + j) + c`` of element vector ``j``, component ``c``: ``fixed[r]``
    (supported), ``u[simple[r]]`` (a free coordinate itself: ``simple[r] >= 0``), or, where
    ``simple[r] == -2`` (a coordinate that a joint or constraint eliminated),
    ``fixed[r] + sum_p w[p] u[idx[p]]`` over ``p`` in ``ptr[r]:ptr[r + 1]`` (the rows of
    ``Z``, CSR). ``simple[r] == -1`` is fixed. Free coordinates in the banded numbering.
    ``fixed_rate[r]`` is the rate of ``fixed[r]`` (nonzero where a support is driven)."""

    simple: np.ndarray
    fixed: np.ndarray
    ptr: np.ndarray
    idx: np.ndarray
    w: np.ndarray
    fixed_rate: np.ndarray


class Moments(NamedTuple):
    """The point moments' directors on the free coordinates (banded numbering): moment
    ``k`` acts on ``d = (d_0, d_1)``, ``d_c = off[r] + sum_p w[p] u[idx[p]]`` over ``p``
    in ``ptr[r]:ptr[r + 1]``, ``r = 2 k + c`` (the rows of ``L Z``, CSR; ``off = L q_p``)."""

    ptr: np.ndarray
    idx: np.ndarray
    w: np.ndarray
    off: np.ndarray


class Mass(NamedTuple):
    """The free mass matrix in the banded numbering: CSR and its lower band."""

    M: Csr
    band: np.ndarray


class Expansion(NamedTuple):
    """From the banded numbering to the full coordinates: free coordinate ``i`` is row
    ``pos[i]`` (``permuted``: whether that is not the identity); ``q = q_p + Z u``."""

    pos: np.ndarray
    permuted: bool
    Z: Csr
    q_p: np.ndarray


class Factors(NamedTuple):
    """The banded ``L D L^T`` factors of ``M + c K_T`` and ``state = [valid, h, ...]``
    (kept across steps: modified Newton); ``state[2:]`` holds the quadratic rows and
    their factors (:func:`pack_quadratic`, as ``int64``)."""

    band: np.ndarray
    state: np.ndarray


class Work(NamedTuple):
    """Element work arrays: vectors ``ev (n, 6, 2)``, forces ``fe (n, 12)``, tangents
    ``Ke (n, 12, 12)``, velocities ``evd (n, 6, 2)`` (material damping)."""

    ev: np.ndarray
    fe: np.ndarray
    Ke: np.ndarray
    evd: np.ndarray


class Springs(NamedTuple):
    """The spring-dampers (:class:`bezbeam.solver.springs.SpringForces`) on the free
    coordinates (banded numbering): ``sizes[0]`` translational ones, then the rotational
    ones; ``sizes[1]`` is 1 if any spring damps. Translational spring ``s`` has the
    attachment difference ``r_c = off[r] + sum_p w[p] u[idx[p]]`` over ``p`` in
    ``ptr[r]:ptr[r + 1]``, ``r = 2 s + c`` (the rows of ``R Z``, CSR; ``off = R q_p + r0``)
    and its rate ``rate[r] + sum_p w[p] v[idx[p]]`` (``rate = R h'``, zero but under
    drives); ``par[s] = k, c, l0``. Rotational spring ``m`` has the two rotation vectors
    on the rows ``2 count[0] + 4 m + 0..3`` (of ``W Z``) and ``par[count[0] + m] = k, c, 0``.
    Without springs every array but ``sizes`` and ``ptr`` (``[0]``) is empty."""

    ptr: np.ndarray
    idx: np.ndarray
    w: np.ndarray
    off: np.ndarray
    rate: np.ndarray
    par: np.ndarray
    sizes: np.ndarray


class Pressure(NamedTuple):
    """The follower pressures on the free coordinates (banded numbering): pressure ``k``
    adds ``p_k (P_k u)`` to the force, ``P_k = Z^T P Z`` the rows ``k nf .. (k + 1) nf``
    of ``P`` (CSR), and ``-c p_k`` times the lower band ``band[k]`` of its symmetric part
    to the iteration matrix. (Its part ``Z^T P q_p`` is a configuration-independent
    load.)"""

    P: Csr
    band: np.ndarray


class Quadratic(NamedTuple):
    """The quadratic constraints ``g_i(q) = 1/2 q^T H_i q + a_i . q - b_i`` of rigid bodies
    (:class:`bezbeam.solver.quadratic.QuadraticConstraints`), ``m`` rows, on the ``nt``
    full coordinates ``tdof`` they touch: there ``q_t = q_p[tdof[t]] + sum_p tw[p]
    u[tidx[p]]`` over ``p`` in ``tptr[t]:tptr[t + 1]`` (the rows of ``Z``, CSR; banded
    numbering). Row ``i`` has the entries ``hv[p]`` at ``(hr[p], hc[p])`` of ``H_i`` (local
    indices), ``p`` in ``hptr[i]:hptr[i + 1]``, the dense ``a[i]`` on them, ``b[i]`` and
    its ``scale[i]``; the lower entries ``uv[p]`` at ``(ui[p], uj[p])`` of ``Z^T H_i Z``
    (banded numbering, ``ui >= uj``), ``p`` in ``uptr[i]:uptr[i + 1]``. ``lam`` holds
    the multipliers of the last step; ``frozen`` (the gradients ``H q + a`` on the touched
    coordinates), ``W = S^-1 G^T`` by rows and the LU factors ``schur``, ``piv`` of
    ``G S^-1 G^T`` are those of the factorisation (valid with :class:`Factors`);
    ``qt``, ``grad``, ``value``, ``y``, ``work`` are scratch. ``limit[0]`` is
    :data:`bezbeam.vocabulary.CONSTRAINT_TOL`; ``history[j, :m]`` receives the
    multipliers of step ``j`` of a run (``(steps, max(m, 1))``). Without rows every array
    but ``history`` is empty."""

    tptr: np.ndarray
    tidx: np.ndarray
    tw: np.ndarray
    tdof: np.ndarray
    hptr: np.ndarray
    hr: np.ndarray
    hc: np.ndarray
    hv: np.ndarray
    a: np.ndarray
    b: np.ndarray
    scale: np.ndarray
    uptr: np.ndarray
    ui: np.ndarray
    uj: np.ndarray
    uv: np.ndarray
    lam: np.ndarray
    frozen: np.ndarray
    W: np.ndarray
    schur: np.ndarray
    piv: np.ndarray
    qt: np.ndarray
    grad: np.ndarray
    value: np.ndarray
    y: np.ndarray
    work: np.ndarray
    limit: np.ndarray
    history: np.ndarray


_QUAD_INTS = ("tptr", "tidx", "tdof", "hptr", "hr", "hc", "uptr", "ui", "uj", "piv")
_QUAD_FLOATS = tuple(f for f in Quadratic._fields if f not in _QUAD_INTS)
_QUAD_HEADER = 4 + len(_QUAD_INTS) + 1 + len(_QUAD_FLOATS) + 1


def pack_quadratic(quad: Quadratic) -> np.ndarray:
    """``quad`` as one ``int64`` array (the floats stored as their bits), read back by
    :func:`unpack_quadratic` (views): the engine keeps it in ``Factors.state[2:]``, so
    the kernel call unboxes no array more than without bodies (about 0.3 µs an array;
    with drives the engine calls the kernel every step). It starts with ``m, nt, nf``,
    where the floats start, and the offsets of the fields."""
    m, nt = quad.a.shape
    nf = quad.W.shape[1]
    int_sizes = [getattr(quad, f).size for f in _QUAD_INTS]
    float_sizes = [getattr(quad, f).size for f in _QUAD_FLOATS]
    int_off = _QUAD_HEADER + np.concatenate([[0], np.cumsum(int_sizes)]).astype(np.int64)
    float_off = np.concatenate([[0], np.cumsum(float_sizes)]).astype(np.int64)
    head = np.concatenate([np.array([m, nt, nf, int_off[-1]]), int_off, float_off]).astype(np.int64)
    assert head.size == _QUAD_HEADER
    ints = [np.asarray(getattr(quad, f), dtype=np.int64).ravel() for f in _QUAD_INTS]
    floats = np.concatenate([np.asarray(getattr(quad, f), dtype=float).ravel() for f in _QUAD_FLOATS])
    return np.concatenate([head, *ints, floats.view(np.int64)])


def _unpack_quadratic(buf: np.ndarray) -> Quadratic:
    """The :class:`Quadratic` of :func:`pack_quadratic`'s array (views into it; in
    Python and, compiled, in the kernels: :func:`unpack_quadratic`)."""
    m, nt, nf = buf[0], buf[1], buf[2]
    o = buf[4:15]
    f = buf[15:33]
    values = buf[buf[3] :].view(np.float64)

    def fl(k: int) -> np.ndarray:
        return values[f[k] : f[k + 1]]

    return Quadratic(
        buf[o[0] : o[1]],
        buf[o[1] : o[2]],
        fl(0),
        buf[o[2] : o[3]],
        buf[o[3] : o[4]],
        buf[o[4] : o[5]],
        buf[o[5] : o[6]],
        fl(1),
        fl(2).reshape((m, nt)),
        fl(3),
        fl(4),
        buf[o[6] : o[7]],
        buf[o[7] : o[8]],
        buf[o[8] : o[9]],
        fl(5),
        fl(6),
        fl(7).reshape((m, nt)),
        fl(8).reshape((m, nf)),
        fl(9).reshape((m, m)),
        buf[o[9] : o[10]],
        fl(10),
        fl(11).reshape((m, nt)),
        fl(12),
        fl(13),
        fl(14),
        fl(15),
        fl(16).reshape((fl(16).size // max(m, 1), max(m, 1))),
    )


unpack_quadratic = njit(cache=True, inline="always")(_unpack_quadratic)


def csr(A: sp.csr_matrix) -> Csr:
    """:class:`Csr` of a SciPy CSR matrix (copies)."""
    return Csr(A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data.astype(float))


def plain(x: tuple[Any, ...]) -> tuple[Any, ...]:
    """``x`` with every (named) tuple in it a plain tuple: the dispatcher's fast path."""
    return tuple(plain(v) if isinstance(v, tuple) else v for v in x)


def work(n: int) -> Work:
    """Zeroed :class:`Work` for ``n`` elements."""
    return Work(np.zeros((n, 6, 2)), np.zeros((n, 12)), np.zeros((n, 12, 12)), np.zeros((n, 6, 2)))


# Reassociation and fused multiply-add, but no assumption that values are finite: the
# Newton iteration detects overflow and NaN.
_FAST = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True, inline="always")
def structural_forces(
    ev: np.ndarray,
    evd: np.ndarray,
    model: ModelArrays,
    tangent: bool,
    kmat: float,
    fe: np.ndarray,
    Ke: np.ndarray,
) -> float:
    """Energy; element forces ``fe`` ``(n, 12)`` and tangents ``Ke`` ``(n, 12, 12)`` (overwritten).

    ``ev (n, 6, 2)`` element vectors, ``evd`` their velocities (read only when the model
    is damped, ``tau = stiff[4] > 0``: Kelvin-Voigt stresses ``D (gamma + tau gamma')``
    in the axial, shear and bending terms); ``kmat`` scales the material part of the
    tangent (``1 + tau gamma/(beta h)`` in a step: the damping matrix; 1 undamped);
    ``model`` the element and point arrays (:class:`ModelArrays`). The formulas of
    :meth:`bezbeam.solver.elastic.StructuralModel.element_forces`.

    Structure used: the arc-strain correction and the bending depend on the element
    DOFs only through the director angle change ``phi`` (gradient ``gphi``, Hessian
    ``Hphi`` in element DOFs), so their force is a multiple of ``gphi`` and their
    tangent a combination of ``gphi gphi^T``, ``Hphi`` and rank-one couplings
    ``y gphi^T + gphi y^T`` with the line strains. Only the upper triangle is summed.

    (The loops are in :func:`_structural_forces`, which takes the arrays one by one: read
    from the named tuple inside the loops they cost 1-2 % more.)
    """
    return _structural_forces(
        ev,
        evd,
        model.Sx,
        model.Sy,
        model.Sn,
        model.ds,
        model.dv,
        model.gamma0,
        model.legendre,
        model.elem,
        model.stiff,
        model.correct,
        tangent,
        kmat,
        fe,
        Ke,
    )


@njit(cache=True, fastmath=_FAST, _nrt=True)  # (counted when called from uncounted code)
def _structural_forces(
    ev: np.ndarray,
    evd: np.ndarray,
    Sx: np.ndarray,
    Sy: np.ndarray,
    Sn: np.ndarray,
    ds: np.ndarray,
    dv: np.ndarray,
    gamma0: np.ndarray,
    legendre: np.ndarray,
    elem: np.ndarray,
    stiff: np.ndarray,
    correct: bool,
    tangent: bool,
    kmat: float,
    fe: np.ndarray,
    Ke: np.ndarray,
) -> float:
    """:func:`structural_forces` on the fields of :class:`ModelArrays`."""
    n, q = Sx.shape[0], Sx.shape[1]
    EA, kGA, EI, kpen, tau = stiff[0], stiff[1], stiff[2], stiff[3], stiff[4]
    damped = tau > 0.0
    energy = 0.0
    gphi = np.empty(12)  # d phi / d element DOFs
    y = np.empty(12)  # sum over points of the line-strain gradient weighted for the coupling
    b = np.empty(12)  # gradient of the integral of the axial strain (element-mean part)
    Kzz = np.empty((4, 4))
    T = np.empty((4, 12))  # Kzz Cz
    ke = np.empty((12, 12))
    g0 = np.empty(4)
    g1 = np.empty(4)
    for e in range(n):
        da0 = da1 = db0 = db1 = 0.0
        for j in range(6):
            da0 += Sn[e, 0, j] * ev[e, j, 0]
            da1 += Sn[e, 0, j] * ev[e, j, 1]
            db0 += Sn[e, 1, j] * ev[e, j, 0]
            db1 += Sn[e, 1, j] * ev[e, j, 1]
        phi = math.atan2(da0 * db1 - da1 * db0, da0 * db0 + da1 * db1)
        ra2 = da0 * da0 + da1 * da1
        rb2 = db0 * db0 + db1 * db1
        # d phi / d da = -perp(da)/|da|^2, d phi / d db = perp(db)/|db|^2, perp(d) = (-d1, d0)
        pa0, pa1 = da1 / ra2, -da0 / ra2
        pb0, pb1 = -db1 / rb2, db0 / rb2
        phid = 0.0  # the rate of phi
        for j in range(6):
            gphi[2 * j] = Sn[e, 0, j] * pa0 + Sn[e, 1, j] * pb0
            gphi[2 * j + 1] = Sn[e, 0, j] * pa1 + Sn[e, 1, j] * pb1
            if damped:
                phid += gphi[2 * j] * evd[e, j, 0] + gphi[2 * j + 1] * evd[e, j, 1]
        theta0, L0 = elem[e, 0], elem[e, 1]
        p2 = phi * phi
        if correct:
            pa = p2 / 48.0 + p2 * p2 / 1300.0 - elem[e, 4]
            ps = -(3.0 * p2 * phi / 160.0 + p2 * p2 * phi / 4320.0) - elem[e, 5]
            dpa = phi / 24.0 + p2 * phi / 325.0
            dps = -(9.0 * p2 / 160.0 + p2 * p2 / 864.0)
            ddpa = 1.0 / 24.0 + 3.0 * p2 / 325.0
            ddps = -(9.0 * phi / 80.0 + p2 * phi / 216.0)
        else:
            pa = ps = dpa = dps = ddpa = ddps = 0.0
        kappa = (phi - theta0) / L0
        # element-mean axial strain (and its rate, damped): a first pass over the points
        local = elem[e, 6]
        mean = mean_rate = 0.0
        if local < 1.0:
            for p in range(q):
                a0 = a1 = d0 = d1 = 0.0
                for j in range(6):
                    a0 += Sx[e, p, j] * ev[e, j, 0]
                    a1 += Sx[e, p, j] * ev[e, j, 1]
                    d0 += Sy[e, p, j] * ev[e, j, 0]
                    d1 += Sy[e, p, j] * ev[e, j, 1]
                rho2 = d0 * d0 + d1 * d1
                inv = 1.0 / (math.sqrt(rho2) * ds[e, p])
                u0 = a0 * d1 - a1 * d0
                mean += dv[e, p] * (u0 * inv - gamma0[e, p, 0] - pa * legendre[0, p])
                if damped:
                    ad0 = ad1 = dd0 = dd1 = 0.0
                    for j in range(6):
                        ad0 += Sx[e, p, j] * evd[e, j, 0]
                        ad1 += Sx[e, p, j] * evd[e, j, 1]
                        dd0 += Sy[e, p, j] * evd[e, j, 0]
                        dd1 += Sy[e, p, j] * evd[e, j, 1]
                    rate0 = (
                        d1 * inv * ad0
                        - d0 * inv * ad1
                        + (-a1 - u0 / rho2 * d0) * inv * dd0
                        + (a0 - u0 / rho2 * d1) * inv * dd1
                        - dpa * legendre[0, p] * phid
                    )
                    mean_rate += dv[e, p] * rate0
            mean /= L0
            mean_rate /= L0
        EAl = EA * local  # axial stiffness of the pointwise part
        f_phi = EI * (kappa + tau * phid / L0)  # force coefficient of gphi
        beta = kmat * EI / L0  # tangent coefficient of gphi gphi^T
        gam_h = f_phi  # tangent coefficient of Hphi
        for k in range(12):
            fe[e, k] = 0.0
            y[k] = 0.0
            b[k] = 0.0
        if tangent:
            for r in range(12):
                for k in range(r, 12):
                    ke[r, k] = 0.0
        for p in range(q):
            a0 = a1 = d0 = d1 = 0.0
            for j in range(6):
                a0 += Sx[e, p, j] * ev[e, j, 0]
                a1 += Sx[e, p, j] * ev[e, j, 1]
                d0 += Sy[e, p, j] * ev[e, j, 0]
                d1 += Sy[e, p, j] * ev[e, j, 1]
            rho2 = d0 * d0 + d1 * d1
            inv = 1.0 / (math.sqrt(rho2) * ds[e, p])
            u0 = a0 * d1 - a1 * d0  # a x d
            u1 = a0 * d0 + a1 * d1  # a . d
            P2, P1 = legendre[0, p], legendre[1, p]
            gam0 = u0 * inv - gamma0[e, p, 0] - pa * P2
            gam1 = u1 * inv - gamma0[e, p, 1] - ps * P1
            w = dv[e, p]
            energy += 0.5 * w * (EAl * gam0 * gam0 + (EA - EAl) * mean * gam0 + kGA * gam1 * gam1)
            # gradients of the two line strains w.r.t. z = (a, d)
            g0[0], g0[1] = d1 * inv, -d0 * inv
            g0[2], g0[3] = (-a1 - u0 / rho2 * d0) * inv, (a0 - u0 / rho2 * d1) * inv
            g1[0], g1[1] = d0 * inv, d1 * inv
            g1[2], g1[3] = (a0 - u1 / rho2 * d0) * inv, (a1 - u1 / rho2 * d1) * inv
            if damped:  # Kelvin-Voigt: the strain rates g . z' (the arc-strain part through phi')
                ad0 = ad1 = dd0 = dd1 = 0.0
                for j in range(6):
                    ad0 += Sx[e, p, j] * evd[e, j, 0]
                    ad1 += Sx[e, p, j] * evd[e, j, 1]
                    dd0 += Sy[e, p, j] * evd[e, j, 0]
                    dd1 += Sy[e, p, j] * evd[e, j, 1]
                rate0 = g0[0] * ad0 + g0[1] * ad1 + g0[2] * dd0 + g0[3] * dd1 - dpa * P2 * phid
                rate1 = g1[0] * ad0 + g1[1] * ad1 + g1[2] * dd0 + g1[3] * dd1 - dps * P1 * phid
                s0 = w * (EAl * (gam0 + tau * rate0) + (EA - EAl) * (mean + tau * mean_rate))
                s1 = kGA * (gam1 + tau * rate1) * w
            else:
                s0, s1 = w * (EAl * gam0 + (EA - EAl) * mean), kGA * gam1 * w
            fz0 = s0 * g0[0] + s1 * g1[0]
            fz1 = s0 * g0[1] + s1 * g1[1]
            fz2 = s0 * g0[2] + s1 * g1[2]
            fz3 = s0 * g0[3] + s1 * g1[3]
            for j in range(6):
                sx, sy = Sx[e, p, j], Sy[e, p, j]
                fe[e, 2 * j] += sx * fz0 + sy * fz2
                fe[e, 2 * j + 1] += sx * fz1 + sy * fz3
            # arc-strain correction: the strains carry -pa(phi) P2 and -ps(phi) P1
            f_phi -= s0 * dpa * P2 + s1 * dps * P1
            if not tangent:
                continue
            beta += (
                kmat * (EAl * w * (dpa * P2) ** 2 + kGA * w * (dps * P1) ** 2)
                - s0 * ddpa * P2
                - s1 * ddps * P1
            )
            gam_h -= s0 * dpa * P2 + s1 * dps * P1
            # coupling: (c0 g0 + c1 g1) gphi^T
            c0, c1 = -kmat * EAl * w * dpa * P2, -kmat * kGA * w * dps * P1
            yz0, yz1 = c0 * g0[0] + c1 * g1[0], c0 * g0[1] + c1 * g1[1]
            yz2, yz3 = c0 * g0[2] + c1 * g1[2], c0 * g0[3] + c1 * g1[3]
            for j in range(6):
                sx, sy = Sx[e, p, j], Sy[e, p, j]
                y[2 * j] += sx * yz0 + sy * yz2
                y[2 * j + 1] += sx * yz1 + sy * yz3
                if local < 1.0:
                    for c in range(2):
                        b[2 * j + c] += w * (sx * g0[c] + sy * g0[2 + c] - dpa * P2 * gphi[2 * j + c])
            # Kzz = sum_m D_m w g_m g_m^T + s_m H_m (H_aa = 0)
            for r in range(4):
                for k in range(4):
                    Kzz[r, k] = kmat * (EAl * w * g0[r] * g0[k] + kGA * w * g1[r] * g1[k])
            i3 = inv / rho2
            for m in range(2):
                sm = s0 if m == 0 else s1
                u = u0 if m == 0 else u1
                if m == 0:  # B d = (d1, -d0), B^T a = (-a1, a0), B = [[0, 1], [-1, 0]]
                    bd0, bd1, ba0, ba1 = d1, -d0, -a1, a0
                    B00, B01, B10, B11 = 0.0, 1.0, -1.0, 0.0
                else:
                    bd0, bd1, ba0, ba1 = d0, d1, a0, a1
                    B00, B01, B10, B11 = 1.0, 0.0, 0.0, 1.0
                h02 = B00 * inv - bd0 * d0 * i3
                h03 = B01 * inv - bd0 * d1 * i3
                h12 = B10 * inv - bd1 * d0 * i3
                h13 = B11 * inv - bd1 * d1 * i3
                Kzz[0, 2] += sm * h02
                Kzz[0, 3] += sm * h03
                Kzz[1, 2] += sm * h12
                Kzz[1, 3] += sm * h13
                Kzz[2, 0] += sm * h02
                Kzz[3, 0] += sm * h03
                Kzz[2, 1] += sm * h12
                Kzz[3, 1] += sm * h13
                c3 = 3.0 * u * i3 / rho2
                Kzz[2, 2] += sm * (-2.0 * ba0 * d0 * i3 - u * i3 + c3 * d0 * d0)
                Kzz[3, 3] += sm * (-2.0 * ba1 * d1 * i3 - u * i3 + c3 * d1 * d1)
                off = sm * (-(ba0 * d1 + d0 * ba1) * i3 + c3 * d0 * d1)
                Kzz[2, 3] += off
                Kzz[3, 2] += off
            # ke += Cz^T (Kzz Cz), Cz = [Sx; Sy] (x) I2, upper triangle; T = Kzz Cz first
            for k in range(6):
                xk, yk = Sx[e, p, k], Sy[e, p, k]
                for r in range(4):
                    T[r, 2 * k] = Kzz[r, 0] * xk + Kzz[r, 2] * yk
                    T[r, 2 * k + 1] = Kzz[r, 1] * xk + Kzz[r, 3] * yk
            for j in range(6):
                xj, yj = Sx[e, p, j], Sy[e, p, j]
                for ci in range(2):
                    row = 2 * j + ci
                    for col in range(row, 12):
                        ke[row, col] += xj * T[ci, col] + yj * T[2 + ci, col]
        # cross-section penalty at both nodes
        cp = 0.5 * kpen * L0
        eps_a = 0.5 * (ra2 - elem[e, 2])
        eps_b = 0.5 * (rb2 - elem[e, 3])
        energy += 0.5 * EI * kappa * kappa * L0 + 0.5 * cp * (eps_a * eps_a + eps_b * eps_b)
        for j in range(6):
            sa, sb = Sn[e, 0, j], Sn[e, 1, j]
            fe[e, 2 * j] += f_phi * gphi[2 * j] + cp * (eps_a * sa * da0 + eps_b * sb * db0)
            fe[e, 2 * j + 1] += f_phi * gphi[2 * j + 1] + cp * (eps_a * sa * da1 + eps_b * sb * db1)
        if not tangent:
            continue
        # d2 phi/d da2 = -h(da), d2 phi/d db2 = h(db), h(d) = ROT90/|d|^2 - 2 g d^T/|d|^2, g = perp(d)/|d|^2
        ga0, ga1 = -da1 / ra2, da0 / ra2
        gb0, gb1 = -db1 / rb2, db0 / rb2
        # node blocks: gam_h * Hphi + penalty cp (d d^T + eps I)
        A00 = gam_h * (2.0 * ga0 * da0 / ra2) + cp * (da0 * da0 + eps_a)
        A01 = gam_h * (1.0 / ra2 + 2.0 * ga0 * da1 / ra2) + cp * da0 * da1
        A10 = gam_h * (-1.0 / ra2 + 2.0 * ga1 * da0 / ra2) + cp * da1 * da0
        A11 = gam_h * (2.0 * ga1 * da1 / ra2) + cp * (da1 * da1 + eps_a)
        B00 = gam_h * (-2.0 * gb0 * db0 / rb2) + cp * (db0 * db0 + eps_b)
        B01 = gam_h * (-1.0 / rb2 - 2.0 * gb0 * db1 / rb2) + cp * db0 * db1
        B10 = gam_h * (1.0 / rb2 - 2.0 * gb1 * db0 / rb2) + cp * db1 * db0
        B11 = gam_h * (-2.0 * gb1 * db1 / rb2) + cp * (db1 * db1 + eps_b)
        for j in range(6):
            saj, sbj = Sn[e, 0, j], Sn[e, 1, j]
            for k in range(j, 6):
                aa, bb = saj * Sn[e, 0, k], sbj * Sn[e, 1, k]
                ke[2 * j, 2 * k] += aa * A00 + bb * B00
                ke[2 * j, 2 * k + 1] += aa * A01 + bb * B01
                ke[2 * j + 1, 2 * k] += aa * A10 + bb * B10
                ke[2 * j + 1, 2 * k + 1] += aa * A11 + bb * B11
        cb = kmat * (EA - EAl) / L0  # the element-mean axial part: (EA - EAl) / L0 b b^T
        for r in range(12):  # the rank-one terms, and Ke from the upper triangle
            bg, gr, br = beta * gphi[r] + y[r], gphi[r], cb * b[r]
            for k in range(r, 12):
                value = ke[r, k] + bg * gphi[k] + gr * y[k]
                if local < 1.0:
                    value += br * b[k]
                Ke[e, r, k] = value
                Ke[e, k, r] = value
    return energy


# The element map ``emap``: :class:`ElementMap`.

# The steps (``ga_steps``) and the kernels they call that allocate nothing are compiled
# without numba's reference counts (its NRT): with them, a compiled function counts a
# reference to every array it is given, or reads from a named tuple, or inlines a call
# with, and drops it again, two atomic operations an array; at 8 elements some 400 a step,
# about 12 % of its time (perf). Without them the code is otherwise the same: the same
# floating-point operations in the same order. A function without them cannot allocate;
# the two that do and are called from the steps (structural_forces' loops,
# spring_loads) keep them explicitly (``_nrt=True``: the option is otherwise inherited
# from the caller).
_UNCOUNTED = {"_nrt": False}


@njit(cache=True, **_UNCOUNTED)
def gather(u: np.ndarray, emap: ElementMap, ev: np.ndarray) -> None:
    """Element vectors ``ev (n, 6, 2)`` from free coordinates ``u`` (see ``emap`` above)."""
    _gather(u, emap.simple, emap.fixed, emap.ptr, emap.idx, emap.w, ev)


@njit(cache=True, **_UNCOUNTED)
def gather_rate(v: np.ndarray, emap: ElementMap, evd: np.ndarray) -> None:
    """Element velocities ``evd (n, 6, 2)`` from free velocities ``v``: :func:`gather`
    with the rates of the supported values (zero but where a support is driven)."""
    _gather(v, emap.simple, emap.fixed_rate, emap.ptr, emap.idx, emap.w, evd)


@njit(cache=True, inline="always")
def _gather(
    x: np.ndarray,
    simple: np.ndarray,
    offset: np.ndarray,
    ptr: np.ndarray,
    idx: np.ndarray,
    w: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out[e, j, c]`` = ``x[simple[r]]``, or ``offset[r] + sum w x[idx]`` over the
    coupled row ``r = 12 e + 2 j + c``: the element map of values or of rates."""
    n = out.shape[0]
    for e in range(n):
        for j in range(6):
            for c in range(2):
                r = 12 * e + 2 * j + c
                k = simple[r]
                if k >= 0:
                    out[e, j, c] = x[k]
                else:
                    s = offset[r]
                    for p in range(ptr[r], ptr[r + 1]):
                        s += w[p] * x[idx[p]]
                    out[e, j, c] = s


@njit(cache=True)
def pressure_loads(
    u: np.ndarray,
    pressure: Pressure,
    values: np.ndarray,
    tangent: bool,
    c: float,
    g: np.ndarray,
    band: np.ndarray,
) -> None:
    """``g += p_k P_k u`` for every pressure (:class:`Pressure`; ``values[k] = p_k`` now)
    and, with ``tangent``, ``band -= c p_k sym(P_k)`` (lower band)."""
    P = pressure.P
    indptr, indices, data = P.indptr, P.indices, P.data
    nf = u.size
    for k in range(values.size):
        pk = values[k]
        for i in range(nf):
            r = k * nf + i
            s = 0.0
            for p in range(indptr[r], indptr[r + 1]):
                s += data[p] * u[indices[p]]
            g[i] += pk * s
        if tangent:
            bk = pressure.band[k]
            for i in range(nf):
                for j in range(bk.shape[1]):
                    band[i, j] -= c * pk * bk[i, j]


@njit(cache=True, **_UNCOUNTED)
def scatter_force(fe: np.ndarray, emap: ElementMap, g: np.ndarray) -> None:
    """``g -= Z^T E^T fe`` (the map of :func:`gather`)."""
    simple, ptr, idx, w = emap.simple, emap.ptr, emap.idx, emap.w
    n = fe.shape[0]
    for e in range(n):
        for k in range(12):
            r = 12 * e + k
            i = simple[r]
            if i >= 0:
                g[i] -= fe[e, k]
            else:
                for p in range(ptr[r], ptr[r + 1]):
                    g[idx[p]] -= w[p] * fe[e, k]


@njit(cache=True, inline="always")
def _scatter_row(
    Ke: np.ndarray, e: int, a: int, i: int, wa: float, emap: ElementMap, band: np.ndarray
) -> None:
    """Row ``a`` of element ``e``'s tangent, weighted ``wa``, into row ``i`` of the lower band."""
    simple, ptr, idx, w = emap.simple, emap.ptr, emap.idx, emap.w
    for b in range(12):
        rb = 12 * e + b
        j = simple[rb]
        if 0 <= j <= i:
            band[j, i - j] += wa * Ke[e, a, b]
        elif j == -2:
            for pb in range(ptr[rb], ptr[rb + 1]):
                jj = idx[pb]
                if jj <= i:
                    band[jj, i - jj] += wa * w[pb] * Ke[e, a, b]


@njit(cache=True, **_UNCOUNTED)
def scatter_band(Ke: np.ndarray, emap: ElementMap, scale: float, band: np.ndarray) -> None:
    """``band += scale Z^T E^T blockdiag(Ke) E Z`` (lower band; the map of :func:`gather`)."""
    simple, ptr, idx, w = emap.simple, emap.ptr, emap.idx, emap.w
    n = Ke.shape[0]
    for e in range(n):
        for a in range(12):
            ra = 12 * e + a
            i = simple[ra]
            if i >= 0:
                _scatter_row(Ke, e, a, i, scale, emap, band)
            elif i == -2:
                for pa in range(ptr[ra], ptr[ra + 1]):
                    _scatter_row(Ke, e, a, idx[pa], scale * w[pa], emap, band)


@njit(cache=True, **_UNCOUNTED)
def ldl_band(band: np.ndarray) -> bool:
    """In-place ``A = L D L^T`` of a symmetric banded matrix, no pivoting (right-looking:
    each column updates the trailing block along contiguous rows). On return
    ``band[j, 0] = D_j`` and ``band[j, k] = L[j + k, j]``. ``False`` for a zero or
    non-finite pivot."""
    n, w = band.shape
    for j in range(n):
        d = band[j, 0]
        if d == 0.0 or not math.isfinite(d):
            return False
        m = min(w - 1, n - 1 - j)
        for i in range(1, m + 1):
            a_i = band[j, i]  # A[j + i, j]
            if a_i == 0.0:
                continue
            l_i = a_i / d
            for k in range(i, m + 1):  # A[j + k, j + i] -= L[j + i, j] A[j + k, j]
                band[j + i, k - i] -= l_i * band[j, k]
        inv = 1.0 / d
        for i in range(1, m + 1):
            band[j, i] *= inv
    return True


@njit(cache=True, **_UNCOUNTED)
def ldl_solve(band: np.ndarray, r: np.ndarray, x: np.ndarray) -> None:
    """``x = A^-1 r`` from the factors of :func:`ldl_band` (the back substitution sums
    with four accumulators: a single one makes each row wait for 11 dependent
    multiply-adds)."""
    n, w = band.shape
    for i in range(n):
        x[i] = r[i]
    for j in range(n):  # L y = r (the rows read in place: a view of each costs more)
        xj = x[j]
        for k in range(1, min(w, n - j)):
            x[j + k] -= band[j, k] * xj
    for j in range(n - 1, -1, -1):  # D L^T x = y
        m = min(w, n - j)
        s0, s1, s2, s3 = x[j] / band[j, 0], 0.0, 0.0, 0.0
        k = 1
        while k + 3 < m:
            s0 -= band[j, k] * x[j + k]
            s1 -= band[j, k + 1] * x[j + k + 1]
            s2 -= band[j, k + 2] * x[j + k + 2]
            s3 -= band[j, k + 3] * x[j + k + 3]
            k += 4
        while k < m:
            s0 -= band[j, k] * x[j + k]
            k += 1
        x[j] = (s0 + s1) + (s2 + s3)


@njit(cache=True, **_UNCOUNTED)
def csr_matvec(A: Csr, x: np.ndarray, y: np.ndarray) -> None:
    """``y = A x`` for a CSR matrix."""
    indptr, indices, data = A.indptr, A.indices, A.data
    for i in range(indptr.size - 1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        y[i] = s


@njit(cache=True, **_UNCOUNTED)
def csr_absmax(A: Csr, x: np.ndarray) -> float:
    """``max |A x|`` for a CSR matrix (``nan`` if any entry is not finite)."""
    indptr, indices, data = A.indptr, A.indices, A.data
    out = 0.0
    for i in range(indptr.size - 1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        if not math.isfinite(s):
            return math.nan
        out = max(out, abs(s))
    return out


# -- quadratic constraints (rigid bodies) -------------------------------------------------
# The bordered Newton system [[S, G^T], [G, 0]] of the NumPy engine's ConstrainedEngine,
# S the banded M + c (K + sum lambda_i H_i), by the Schur complement: W = S^-1 G^T (one
# banded solve a row, at the factorisation), G W (m x m, LU with partial pivoting).


@njit(cache=True)
def quad_terms(u: np.ndarray, quad: Quadratic, q_p: np.ndarray) -> float:
    """At free coordinates ``u`` (banded numbering; ``q_p`` the full prescribed part):
    ``quad.qt`` the touched coordinates, ``quad.value`` every ``g_i``, ``quad.grad`` every
    ``H_i q + a_i`` on them; returns ``max |g_i| / scale_i`` (``nan`` if not finite)."""
    tptr, tidx, tw, qt, grad, value = quad.tptr, quad.tidx, quad.tw, quad.qt, quad.grad, quad.value
    for t in range(qt.size):
        s = q_p[quad.tdof[t]]
        for p in range(tptr[t], tptr[t + 1]):
            s += tw[p] * u[tidx[p]]
        qt[t] = s
    error = 0.0
    for i in range(value.size):
        for t in range(qt.size):
            grad[i, t] = 0.0
        for p in range(quad.hptr[i], quad.hptr[i + 1]):
            grad[i, quad.hr[p]] += quad.hv[p] * qt[quad.hc[p]]
        v = 0.0
        for t in range(qt.size):
            v += (0.5 * grad[i, t] + quad.a[i, t]) * qt[t]
            grad[i, t] += quad.a[i, t]
        value[i] = v - quad.b[i]
        e = abs(value[i]) / quad.scale[i]
        if not math.isfinite(e):
            return math.nan
        error = max(error, e)
    return error


@njit(cache=True)
def quad_residual(quad: Quadratic, lam: np.ndarray, r: np.ndarray) -> None:
    """``r += G^T lambda`` with ``G`` of :func:`quad_terms` (``quad.grad``)."""
    tptr, tidx, tw, grad = quad.tptr, quad.tidx, quad.tw, quad.grad
    for t in range(quad.qt.size):
        s = 0.0
        for i in range(lam.size):
            s += lam[i] * grad[i, t]
        for p in range(tptr[t], tptr[t + 1]):
            r[tidx[p]] += tw[p] * s


@njit(cache=True)
def quad_hessian(quad: Quadratic, lam: np.ndarray, c: float, band: np.ndarray) -> None:
    """``band += c sum_i lambda_i Z^T H_i Z`` (lower band; rows with ``lambda_i = 0`` skipped)."""
    for i in range(lam.size):
        if lam[i] == 0.0:
            continue
        s = c * lam[i]
        for p in range(quad.uptr[i], quad.uptr[i + 1]):
            j = quad.uj[p]
            band[j, quad.ui[p] - j] += s * quad.uv[p]


@njit(cache=True)
def _frozen_product(quad: Quadratic, i: int, x: np.ndarray) -> float:
    """``G_i x`` with the gradient of the factorisation (``quad.frozen``)."""
    tptr, tidx, tw = quad.tptr, quad.tidx, quad.tw
    s = 0.0
    for t in range(quad.qt.size):
        z = 0.0
        for p in range(tptr[t], tptr[t + 1]):
            z += tw[p] * x[tidx[p]]
        s += quad.frozen[i, t] * z
    return s


@njit(cache=True)
def quad_factor(quad: Quadratic, band: np.ndarray) -> bool:
    """With ``band`` the factors of ``S``: freeze ``G`` (``quad.grad``), ``W = S^-1 G^T``,
    and the LU factors of ``G W``. ``False`` if that is singular or not finite."""
    m, nf = quad.W.shape
    tptr, tidx, tw, work = quad.tptr, quad.tidx, quad.tw, quad.work
    for i in range(m):
        for t in range(quad.qt.size):
            quad.frozen[i, t] = quad.grad[i, t]
        for k in range(nf):
            work[k] = 0.0
        for t in range(quad.qt.size):
            for p in range(tptr[t], tptr[t + 1]):
                work[tidx[p]] += tw[p] * quad.grad[i, t]
        ldl_solve(band, work, quad.W[i])
    C, piv = quad.schur, quad.piv
    for i in range(m):
        for k in range(m):
            C[i, k] = _frozen_product(quad, i, quad.W[k])
    for j in range(m):  # LU, partial pivoting
        best, pj = abs(C[j, j]), j
        for i in range(j + 1, m):
            if abs(C[i, j]) > best:
                best, pj = abs(C[i, j]), i
        if best == 0.0 or not math.isfinite(best):
            return False
        piv[j] = pj
        if pj != j:
            for k in range(m):
                C[j, k], C[pj, k] = C[pj, k], C[j, k]
        for i in range(j + 1, m):
            C[i, j] /= C[j, j]
            for k in range(j + 1, m):
                C[i, k] -= C[i, j] * C[j, k]
    return True


@njit(cache=True)
def quad_solve(quad: Quadratic, c: float, z: np.ndarray) -> None:
    """The bordered solve: with ``z = S^-1 r1`` on entry and ``r2 = g / c``
    (``quad.value``), ``y = (G W)^-1 (r2 - G z)`` into ``quad.y`` and ``z += W^T y``, so
    that ``-z, -y`` solve ``[[S, G^T], [G, 0]] x = -[r1, r2]`` (``G`` frozen)."""
    m = quad.y.size
    y, C, piv = quad.y, quad.schur, quad.piv
    for i in range(m):
        y[i] = quad.value[i] / c - _frozen_product(quad, i, z)
    for j in range(m):
        pj = piv[j]
        if pj != j:
            y[j], y[pj] = y[pj], y[j]
    for i in range(m):
        for k in range(i):
            y[i] -= C[i, k] * y[k]
    for i in range(m - 1, -1, -1):
        for k in range(i + 1, m):
            y[i] -= C[i, k] * y[k]
        y[i] /= C[i, i]
    W = quad.W
    for i in range(m):
        yi = y[i]
        for k in range(z.size):
            z[k] += W[i, k] * yi


# -- spring-dampers ----------------------------------------------------------------------
# The formulas of bezbeam.solver.springs.SpringForces, spring by spring.


@njit(cache=True, inline="always")
def _rows(x: np.ndarray, springs: Springs, base: np.ndarray, r0: int, m: int, out: np.ndarray) -> None:
    """``out[i] = base[r0 + i] + sum_p w[p] x[idx[p]]`` over the rows ``r0 .. r0 + m - 1``."""
    ptr, idx, w = springs.ptr, springs.idx, springs.w
    for i in range(m):
        r = r0 + i
        s = base[r]
        for p in range(ptr[r], ptr[r + 1]):
            s += w[p] * x[idx[p]]
        out[i] = s


@njit(cache=True, inline="always")
def _block(
    springs: Springs,
    r0: int,
    m: int,
    B: np.ndarray,
    f: np.ndarray,
    c: float,
    tangent: bool,
    g: np.ndarray,
    band: np.ndarray,
) -> None:
    """``g -= (S Z)^T f`` on the rows ``r0 .. r0 + m - 1`` and, with ``tangent``,
    ``band += c (S Z)^T sym(B) (S Z)`` (lower band)."""
    ptr, idx, w = springs.ptr, springs.idx, springs.w
    for a in range(m):
        for p in range(ptr[r0 + a], ptr[r0 + a + 1]):
            g[idx[p]] -= w[p] * f[a]
    if not tangent:
        return
    for a in range(m):
        for pa in range(ptr[r0 + a], ptr[r0 + a + 1]):
            i = idx[pa]
            for b in range(m):
                s = c * w[pa] * 0.5 * (B[a, b] + B[b, a])
                for pb in range(ptr[r0 + b], ptr[r0 + b + 1]):
                    j = idx[pb]
                    if j <= i:
                        band[j, i - j] += s * w[pb]


@njit(cache=True, error_model="numpy", _nrt=True)
def spring_loads(
    u: np.ndarray,
    v: np.ndarray,
    damped: bool,
    springs: Springs,
    tangent: bool,
    c: float,
    rate_scale: float,
    g: np.ndarray,
    band: np.ndarray,
) -> float:
    """Energy of the spring-dampers (:class:`Springs`) at ``u`` (velocities ``v``, read
    with ``damped``); ``g -= (S Z)^T`` their force and, with ``tangent``, ``band += c
    (S Z)^T sym(B) (S Z)`` with ``B`` the tangent blocks of
    :meth:`bezbeam.solver.springs.SpringForces.__call__` (the damping's with
    ``rate_scale``). The banded factorisation is symmetric: the blocks enter by their
    symmetric parts (the damping's turning terms ``c n (r'^T (I - n n^T)) / l`` and ``c
    grad (H r')^T`` are not symmetric; the NumPy engine's LU has them whole). A spring
    of zero length, or a rotation vector of zero length, gives inf or nan: the step
    fails (the NumPy engine raises)."""
    nt = springs.sizes[0]
    ns = springs.par.shape[0]
    par = springs.par
    x = np.empty(4)
    xd = np.zeros(4)
    f = np.empty(4)
    B = np.zeros((4, 4))
    grad = np.empty(4)
    Hr = np.empty(4)
    H = np.zeros((4, 4))
    energy = 0.0
    for s in range(nt):
        k, cs, l0 = par[s, 0], par[s, 1], par[s, 2]
        _rows(u, springs, springs.off, 2 * s, 2, x)
        length = math.sqrt(x[0] * x[0] + x[1] * x[1])
        safe = length if length > 0.0 else 1.0
        n0, n1 = x[0] / safe, x[1] / safe
        stretch = length - l0
        energy += 0.5 * k * stretch * stretch
        ratio = l0 / safe if length > 0.0 else 0.0
        f[0], f[1] = k * (1.0 - ratio) * x[0], k * (1.0 - ratio) * x[1]
        ldot = 0.0
        if damped:
            _rows(v, springs, springs.rate, 2 * s, 2, xd)
            ldot = n0 * xd[0] + n1 * xd[1]
            f[0] += cs * ldot * n0
            f[1] += cs * ldot * n1
        if tangent:
            nn00, nn01, nn11 = n0 * n0, n0 * n1, n1 * n1
            B[0, 0] = k * (ratio * nn00 + (1.0 - ratio))
            B[0, 1] = k * ratio * nn01
            B[1, 0] = k * ratio * nn01
            B[1, 1] = k * (ratio * nn11 + (1.0 - ratio))
            if damped:
                inv = 1.0 / safe if length > 0.0 else 0.0
                P00, P01, P11 = 1.0 - nn00, -nn01, 1.0 - nn11
                pr0 = P00 * xd[0] + P01 * xd[1]
                pr1 = P01 * xd[0] + P11 * xd[1]
                d = cs * ldot * inv
                B[0, 0] += d * P00 + cs * inv * n0 * pr0
                B[0, 1] += d * P01 + cs * inv * n0 * pr1
                B[1, 0] += d * P01 + cs * inv * n1 * pr0
                B[1, 1] += d * P11 + cs * inv * n1 * pr1
                B[0, 0] += rate_scale * cs * nn00
                B[0, 1] += rate_scale * cs * nn01
                B[1, 0] += rate_scale * cs * nn01
                B[1, 1] += rate_scale * cs * nn11
        _block(springs, 2 * s, 2, B, f, c, tangent, g, band)
    for m in range(ns - nt):
        k, cs = par[nt + m, 0], par[nt + m, 1]
        r0 = 2 * nt + 4 * m
        _rows(u, springs, springs.off, r0, 4, x)
        phi = math.atan2(x[0] * x[3] - x[1] * x[2], x[0] * x[2] + x[1] * x[3])
        for side in range(2):  # the angle's gradient and Hessian of each rotation vector
            e0, e1 = x[2 * side], x[2 * side + 1]
            ee = e0 * e0 + e1 * e1
            sign = -1.0 if side == 0 else 1.0
            grad[2 * side], grad[2 * side + 1] = sign * (-e1 / ee), sign * (e0 / ee)
            o = 2 * side
            H[o, o] = sign * (2.0 * e0 * e1 / (ee * ee))
            H[o, o + 1] = sign * ((e1 * e1 - e0 * e0) / (ee * ee))
            H[o + 1, o] = H[o, o + 1]
            H[o + 1, o + 1] = -H[o, o]
        energy += 0.5 * k * phi * phi
        phidot = 0.0
        if damped:
            _rows(v, springs, springs.rate, r0, 4, xd)
            for i in range(4):
                phidot += grad[i] * xd[i]
        moment = k * phi + cs * phidot
        for i in range(4):
            f[i] = moment * grad[i]
        if tangent:
            for i in range(4):
                Hr[i] = 0.0
                for j in range(4):
                    Hr[i] += H[i, j] * xd[j]
            for i in range(4):
                for j in range(4):
                    B[i, j] = moment * H[i, j] + k * grad[i] * grad[j]
                    if damped:
                        B[i, j] += cs * grad[i] * Hr[j] + rate_scale * cs * grad[i] * grad[j]
        _block(springs, r0, 4, B, f, c, tangent, g, band)
    return energy


# -- point moments ---------------------------------------------------------------------
# The formula of bezbeam.solver.loads, compiled from the same function (division by a
# zero director gives inf/nan, which the Newton iteration detects, as in NumPy).
moment_terms = njit(cache=True, error_model="numpy")(loads.moment_terms)

# numba's cache sees only the file a kernel is defined in: the kernels that compile a
# function of alpha.py or loads.py carry a hash of those files in their closure, which
# numba's cache key includes, so that an edit there recompiles them. (The files' bytes:
# inspect.getsource of a function tokenizes its file, 2.7 ms at every import.)
SOURCE_KEY = hashlib.sha256(b"".join(Path(str(m.__file__)).read_bytes() for m in (ga, loads))).hexdigest()


def _moment_kernel(source_key: str) -> Any:
    @njit(cache=True, inline="always")
    def moment_loads(
        u: np.ndarray,
        moments: Moments,
        values: np.ndarray,
        tangent: bool,
        c: float,
        g: np.ndarray,
        band: np.ndarray,
    ) -> None:
        """``g += (L Z)^T f(d)`` for every point moment (:class:`Moments`; ``values[k]``
        its moment now, ``f`` of :func:`bezbeam.solver.loads.moment_terms`) and, with
        ``tangent``, ``band -= c (L Z)^T (df/dd) (L Z)`` (lower band): the load stiffness
        enters ``M + c K_T`` with ``K_T = K - df/du``."""
        _ = source_key
        ptr, idx, w, off = moments.ptr, moments.idx, moments.w, moments.off
        for k in range(values.size):
            r0, r1 = 2 * k, 2 * k + 1
            d0, d1 = off[r0], off[r1]
            for p in range(ptr[r0], ptr[r0 + 1]):
                d0 += w[p] * u[idx[p]]
            for p in range(ptr[r1], ptr[r1 + 1]):
                d1 += w[p] * u[idx[p]]
            f0, f1, h00, h01, h11 = moment_terms(values[k], d0, d1)
            for p in range(ptr[r0], ptr[r0 + 1]):
                g[idx[p]] += w[p] * f0
            for p in range(ptr[r1], ptr[r1 + 1]):
                g[idx[p]] += w[p] * f1
            if not tangent:
                continue
            for ca in range(2):
                ra = 2 * k + ca
                for pa in range(ptr[ra], ptr[ra + 1]):
                    i = idx[pa]
                    for cb in range(2):
                        rb = 2 * k + cb
                        hab = (h00 if ca == 0 else h01) if cb == 0 else (h01 if ca == 0 else h11)
                        s = c * w[pa] * hab
                        for pb in range(ptr[rb], ptr[rb + 1]):
                            j = idx[pb]
                            if j <= i:
                                band[j, i - j] -= s * w[pb]

    return moment_loads


moment_loads = _moment_kernel(SOURCE_KEY)


# -- the generalized-alpha step ---------------------------------------------------------
# The formulas of bezbeam.solver.dynamics.alpha, compiled from the same functions.
iteration_scale = njit(cache=True)(ga.iteration_scale)
algorithmic_acceleration = njit(cache=True)(ga.algorithmic_acceleration)
displacement = njit(cache=True)(ga.displacement)
velocity = njit(cache=True)(ga.velocity)
converged = njit(cache=True)(ga.converged)
refactorise = njit(cache=True)(ga.refactorise)


def _step_kernel(source_key: str, bodies: bool) -> Any:
    # Inlined into ga_steps by numba: a call would pass ~40 arrays and cost 1 µs a step.
    @njit(cache=True, inline="always")
    def step(
        state: StepState,
        qdd_guess: np.ndarray,
        h: float,
        alpha: AlphaParameters,
        newton: Newton,
        f_in: np.ndarray,
        torques: np.ndarray,
        pvalues: np.ndarray,
        model: ModelArrays,
        moments: Moments,
        pressure: Pressure,
        springs: Springs,
        emap: ElementMap,
        mass: Mass,
        nets: Csr,
        factors: Factors,
        work: Work,
        expand: Expansion,
        quad: Quadratic,
        out: np.ndarray,
        full: np.ndarray,
        lam_out: np.ndarray,
        vec: np.ndarray,
        lam: np.ndarray,
    ) -> int:
        """One generalized-alpha step (the algorithm of :meth:`bezbeam.solver.dynamics.numpy_step.NumpyEngine.step`).

        Vectors in and out are in the free coordinates' own order; inside, everything
        runs in the banded numbering (``expand.pos``: free coordinate ``i`` is row
        ``pos[i]``). ``state`` is the step's start, ``qdd_guess`` Newton's starting
        acceleration, ``f_in`` the reduced external force at ``t + h`` of the loads that
        do not depend on the configuration, ``torques`` the point moments at ``t + h``
        (on the directors of ``moments``), ``pvalues`` the pressures at ``t + h`` (on
        ``pressure``); ``model`` the element arrays, ``emap`` the element map, ``mass`` the mass matrix, ``nets`` the
        map to the control nets; ``factors`` are kept across steps (modified Newton). On
        success ``out`` rows are ``u+, v+, a+, qdd+``, ``full`` rows the full
        ``q+, v+, qdd+``, and the Newton iteration count is returned; ``-1`` on failure.
        With quadratic constraints (``quad``, rigid bodies) the algorithm is that of
        :meth:`bezbeam.solver.dynamics.numpy_step.ConstrainedEngine.step`: Newton on
        ``(qdd+, lambda+)`` from ``quad.lam``, the bordered system by the Schur
        complement (:func:`quad_factor`, :func:`quad_solve`); on success ``quad.lam`` and
        ``lam_out`` hold the step's multipliers. ``vec`` ``(>= 14, nf)`` and ``lam``
        (the multipliers' size) are work vectors, made once a run (by :func:`ga_run`): the
        step allocates nothing (it runs without reference counts, see ``_UNCOUNTED``),
        and its vector formulas of :mod:`..alpha` run entry by entry, on floats (the same
        operations as on the arrays, without their temporaries).
        """
        _ = source_key
        tol, max_iter, modified = newton.tol, newton.max_iter, newton.modified
        band, factor = factors.band, factors.state
        ev, fe, Ke, evd = work.ev, work.fe, work.Ke, work.evd
        pos, permuted = expand.pos, expand.permuted
        u_in, v_in, a_in, qdd_in = state.u, state.v, state.a, state.qdd
        nf = u_in.size
        u1, qdd1, g, r, dq, du, vel = vec[0], vec[1], vec[2], vec[3], vec[4], vec[5], vec[6]
        if permuted:  # into the banded numbering
            u, v, a, qdd, f_ext = vec[9], vec[10], vec[11], vec[12], vec[13]
            for i in range(nf):
                k = pos[i]
                u[k], v[k], a[k], qdd[k] = u_in[i], v_in[i], a_in[i], qdd_in[i]
                qdd1[k], f_ext[k] = qdd_guess[i], f_in[i]
        else:
            u, v, a, qdd, f_ext = u_in, v_in, a_in, qdd_in, f_in
            for i in range(nf):
                qdd1[i] = qdd_guess[i]
        for i in range(nf):
            u1[i] = displacement(
                alpha, h, u[i], v[i], a[i], algorithmic_acceleration(alpha, a[i], qdd[i], qdd1[i])
            )
        c = iteration_scale(alpha, h)
        damped = model.stiff[4] > 0.0
        kmat = 1.0 + model.stiff[4] * alpha.gamma / (alpha.beta * h)  # d v+/d u+ = gamma/(beta h)
        spring = springs.par.shape[0] > 0
        spring_damped = springs.sizes[1] > 0
        rate_scale = alpha.gamma / (alpha.beta * h)
        if factor[1] != h:
            factor[0] = 0.0
        previous = np.inf
        its = -1
        nq, error = 0, 0.0  # (``bodies`` is a constant: numba prunes its branches)
        if bodies:
            nq = quad.lam.size
            for i in range(nq):
                lam[i] = quad.lam[i]
            error = quad_terms(u1, quad, expand.q_p)
        for it in range(1, max_iter + 1):
            refactor = factor[0] == 0.0 or not modified
            gather(u1, emap, ev)
            if damped or spring_damped:  # the velocities v+
                for i in range(nf):
                    vel[i] = velocity(
                        alpha, h, v[i], a[i], algorithmic_acceleration(alpha, a[i], qdd[i], qdd1[i])
                    )
                if damped:
                    gather_rate(vel, emap, evd)
            structural_forces(ev, evd, model, refactor, kmat, fe, Ke)
            for i in range(nf):
                g[i] = f_ext[i]
            scatter_force(fe, emap, g)
            if refactor:  # M + c K_T, the load stiffness included (moment_loads)
                factor[0] = 0.0
                mband = mass.band
                for i in range(mband.shape[0]):
                    for k in range(mband.shape[1]):
                        band[i, k] = mband[i, k]
                scatter_band(Ke, emap, c, band)
            if torques.size > 0:
                moment_loads(u1, moments, torques, refactor, c, g, band)
            if pvalues.size > 0:
                pressure_loads(u1, pressure, pvalues, refactor, c, g, band)
            if spring:
                spring_loads(u1, vel, spring_damped, springs, refactor, c, rate_scale, g, band)
            csr_matvec(mass.M, qdd1, r)
            finite = True
            for i in range(nf):
                r[i] -= g[i]
                if not math.isfinite(r[i]):
                    finite = False
            if bodies:
                quad_residual(quad, lam, r)
                if refactor:
                    quad_hessian(quad, lam, c, band)
                for i in range(nf):
                    if not math.isfinite(r[i]):
                        finite = False
                if not math.isfinite(error):
                    finite = False
            if not finite:
                return -1
            if refactor:
                if not ldl_band(band):
                    return -1
                if bodies:
                    if not quad_factor(quad, band):
                        return -1
                factor[0], factor[1] = 1.0, h
            ldl_solve(band, r, dq)
            if bodies:
                quad_solve(quad, c, dq)
                for i in range(nq):
                    lam[i] += quad.y[i]
            for i in range(nf):
                dq[i] = -dq[i]
                du[i] = c * dq[i]
                qdd1[i] += dq[i]
                u1[i] += du[i]
            change = csr_absmax(nets, du)
            if not math.isfinite(change):
                return -1
            done = converged(change, previous, tol)
            if bodies:
                error = quad_terms(u1, quad, expand.q_p)
                done = done and error <= quad.limit[0]
            if done:
                its = it
                break
            if refactorise(modified, it, change, previous):
                factor[0] = 0.0
            previous = change
            if bodies:
                previous = max(change, 1e-300)
        if its < 0:
            return -1
        if bodies:
            for i in range(nq):
                quad.lam[i] = lam[i]
                lam_out[i] = lam[i]
        if permuted:  # back to the free coordinates' order
            a1, v1 = vec[7], vec[8]
            for i in range(nf):
                a1[i] = algorithmic_acceleration(alpha, a[i], qdd[i], qdd1[i])
                v1[i] = velocity(alpha, h, v[i], a[i], a1[i])
            for i in range(nf):
                k = pos[i]
                out[0, i], out[1, i], out[2, i], out[3, i] = u1[k], v1[k], a1[k], qdd1[k]
        else:  # (entry i of the state is read before entry i of out is written)
            for i in range(nf):
                a1i = algorithmic_acceleration(alpha, a[i], qdd[i], qdd1[i])
                out[1, i] = velocity(alpha, h, v[i], a[i], a1i)
                out[0, i], out[2, i], out[3, i] = u1[i], a1i, qdd1[i]
        csr_matvec(expand.Z, out[0], full[0])
        csr_matvec(expand.Z, out[1], full[1])
        csr_matvec(expand.Z, out[3], full[2])
        q_p = expand.q_p
        for i in range(q_p.size):
            full[0, i] += q_p[i]
        return its

    return step


step = _step_kernel(SOURCE_KEY, False)
step_bodies = _step_kernel(SOURCE_KEY, True)


_steps: Any = None  # each copy of ga_run finds its copy of ga_steps under this name


def _entry_kernel(source_key: str, bodies: bool) -> Any:
    def ga_steps(
        state: StepState,
        guess: np.ndarray,
        hs: np.ndarray,
        al: AlphaParameters,
        nw: Newton,
        f_in: np.ndarray,
        torques: np.ndarray,
        pvalues: np.ndarray,
        ml: ModelArrays,
        mo: Moments,
        pr: Pressure,
        sg: Springs,
        em: ElementMap,
        ma: Mass,
        ne: Csr,
        fa: Factors,
        wo: Work,
        ex: Expansion,
        qu: Any,
        out: np.ndarray,
        full: np.ndarray,
        its: np.ndarray,
        vec: np.ndarray,
        lam: np.ndarray,
    ) -> int:
        """The steps of :func:`ga_run` on its named tuples (``qu`` the :class:`Quadratic`
        with bodies, else unused), with the work vectors ``vec`` ``(15, nf)`` (row 14 the
        extrapolated guess) and ``lam`` (the multipliers' size); compiled without
        reference counts (``_UNCOUNTED``), as the kernels it calls but two."""
        _ = source_key
        u, v, a, qdd, t = state
        nf = u.size
        extrapolated = vec[14]
        qdd_prev = qdd
        start = guess
        hist = fa.state  # without quadratic rows: unused
        for j in range(hs.size):
            h = hs[j]
            if j > 0:
                if h == hs[j - 1]:
                    for i in range(nf):
                        extrapolated[i] = 2 * qdd[i] - qdd_prev[i]
                    start = extrapolated
                else:
                    start = qdd
            if bodies:
                hist = qu.history[j]
            n = step(
                StepState(u, v, a, qdd, t),
                start,
                h,
                al,
                nw,
                f_in[j],
                torques[j],
                pvalues[j],
                ml,
                mo,
                pr,
                sg,
                em,
                ma,
                ne,
                fa,
                wo,
                ex,
                qu,
                out[j],
                full[j],
                hist,
                vec,
                lam,
            )
            if n < 0:
                return j
            its[j] = n
            qdd_prev = qdd
            u, v, a, qdd, t = out[j, 0], out[j, 1], out[j, 2], out[j, 3], t + h
        return hs.size

    def ga_run(
        state: tuple,
        guess: np.ndarray,
        hs: np.ndarray,
        alpha: tuple,
        newton: tuple,
        f_in: np.ndarray,
        torques: np.ndarray,
        pvalues: np.ndarray,
        model: tuple,
        moments: tuple,
        pressure: tuple,
        springs: tuple,
        emap: tuple,
        mass: tuple,
        nets: tuple,
        factors: tuple,
        work: tuple,
        expand: tuple,
        out: np.ndarray,
        full: np.ndarray,
        its: np.ndarray,
    ) -> int:
        """``hs.size`` steps of :func:`step` in one call, step ``j`` of size ``hs[j]``, from
        ``state`` (``u, v, a, qdd, t``): the number of steps accepted (``hs.size`` unless
        Newton failed in step ``j``: then ``j``, the steps before it kept).

        Step ``j`` has the external force ``f_in[j]``, the moments ``torques[j]`` and the
        pressures ``pvalues[j]`` (the values at its end time), writes ``out[j]`` (``u+,
        v+, a+, qdd+``), ``full[j]`` (full ``q+, v+, qdd+``) and its iteration count
        ``its[j]`` (with rigid bodies its multipliers in the row ``j`` of the quadratic
        rows' ``history``: :func:`pack_quadratic`'s array is ``factors.state[2:]``). Newton starts step 0 from the acceleration ``guess`` and every later
        step as the integrator does (:func:`bezbeam.solver.dynamics.generalized_alpha`):
        from the linear extrapolation ``2 qdd - qdd_prev`` when the step size repeats,
        else from ``qdd``. The arguments are plain tuples (:func:`plain`): numba's
        dispatcher types a plain tuple in C but a named one in Python, which would cost
        14 µs a call. The named tuples are rebuilt here, free; the work vectors are made
        here (the steps allocate nothing), and the steps run in ``ga_steps``.
        """
        _ = source_key
        al, nw, ml = AlphaParameters(*alpha), Newton(*newton), ModelArrays(*model)
        mo, pr = Moments(*moments), Pressure(Csr(*pressure[0]), pressure[1])
        sg = Springs(*springs)
        em, ma, ne = ElementMap(*emap), Mass(Csr(*mass[0]), mass[1]), Csr(*nets)
        fa, wo = Factors(*factors), Work(*work)
        ex = Expansion(expand[0], expand[1], Csr(*expand[2]), expand[3])
        qu = fa.state  # without quadratic rows: unused
        nq = 0
        if bodies:
            qu = unpack_quadratic(fa.state[2:].view(np.int64))
            nq = qu.lam.size
        vec = np.empty((15, state[0].size))  # the steps' work vectors; row 14 the extrapolated guess
        lam = np.empty(nq)
        return _steps(
            StepState(*state),
            guess,
            hs,
            al,
            nw,
            f_in,
            torques,
            pvalues,
            ml,
            mo,
            pr,
            sg,
            em,
            ma,
            ne,
            fa,
            wo,
            ex,
            qu,
            out,
            full,
            its,
            vec,
            lam,
        )

    # The step is picked once, here: ``step`` in a copy of ga_steps whose globals name
    # step_bodies so when ``bodies`` (and ``_steps`` that copy in ga_run's globals). Not
    # through the closure (no local of this function may carry either name): numba's
    # cache key hashes its contents, and a dispatcher there pickles with a fresh uuid in
    # every process (never a cache hit); nor through a local alias, which numba calls
    # instead of inlining.
    def copy(f: Any, names: dict[str, Any]) -> Any:
        function = types.FunctionType(f.__code__, {**globals(), **names}, None, None, f.__closure__)
        function.__qualname__, function.__doc__ = f.__qualname__, f.__doc__
        return function

    uncounted = njit(cache=True, **_UNCOUNTED)(copy(ga_steps, {"step": step_bodies if bodies else step}))
    # nogil: the call releases the GIL (its extension too: aot.compile_part), so the
    # solve loop's Python work on the last block runs meanwhile (bezbeam.study.ahead)
    return njit(cache=True, nogil=True)(copy(ga_run, {"_steps": uncounted}))


ga_run = _entry_kernel(SOURCE_KEY, False)
ga_run_bodies = _entry_kernel(SOURCE_KEY, True)
"""``ga_run`` with quadratic constraints (rigid bodies): :func:`step` compiled with them."""

if _EXPORTED is not None:
    aot.bind(globals(), _EXPORTED)
