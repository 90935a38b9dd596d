"""Shared oracle helpers of the CAD reader tests."""

from __future__ import annotations

import numpy as np

from bezbeam.isogeo.bspline import nurbs_functions


def dist_to_pieces(points, pieces, n_dense=1500):
    """Distance of each point to the union of oracle pieces ``(f, t0, t1)``: dense
    samples of f, then a bounded 1D minimisation around the nearest sample."""
    from scipy.optimize import minimize_scalar

    best = np.full(len(points), np.inf)
    for f, t0, t1 in pieces:
        ts = np.linspace(t0, t1, n_dense)
        dense = np.array([f(t) for t in ts])
        d = np.linalg.norm(points[:, None, :] - dense[None, :, :], axis=2)
        j = np.argmin(d, axis=1)
        for i, q in enumerate(points):
            lo, hi = ts[max(j[i] - 1, 0)], ts[min(j[i] + 1, n_dense - 1)]
            r = minimize_scalar(
                lambda t: float(np.sum((f(t) - q) ** 2)),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-14 * max(1.0, abs(t1 - t0))},
            )
            t = float(r.x)
            h = 1e-6 * (t1 - t0)
            tan = f(min(t + h, t1)) - f(max(t - h, t0))
            nrm = np.linalg.norm(tan)
            res = f(t) - q
            if nrm > 0:  # normal component: insensitive (2nd order) to the parameter error
                tan = tan / nrm
                res = res - (res @ tan) * tan
            best[i] = min(best[i], float(np.linalg.norm(res)))
    return best


def curve_samples(c, n=60):
    value, _ = nurbs_functions(c.degree, c.knots, c.points, c.weights)
    t = np.linspace(c.knots[c.degree], c.knots[-c.degree - 1], n)
    return value(t)
