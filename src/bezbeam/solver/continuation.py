"""Static path following: arc-length continuation through limit points and snap-backs.

The equilibrium ``r(u, lambda) = Z^T (Q(q) - lambda f(q)) = 0`` is followed in the space of
the free coordinates and the load factor with Crisfield's spherical arc length

    |du|_W^2 + c^2 dlambda^2 = dl^2,

where ``|du|_W`` is the root-mean-square displacement of the Bézier control points (the
same number for both elements: one path, to round-off) and ``c`` is that of the first
tangent per unit load, so load and displacement weigh alike at the start. Each step
predicts along the tangent ``K t = f``, oriented by the previous increment (which passes
limit points and snap-backs, where the determinant criterion fails), and corrects with
Newton iterations that solve the constraint's quadratic for the load correction. The
step length follows the Newton iteration count (``dl *= sqrt(wanted / taken)``) and is
halved when a step fails.

Every converged state carries the number of negative eigenvalues of the reduced tangent.
Where the load factor turns (``dlambda/ds`` changes sign) the path passed a *limit
point*; where the count changes without that, a *bifurcation point*. Both are located by
a secant iteration on the arc length (on ``dlambda/ds``, or on the eigenvalue that
crosses zero) and yielded as states of their own between their neighbours.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from ..vocabulary import (
    ARC_LENGTH_GROWTH,
    ARC_LENGTH_ITERATIONS,
    ARC_LENGTH_MAX_ITER,
    NEWTON_TOL,
    STATIC_STEPS,
)
from .problem import Problem
from .stability import eigenvalue, negative_eigenvalues
from .static import STATIC_TIME, StaticState, newton


@dataclass(frozen=True)
class PathState:
    """A converged state on the equilibrium path.

    ``arc`` is the arc length travelled (m: RMS control-point displacement and scaled
    load), ``negative`` the number of negative eigenvalues of the reduced tangent (0:
    stable), ``kind`` ``"regular"``, ``"limit"`` or ``"bifurcation"``.
    """

    factor: float
    q: np.ndarray
    iterations: int
    residual: float
    arc: float = 0.0
    negative: int = 0
    kind: str = "regular"


@dataclass(frozen=True)
class _Point:
    """A converged point with what the next step needs."""

    u: np.ndarray
    lam: float
    tangent: np.ndarray  # K^-1 f
    du: np.ndarray  # the increment that led here
    dlam: float
    arc: float
    negative: int
    orientation: float  # +1 or -1: the path goes on along orientation * (tangent, 1)
    slope: float  # d lambda / ds along the path
    iterations: int
    residual: float


class _Failed(Exception):
    """A step's Newton iteration failed (no convergence, singular or non-finite)."""


