"""The structural model's element forces on the compiled kernel."""

from __future__ import annotations

import numpy as np

from ...elastic import StructuralModel
from ...mesh import BeamMesh
from . import aot, kernels
from .kernels import ModelArrays, work
from .layout import element_dofs, element_vectors, model_unsupported


class CompiledModel:
    """The structural model's element forces on :func:`.kernels.structural_forces`.

    ``model`` holds the kernel's element and point arrays; ``dofs (n, 6, 2)`` the global
    DOF of every element DOF. ``vectors`` are the mesh's element vectors
    (:func:`.layout.element_vectors`) when the caller has them already.
    """

    def __init__(
        self, mesh: BeamMesh, model: object, vectors: tuple[np.ndarray, np.ndarray] | None = None
    ) -> None:
        reason = model_unsupported(model)
        if reason:
            raise ValueError(reason)
        assert isinstance(model, StructuralModel)
        index, G = element_vectors(mesh) if vectors is None else vectors
        ls = model.line_sets[0]
        xg = ls["x"]
        s = mesh.shapes(xg, 0.0 * xg)
        ends = mesh.shapes(np.array([0.0, 1.0]), np.zeros(2))
        elem = np.stack(
            [
                model.theta0,
                model.length0,
                model.dir2_0[:, 0],
                model.dir2_0[:, 1],
                *model.arc_p0,
                model.axial_local,
            ],
            axis=1,
        )
        n = mesh.n_elements
        self.model = ModelArrays(
            np.einsum("eqk,ekj->eqj", s.Sx, G),
            np.einsum("eqk,ekj->eqj", s.Sy, G),
            np.einsum("eqk,ekj->eqj", ends.Sy, G),
            np.ascontiguousarray(ls["ds"]),
            np.ascontiguousarray(ls["dv"]),
            np.broadcast_to(ls["gamma0"], (n, len(xg), 2)).copy(),
            np.ascontiguousarray(np.stack([ls["P2"], ls["P1"]])),
            np.ascontiguousarray(elem),
            np.array([model.D_line[0, 0], model.D_line[1, 1], model.EI, model.k_penalty, model.retardation]),
            bool(model.membrane_correction),
        )
        self.dofs = element_dofs(index)
        self.n_elements = n
        self.work = work(n)

    def forces(
        self, q: np.ndarray, tangent: bool = True, v: np.ndarray | None = None, rate_scale: float = 0.0
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """Energy, element forces ``(n, 12)`` and tangents ``(n, 12, 12)`` in the element
        vectors at ``q`` and velocities ``v`` (material damping; the material tangent
        times ``1 + tau rate_scale``), fresh arrays, for tests and diagnostics."""
        fe, Ke = np.zeros((self.n_elements, 12)), np.zeros((self.n_elements, 12, 12))
        evd = np.zeros_like(q[self.dofs]) if v is None else v[self.dofs]
        kmat = 1.0 + float(self.model.stiff[4]) * rate_scale
        energy = kernels.structural_forces(q[self.dofs], evd, self.model, tangent, kmat, fe, Ke)
        return float(energy), fe, Ke

    def energy(self, q: np.ndarray) -> float:
        """Strain energy at the global coordinates ``q``."""
        w = self.work
        # the exported kernel, the model as one named tuple: the ahead-of-time extension
        # checks an argument that is the last call's very tuple at no cost (the JIT's
        # dispatcher types its fields each call, about 1 us at 8 elements)
        return float(kernels.structural_forces(q[self.dofs], w.evd, self.model, False, 1.0, w.fe, w.Ke))

    def energies(self, qs: np.ndarray) -> list[float]:
        """Strain energies at the rows of ``qs`` (``(m, ndof)``), each :meth:`energy`'s: the
        kernel's arguments have the same types in every call (a row's element vectors are
        a fresh array of ``qs``' dtype), so the function they run is looked up once."""
        if not len(qs):
            return []
        w, dofs, model = self.work, self.dofs, self.model
        call = aot.resolve(kernels.structural_forces, qs[0][dofs], w.evd, model, False, 1.0, w.fe, w.Ke)
        return [float(call(q[dofs], w.evd, model, False, 1.0, w.fe, w.Ke)) for q in qs]
