"""Joints between beams, as linear constraints on the global DOFs.

Two beams that meet have a node each at the joint. A ``pin`` joint makes the two
positions equal. A ``rigid`` joint also carries the deformation gradient across:
with ``J = [r_x r_y]`` at each side and ``J0`` its reference value,
``J_b = J_a J0_a^-1 J0_b`` — linear in the DOFs of both elements (the element
kinematics are linear in their coordinates), so it is eliminated exactly like a
support. The angle between the legs changes only as much as the local strain
(stretch and shear) rotates the axes, and not at all under rigid motion.
"""

from __future__ import annotations

import numpy as np

from ..isogeo import GeometryError, sets
from ..vocabulary import JOINT_TYPES
from .constraints import LinearConstraint
from .mesh import BeamMesh


def joint_constraints(
    mesh: BeamMesh, node_a: int, node_b: int, kind: str = "rigid"
) -> list[LinearConstraint]:
    """Constraints joining global nodes ``node_a`` and ``node_b`` (of two beams)."""
    if kind not in JOINT_TYPES:
        raise GeometryError(f"unknown joint {kind!r}; use one of {JOINT_TYPES}")
    (ea, xa), (eb, xb) = mesh.node_location(node_a), mesh.node_location(node_b)
    cols_a, La = mesh.point_basis(ea, xa)
    cols_b, Lb = mesh.point_basis(eb, xb)
    cols = sets.union(cols_a, cols_b)
    ia, ib = np.searchsorted(cols, cols_a), np.searchsorted(cols, cols_b)

    def on(cols_at: np.ndarray, block: np.ndarray) -> np.ndarray:
        out = np.zeros((len(block), len(cols)))
        out[:, cols_at] = block
        return out

    rows = [on(ib, Lb["S"]) - on(ia, La["S"])]
    if kind == "rigid":
        J0a = np.column_stack([La[f] @ mesh.q0[cols_a] for f in ("Sx", "Sy")])
        J0b = np.column_stack([Lb[f] @ mesh.q0[cols_b] for f in ("Sx", "Sy")])
        if abs(np.linalg.det(J0a)) < 1e-14 * max(np.abs(J0a).max(), 1.0) ** 2:
            raise GeometryError(f"node {node_a}: degenerate reference frame, no rigid joint possible")
        A = np.linalg.solve(J0a, J0b)  # J_b = J_a A, column by column
        for j, f in enumerate(("Sx", "Sy")):
            rows.append(on(ib, Lb[f]) - A[0, j] * on(ia, La["Sx"]) - A[1, j] * on(ia, La["Sy"]))
    out = []
    for row in np.concatenate(rows):
        keep = row != 0
        if keep.any():
            out.append(LinearConstraint(tuple(int(c) for c in cols[keep]), tuple(row[keep].tolist()), 0.0))
    return out