class _Path:
    """The equilibrium equations of a problem, the control-net metric and the steps."""

    def __init__(self, problem: Problem, tol: float, max_iter: int) -> None:
        if problem.quadratic.count:
            raise ValueError(
                "path following does not hold the rigid bodies' constraints yet: use a static analysis (load steps)"
            )
        elim = problem.elimination
        self.problem, self.elim, self.tol, self.max_iter = problem, elim, tol, max_iter
        self.to_nets = (problem.newton_map @ elim.Z).tocsr()
        self.points = self.to_nets.shape[0] // 2
        self.W = sp.csc_matrix(self.to_nets.T @ self.to_nets) / self.points
        self.size = float(problem.mesh.lengths.sum())
        self.c2 = 1.0

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        return float((self.to_nets @ a) @ (self.to_nets @ b)) / self.points

    def evaluate(self, u: np.ndarray, lam: float) -> tuple[np.ndarray, sp.csc_matrix, np.ndarray]:
        """Residual, tangent and the unit load ``f`` (reduced) at ``(u, lam)``."""
        r, K, _ = self.problem.static_residual(u, lam, STATIC_TIME)
        assert K is not None
        f, _ = self.problem.loads.force(self.elim.expand(u), STATIC_TIME, 1.0, tangent=False)
        return r, K, self.elim.Z.T @ f

    @staticmethod
    def factor(K: sp.csc_matrix) -> spla.SuperLU:
        try:
            return spla.splu(K)
        except RuntimeError:  # exactly singular
            raise _Failed from None

    def analyse(
        self, u: np.ndarray, lam: float, du: np.ndarray | None, dlam: float, arc: float, iterations: int
    ) -> _Point:
        """The tangent, orientation, slope and inertia at a converged point."""
        r, K, f = self.evaluate(u, lam)
        tangent = self.factor(K).solve(f)
        if not np.all(np.isfinite(tangent)):
            raise _Failed
        orientation = 1.0 if du is None or self.dot(du, tangent) + self.c2 * dlam >= 0 else -1.0
        slope = orientation / math.sqrt(self.dot(tangent, tangent) + self.c2)
        residual = float(np.linalg.norm(r)) / max(abs(lam) * float(np.linalg.norm(f)), 1e-300)
        return _Point(
            u=u,
            lam=lam,
            tangent=tangent,
            du=np.zeros_like(u) if du is None else du,
            dlam=dlam,
            arc=arc,
            negative=negative_eigenvalues(K),
            orientation=orientation,
            slope=slope,
            iterations=iterations,
            residual=residual,
        )

    def correct(
        self, base: _Point, du: np.ndarray, dlam: float, length: float | None
    ) -> tuple[np.ndarray, float, int]:
        """Newton from the predictor ``(du, dlam)`` on the sphere of radius ``length``
        about ``base`` (``None``: at the fixed load ``base.lam + dlam``).

        Converged when a correction moves no control point by more than ``tol`` times the
        structure's size and changes the load factor by less than ``tol``.
        """
        for it in range(1, self.max_iter + 1):
            r, K, f = self.evaluate(base.u + du, base.lam + dlam)
            if not np.all(np.isfinite(r)):
                raise _Failed
            lu = self.factor(K)
            ur, ut = lu.solve(-r), lu.solve(f)
            x = 0.0 if length is None else self.load_correction(du, dlam, ur, ut, length)
            delta = ur + x * ut
            if not (np.all(np.isfinite(delta)) and math.isfinite(x)):
                raise _Failed
            du, dlam = du + delta, dlam + x
            moved = float(np.abs(self.to_nets @ delta).max(initial=0.0))
            if moved <= self.tol * self.size and abs(x) <= self.tol:
                return du, dlam, it
        raise _Failed

    def load_correction(
        self, du: np.ndarray, dlam: float, ur: np.ndarray, ut: np.ndarray, length: float
    ) -> float:
        """Crisfield's root: the load correction ``x`` that puts ``du + ur + x ut`` back on
        the sphere, the root closer to the current increment; the normal plane where the
        quadratic has no real root."""
        c2 = self.c2
        a0 = du + ur
        a = self.dot(ut, ut) + c2
        b = 2.0 * (self.dot(a0, ut) + c2 * dlam)
        c = self.dot(a0, a0) + c2 * dlam**2 - length**2
        disc = b * b - 4.0 * a * c
        if disc < 0.0:
            g = self.dot(du, du) + c2 * dlam**2 - length**2
            return -(0.5 * g + self.dot(du, ur)) / (self.dot(du, ut) + c2 * dlam)
        root = -0.5 * (b + math.copysign(math.sqrt(disc), b))
        roots = [root / a] + ([c / root] if root != 0.0 else [])
        return max(roots, key=lambda x: self.dot(du, a0 + x * ut) + c2 * dlam * (dlam + x))

    def step(self, base: _Point, length: float) -> _Point:
        """One arc-length step of ``length`` from ``base``."""
        dlam = base.orientation * length / math.sqrt(self.dot(base.tangent, base.tangent) + self.c2)
        du, dlam, its = self.correct(base, dlam * base.tangent, dlam, length)
        return self.analyse(base.u + du, base.lam + dlam, du, dlam, base.arc + length, its)

    def land(self, base: _Point, beyond: _Point, target: float) -> _Point:
        """The state at load factor ``target`` between ``base`` and ``beyond`` (Newton at
        fixed load from the interpolated state)."""
        w = (target - base.lam) / (beyond.lam - base.lam)
        du, dlam, its = self.correct(base, w * (beyond.u - base.u), target - base.lam, None)
        length = math.sqrt(self.dot(du, du) + self.c2 * dlam**2)
        return self.analyse(base.u + du, target, du, dlam, base.arc + length, its)

    def eigen(self, point: _Point, index: int) -> float:
        _, K, _ = self.evaluate(point.u, point.lam)
        return eigenvalue(K, self.W, index, point.negative)


