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


class BodySampler:
    """:func:`sample_body` of one problem at ``samples`` stations per element, with what
    does not change from state to state made once: the faces' shape values, the reference
    points, the quads (a VTK series samples the body at every output step)."""

    def __init__(self, problem: Problem, samples: int = 8) -> None:
        mesh = problem.mesh
        h = problem.section.height
        self.problem, self.xi = problem, stations(samples)
        self.faces = [mesh.shapes(self.xi, np.full_like(self.xi, y)).S for y in (-0.5 * h, 0.5 * h)]
        self.beams = mesh.beam_elements
        self.reference = self._place(mesh.e0)
        self.quads = body_topology(self.beams, samples)

    def _place(self, dofs: np.ndarray) -> np.ndarray:
        cols = [_per_station(np.einsum("eqi,eic->eqc", S, dofs), self.beams) for S in self.faces]
        return np.stack(cols, axis=1).reshape(-1, 2)  # column-major: bottom, top

    def __call__(self, q: np.ndarray, v: np.ndarray | None = None) -> Body:
        problem, xi, beams = self.problem, self.xi, self.beams
        mesh, h = problem.mesh, problem.section.height
        e = mesh.element_dofs(q)
        points = self._place(e)
        data: dict[str, np.ndarray] = {
            "displacement": points - self.reference,
            "velocity": self._place(mesh.element_dofs(v)) if v is not None else np.zeros_like(points),
        }
        model = problem.model
        if isinstance(model, StructuralModel):
            for name, values in model.strains_at(e, xi).items():
                data[name] = np.repeat(_per_station(values, beams), 2)
        elif isinstance(model, ContinuumModel):
            per_face = [model.strains_at(e, xi, np.full_like(xi, y)) for y in (-0.5 * h, 0.5 * h)]
            for name in per_face[0]:
                data[name] = np.stack([_per_station(f[name], beams) for f in per_face], axis=1).reshape(-1)
        return Body(points=points, quads=self.quads, point_data=data)


def sample_body(problem: Problem, q: np.ndarray, v: np.ndarray | None = None, samples: int = 8) -> Body:
    """Points, quads and fields (displacement, velocity, strains) of the body at ``q``.

    Structural model: ``axial_strain``, ``shear_strain``, ``curvature`` (per station,
    the same on both faces). Continuum model: ``E11``, ``E22``, ``E12``, ``von_mises``
    at each face point. (Sampling many states of one problem: :class:`BodySampler`.)
    """
    return BodySampler(problem, samples)(q, v)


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
