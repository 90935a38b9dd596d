"""Consistent mass matrix and gravity force (constant in ANCF-type elements).

Two volume measures (``measure``):

* ``"arc"`` (default, the beam measure that goes with the ``structural`` model):
  ``dV0 = |r0_x(x, 0)| dx dy`` times the width, i.e. ``rho A`` and ``rho I`` per unit
  reference arc length. The total mass of a curved chain is ``rho A`` times its arc
  length to quadrature accuracy.
* ``"jacobian"`` (goes with the ``continuum`` model): ``dV0 = det J0 dx dy``, the
  volume of the body as the element represents it. Inside a curved element the
  linearly interpolated director is shorter than the unit normal (``cos(dtheta/2)``
  mid-element), so this mass falls short of ``rho A s`` by ``O(dtheta^2)``.

Both are identical for a straight reference.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..isogeo.vec import cross2
from .mesh import BeamMesh
from .quadrature import gauss_2d
from .section import Section


def reference_jacobian(mesh: BeamMesh, xi: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference ``r0_x`` and ``r0_y`` at ``(xi, y)``, each ``(n, n_points, 2)``."""
    s = mesh.shapes(xi, y)
    return np.einsum("eqi,eic->eqc", s.Sx, mesh.e0), np.einsum("eqi,eic->eqc", s.Sy, mesh.e0)


MEASURES = ("arc", "jacobian")


def volume_weights(
    mesh: BeamMesh, section: Section, xi: np.ndarray, y: np.ndarray, w: np.ndarray, measure: str
) -> np.ndarray:
    """Reference volume of every quadrature point, ``(n, n_points)`` (see module doc)."""
    if measure == "jacobian":
        r0x, r0y = reference_jacobian(mesh, xi, y)
        jac = cross2(r0x, r0y)
    elif measure == "arc":
        r0x, _ = reference_jacobian(mesh, xi, 0.0 * y)
        jac = np.linalg.norm(r0x, axis=-1)
    else:
        raise ValueError(f"unknown volume measure {measure!r}; use one of {MEASURES}")
    return section.width * jac * w * mesh.lengths[:, None]


def mass_blocks(
    mesh: BeamMesh, section: Section, rho: float, nx: int = 5, ny: int = 2, measure: str = "arc"
) -> np.ndarray:
    """Element mass matrices ``rho * integral S^T S dV0``, ``(n, 12, 12)``.

    With ``nx >= 4`` and ``ny >= 2`` the straight element is integrated exactly.
    """
    xi, y, w = gauss_2d(nx, ny, section.height)
    s = mesh.shapes(xi, y)
    dv = rho * volume_weights(mesh, section, xi, y, w, measure)
    scalar = np.einsum("eq,eqi,eqj->eij", dv, s.S, s.S)
    return np.einsum("eij,cd->eicjd", scalar, np.eye(2)).reshape(-1, 12, 12)


def mass_matrix(
    mesh: BeamMesh, section: Section, rho: float, nx: int = 5, ny: int = 2, measure: str = "arc"
) -> sp.csr_matrix:
    """Global consistent mass matrix (sparse, symmetric, positive definite)."""
    return mesh.assembler.matrix(mass_blocks(mesh, section, rho, nx, ny, measure))


def gravity_force(
    mesh: BeamMesh,
    section: Section,
    rho: float,
    g: np.ndarray,
    nx: int = 5,
    ny: int = 2,
    measure: str = "arc",
) -> np.ndarray:
    """Global generalised gravity force ``rho * integral S^T g dV0``."""
    xi, y, w = gauss_2d(nx, ny, section.height)
    s = mesh.shapes(xi, y)
    dv = rho * volume_weights(mesh, section, xi, y, w, measure)
    blocks = np.einsum("eq,eqi,c->eic", dv, s.S, np.asarray(g, dtype=float))
    return mesh.assembler.vector(blocks)