def _state(path: _Path, point: _Point, kind: str = "regular") -> PathState:
    return PathState(
        factor=point.lam,
        q=path.elim.expand(point.u),
        iterations=point.iterations,
        residual=point.residual,
        arc=point.arc,
        negative=point.negative,
        kind=kind,
    )


def _secant(
    trial: Callable[[float], tuple[_Point, float]],
    prev: _Point,
    g_prev: float,
    new: _Point,
    g_new: float,
    length: float,
    iterations: int = 8,
) -> tuple[_Point | None, int]:
    """The zero of ``g`` between ``prev`` (``s = 0``) and ``new`` (``s = length``), where
    ``g`` has opposite signs, by the Illinois variant of regula falsi; ``trial(s)`` returns
    the point at ``s`` and its ``g``. Returns the point (``None`` if no trial converged)
    and the Newton iterations spent. When a trial fails (close to a bifurcation the
    continuation equations are singular too) or the iterations run out, the point is
    interpolated linearly in ``g`` between the two closest points of opposite sign."""
    lo, hi = (0.0, prev, g_prev), (length, new, g_new)
    fa, fb = g_prev, g_new  # the Illinois-weighted values
    spent, side, s_old = 0, 0, math.inf
    for _ in range(iterations):
        s = hi[0] - fb * (hi[0] - lo[0]) / (fb - fa)
        try:
            point, g = trial(s)
        except _Failed:
            break
        spent += point.iterations
        if g == 0.0 or abs(s - s_old) <= 1e-9 * length:
            return point, spent
        s_old = s
        if (g > 0) == (hi[2] > 0):
            hi, fb = (s, point, g), g
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            lo, fa = (s, point, g), g
            if side == 1:
                fb *= 0.5
            side = 1
    if spent == 0:
        return None, 0
    (_, a, ga), (_, b, gb) = lo, hi
    w = ga / (ga - gb)
    between = replace(
        a,
        u=a.u + w * (b.u - a.u),
        lam=a.lam + w * (b.lam - a.lam),
        arc=a.arc + w * (b.arc - a.arc),
        residual=max(a.residual, b.residual),
    )
    return between, spent


def _critical(path: _Path, prev: _Point, new: _Point, locate: bool) -> tuple[_Point | None, str]:
    """Whether a limit or bifurcation point lies between two neighbouring states, and
    the point located there (``None`` if not located: ``new`` stands for it)."""
    limit = (prev.slope > 0) != (new.slope > 0)
    if not limit and new.negative == prev.negative:
        return None, "regular"
    kind = "limit" if limit else "bifurcation"
    if not locate:
        return None, kind
    length = new.arc - prev.arc
    if limit:

        def trial(s: float) -> tuple[_Point, float]:
            point = path.step(prev, s)
            return point, point.slope

        found, spent = _secant(trial, prev, prev.slope, new, new.slope, length)
    else:
        index = min(prev.negative, new.negative)

        def trial(s: float) -> tuple[_Point, float]:
            point = path.step(prev, s)
            return point, path.eigen(point, index)

        found, spent = _secant(trial, prev, path.eigen(prev, index), new, path.eigen(new, index), length)
    if found is None:
        return None, kind
    return replace(found, iterations=spent, negative=prev.negative), kind


