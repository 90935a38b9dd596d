"""The beam body sampled for output: points, quad cells and point fields.

The body of every element is sampled at ``samples + 1`` stations ``xi`` (the end
stations are shared with the neighbours, so the strip is continuous where the mesh
is) and at the two faces ``y = -h/2, +h/2``: a strip of quads whose edges follow the
cubic axis and whose cross-sections show the shear. Point order: station-major,
bottom face then top face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elastic import ContinuumModel, StructuralModel
from .problem import Problem


@dataclass(frozen=True)
class Body:
    """Sampled beam body: ``points (m, 2)``, ``quads (c, 4)`` and ``point_data`` arrays."""

    points: np.ndarray
    quads: np.ndarray
    point_data: dict[str, np.ndarray]


def stations(samples: int) -> np.ndarray:
    """The ``samples + 1`` stations ``xi`` in one element."""
    if samples < 1:
        raise ValueError(f"samples per element must be at least 1, got {samples}")
    return np.linspace(0.0, 1.0, samples + 1)


def body_topology(beams: int | tuple[int, ...], samples: int) -> np.ndarray:
    """Quad connectivity of one strip per beam (counter-clockwise for a beam along +x);
    ``beams`` is the element count of each beam (or of the one beam)."""
    quads, offset = [], 0
    for n in (beams,) if isinstance(beams, int) else beams:
        c = np.arange(n * samples)
        quads.append(offset + np.stack([2 * c, 2 * c + 2, 2 * c + 3, 2 * c + 1], axis=1))
        offset += 2 * (n * samples + 1)
    return np.concatenate(quads)


def _per_station(values: np.ndarray, beams: tuple[int, ...]) -> np.ndarray:
    """``(n, samples + 1, ...)`` element values -> one value per strip column, beam by beam
    (shared ends take the left element's value, a beam's last column its last element's)."""
    out, start = [], 0
    for n in beams:
        v = values[start : start + n]
        out += [v[:, :-1].reshape(-1, *v.shape[2:]), v[-1:, -1]]
        start += n
    return np.concatenate(out, axis=0)


def sample_body(problem: Problem, q: np.ndarray, v: np.ndarray | None = None, samples: int = 8) -> Body:
    """Points, quads and fields (displacement, velocity, strains) of the body at ``q``.

    Structural model: ``axial_strain``, ``shear_strain``, ``curvature`` (per station,
    the same on both faces). Continuum model: ``E11``, ``E22``, ``E12``, ``von_mises``
    at each face point.
    """
    mesh = problem.mesh
    h = problem.section.height
    xi = stations(samples)
    faces = []
    for y in (-0.5 * h, 0.5 * h):
        s = mesh.shapes(xi, np.full_like(xi, y))
        faces.append(s.S)
    e, e0 = mesh.element_dofs(q), mesh.e0
    beams = mesh.beam_elements
    ev = mesh.element_dofs(v) if v is not None else None

    def place(S_faces: list[np.ndarray], dofs: np.ndarray) -> np.ndarray:
        cols = [_per_station(np.einsum("eqi,eic->eqc", S, dofs), beams) for S in S_faces]
        return np.stack(cols, axis=1).reshape(-1, 2)  # column-major: bottom, top

    points = place(faces, e)
    reference = place(faces, e0)
    data: dict[str, np.ndarray] = {
        "displacement": points - reference,
        "velocity": place(faces, ev) if ev is not None else np.zeros_like(points),
    }
    model = problem.model
    if isinstance(model, StructuralModel):
        for name, values in model.strains_at(e, xi).items():
            data[name] = np.repeat(_per_station(values, beams), 2)
    elif isinstance(model, ContinuumModel):
        per_face = [model.strains_at(e, xi, np.full_like(xi, y)) for y in (-0.5 * h, 0.5 * h)]
        for name in per_face[0]:
            data[name] = np.stack([_per_station(f[name], beams) for f in per_face], axis=1).reshape(-1)
    return Body(points=points, quads=body_topology(beams, samples), point_data=data)


def control_polygon(problem: Problem, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Control points of every element net ``(6 n, 2)`` and the polygon's line segments.

    Each element contributes the axis polygon ``P1-P2-P3-P5`` and the two director
    legs ``P1-P0`` and ``P5-P4`` (points are repeated per element).
    """
    nets = problem.mesh.nets(q).reshape(-1, 2)
    base = 6 * np.arange(problem.mesh.n_elements)[:, None]
    local = np.array([[1, 2], [2, 3], [3, 5], [1, 0], [5, 4]])
    lines = (base[:, None, :] + local[None]).reshape(-1, 2)
    return nets, lines