def arc_length(
    problem: Problem,
    steps: int = STATIC_STEPS,
    *,
    iterations: int = ARC_LENGTH_ITERATIONS,
    max_iter: int = ARC_LENGTH_MAX_ITER,
    growth: float = ARC_LENGTH_GROWTH,
    tol: float = NEWTON_TOL,
    min_length: float = 1e-4,
    locate: bool = True,
) -> Iterator[PathState]:
    """Follow the equilibrium path from the reference for at most ``steps`` steps.

    The first step's load increment is ``1/steps`` in the linear range; later steps
    aim at ``iterations`` Newton iterations and are at most ``growth`` times the first.
    The path stops at the full load (factor 1, reached exactly) or after ``steps``
    steps. A limit or bifurcation point is yielded between its neighbours with ``kind``
    set (located by a secant iteration with ``locate``; else, or if that fails, the
    state after it carries the ``kind``). A step whose Newton iteration fails is halved,
    down to ``min_length`` of the first; then ``SolverError`` carries every state yielded.
    """
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    path = _Path(problem, tol, max_iter)
    u0 = path.elim.reduce(problem.q0)
    try:
        start = path.analyse(u0, 0.0, None, 0.0, 0.0, 0)
    except _Failed:
        raise SolverError("singular tangent at the reference (a mechanism: add supports?)") from None
    c2 = path.dot(start.tangent, start.tangent)
    if not c2 > 0.0:
        raise SolverError("the loads vanish: there is no path to follow")
    path.c2 = c2
    start = replace(start, slope=1.0 / math.sqrt(2.0 * c2))
    first = math.sqrt(2.0 * c2) / steps
    length, prev, taken = first, start, 0
    done: list[PathState] = []
    while taken < steps:
        try:
            new = path.step(prev, length)
            if new.lam >= 1.0 > prev.lam:
                new = path.land(prev, new, 1.0)
        except _Failed:
            length *= 0.5
            if length < min_length * first:
                raise SolverError(
                    f"arc-length step failed at load factor {prev.lam:g}; gave up after cutting"
                    f" the arc length to {length / first:.2g} of the first",
                    done,
                ) from None
            continue
        found, kind = _critical(path, prev, new, locate)
        if found is not None:
            done.append(_state(path, found, kind))
            yield done[-1]
        done.append(_state(path, new, kind if found is None else "regular"))
        yield done[-1]
        taken += 1
        if new.lam == 1.0:
            return
        ratio = math.sqrt(iterations / max(new.iterations, 1))
        length = min(growth * first, length * min(2.0, max(0.5, ratio)))
        prev = new


def load_stability(
    problem: Problem, states: Iterable[StaticState], locate: bool = True
) -> Iterator[PathState]:
    """The states of load stepping (:func:`bezbeam.solver.static.solve_static`) with their
    stability: the negative eigenvalue count of each, and a bifurcation point (located by a
    secant iteration in the load factor) where the count changes between two steps."""
    path = _Path(problem, NEWTON_TOL, ARC_LENGTH_MAX_ITER)
    elim = problem.elimination
    prev = _load_point(path, elim.reduce(problem.q0), 0.0, 0, 0.0)
    for state in states:
        new = _load_point(path, elim.reduce(state.q), state.factor, state.iterations, state.residual)
        kind = "regular"
        if new.negative != prev.negative:
            kind = "bifurcation"
            found = _locate_in_load(path, prev, new) if locate else None
            if found is not None:
                yield found
                kind = "regular"
        yield PathState(state.factor, state.q, state.iterations, state.residual, 0.0, new.negative, kind)
        prev = new


def _load_point(path: _Path, u: np.ndarray, lam: float, iterations: int, residual: float) -> _Point:
    """A load step as a point (its ``arc`` is the load factor; no tangent is needed)."""
    _, K, _ = path.evaluate(u, lam)
    return _Point(u, lam, u, u, 0.0, lam, negative_eigenvalues(K), 1.0, 1.0, iterations, residual)


def _locate_in_load(path: _Path, prev: _Point, new: _Point) -> PathState | None:
    """The bifurcation point between two load steps: where the eigenvalue whose sign
    changed crosses zero, by load-controlled Newton solves at trial load factors."""
    index = min(prev.negative, new.negative)

    def g(point: _Point) -> float:
        _, K, _ = path.evaluate(point.u, point.lam)
        return eigenvalue(K, path.W, index, point.negative)

    def trial(s: float) -> tuple[_Point, float]:
        lam = prev.lam + s
        guess = prev.u + s / (new.lam - prev.lam) * (new.u - prev.u)
        try:
            u, its, res = newton(path.problem, guess, lam)
        except SolverError:
            raise _Failed from None
        point = _load_point(path, u, lam, its, res)
        return point, g(point)

    found, spent = _secant(trial, prev, g(prev), new, g(new), new.lam - prev.lam)
    if found is None:
        return None
    q = path.elim.expand(found.u)
    return PathState(found.lam, q, spent, found.residual, 0.0, prev.negative, "bifurcation")
