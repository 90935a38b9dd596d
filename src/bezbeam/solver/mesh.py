"""A beam mesh: element kind, DOF map and reference configuration."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from ..isogeo import (
    GeometryError,
    ReferenceMesh,
    ancf_gather,
    ancf_to_nets,
    bezier_gather,
    bezier_pick,
    element_maps_inverse,
    nets_to_ancf,
)
from ..vocabulary import ELEMENTS
from .assembly import Assembler
from .shapes import Shapes, shapes

NODE_PARTS = ("position", "tangent", "director")

DIRECTOR_SHRINK_LIMIT = 0.25
"""A director shrinking mid-element below this fraction of its ends' length (a bend of
about 2.6 rad between them) is near the element's kinematic limit (:meth:`BeamMesh.director_shrink`)."""


@dataclass(frozen=True, eq=False)
class BeamMesh:
    """One beam, or several (``beams``), discretised with ``element`` (``"bezier"`` or ``"ancf"``).

    Attributes
    ----------
    element, continuity
        Element kind and inter-element continuity (ANCF is always C1).
    lengths
        ``(n,)`` element lengths.
    E
        Sparse ``(12 n, ndof)`` map from global DOFs to element DOFs in the element's basis.
    q0
        Global DOFs of the reference configuration.
    e0
        ``(n, 6, 2)`` reference element DOFs (element basis).
    beams
        Elements of each beam; DOFs and nodes are numbered beam by beam.
    """

    element: str
    continuity: str
    lengths: np.ndarray
    E: sp.csr_matrix
    q0: np.ndarray
    e0: np.ndarray
    beams: tuple[int, ...] = ()

    @property
    def beam_elements(self) -> tuple[int, ...]:
        return self.beams or (self.n_elements,)

    @property
    def n_nodes(self) -> int:
        return self.n_elements + len(self.beam_elements)

    def _locate(self, node: int) -> tuple[int, int, int, int]:
        """Beam, local node, first element and first DOF of global node ``node``."""
        if not -self.n_nodes <= node < self.n_nodes:
            raise GeometryError(f"node {node} is not in a mesh of {self.n_nodes} nodes")
        node %= self.n_nodes
        first_node, first_element, first_dof = self._starts
        b = int(np.searchsorted(first_node, node, side="right") - 1)
        return b, node - int(first_node[b]), int(first_element[b]), int(first_dof[b])

    @cached_property
    def _starts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """First node, element and DOF of every beam."""
        n = np.asarray(self.beam_elements)
        dofs = 6 * (n + 1) if self.continuity == "C1" else 8 * n + 4
        return (
            np.r_[0, np.cumsum(n + 1)[:-1]],
            np.r_[0, np.cumsum(n)[:-1]],
            np.r_[0, np.cumsum(dofs)[:-1]],
        )

    @property
    def n_elements(self) -> int:
        return len(self.lengths)

    @property
    def ndof(self) -> int:
        return self.E.shape[1]

    @cached_property
    def point_pairs(self) -> np.ndarray:
        """``(ndof // 2,)``: whether each coordinate pair ``q[2 j: 2 j + 2]`` is a point
        (it moves with a translation: every Bézier control point, the ANCF position) or
        a vector (the ANCF gradients ``r_x``, ``r_y``, which only turn)."""
        if self.element == "bezier":
            return np.ones(self.ndof // 2, dtype=bool)
        return np.arange(self.ndof // 2) % 3 == 0

    @cached_property
    def assembler(self) -> Assembler:
        return Assembler(self.E)

    def shapes(self, xi: np.ndarray, y: np.ndarray) -> Shapes:
        """Shape functions of this mesh's element at ``(xi, y)``, every element."""
        return shapes(self.element, xi, y, self.lengths)

    @cached_property
    def _director_shapes(self) -> np.ndarray:
        """``Sy`` at every element's start, middle and end, ``(n, 3, 6)``."""
        return self.shapes(np.array([0.0, 0.5, 1.0]), np.zeros(3)).Sy

    def director_shrink(self, q: np.ndarray) -> np.ndarray:
        """Per element, the length of its director ``r_y`` mid-element over the mean of
        its ends' (1 when straight). The director is linear between the element's ends,
        so two end directors of equal length bent apart by ``bend`` give
        ``cos(bend / 2)``: it vanishes at a bend of pi, the element's kinematic limit.
        ``q`` ``(m, ndof)``: ``(m, n)``, a row per state (the same up to round-off)."""
        if q.ndim == 2:
            dofs = (self.assembler.E @ q[:, : self.ndof].T).reshape(self.n_elements, 6, 2, len(q))
            size = np.linalg.norm(np.einsum("eqi,eicm->meqc", self._director_shapes, dofs), axis=-1)
            return size[..., 1] / np.maximum(0.5 * (size[..., 0] + size[..., 2]), 1e-300)
        size = np.linalg.norm(np.einsum("eqi,eic->eqc", self._director_shapes, self.element_dofs(q)), axis=-1)
        return size[:, 1] / np.maximum(0.5 * (size[:, 0] + size[:, 2]), 1e-300)

    def element_dofs(self, q: np.ndarray) -> np.ndarray:
        """Element DOFs ``(n, 6, 2)`` of a global vector (a longer one, with rigid bodies'
        coordinates after the beam DOFs, is read up to :attr:`ndof`)."""
        return self.assembler.gather(q[: self.ndof])

    @cached_property
    def nets_map(self) -> sp.csr_matrix:
        """Sparse map from global DOFs to the stacked Bézier control nets (``12 n``)."""
        if self.element == "bezier":
            return self.E
        blocks, start = [], 0
        for n in self.beam_elements:
            blocks.append(ancf_to_nets(self.lengths[start : start + n]))
            start += n
        return sp.block_diag(blocks, format="csr")

    def nets(self, q: np.ndarray) -> np.ndarray:
        """Bézier control nets ``(n, 6, 2)`` of a global vector (either element kind; a
        longer one is read up to :attr:`ndof`)."""
        return (self.nets_map @ q[: self.ndof]).reshape(-1, 6, 2)

    def point_basis(
        self, element: int, xi: float, y: float = 0.0
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The global DOFs a point ``(xi, y)`` of ``element`` depends on, and the dense
        ``(2, k)`` maps from them to ``r``, ``r_x`` and ``r_y`` (keys ``"S"``, ``"Sx"``,
        ``"Sy"``): the small pieces of :meth:`point_operator`, for building many rows."""
        E = self.E
        lo, hi = E.indptr[12 * element], E.indptr[12 * element + 12]
        rows = np.repeat(np.arange(12), np.diff(E.indptr[12 * element : 12 * element + 13]))
        cols, where = np.unique(E.indices[lo:hi], return_inverse=True)
        block = np.zeros((12, len(cols)))
        np.add.at(block, (rows, where), E.data[lo:hi])
        sh = shapes(self.element, np.array([xi]), np.array([y]), self.lengths[element : element + 1])
        per_point = block.reshape(6, 2, len(cols))  # kron(row, I2) @ block, without the kron
        return cols, {f: np.einsum("i,ick->ck", getattr(sh, f)[0, 0], per_point) for f in ("S", "Sx", "Sy")}

    def point_operator(self, element: int, xi: float, field: str = "S", y: float = 0.0) -> sp.csr_matrix:
        """Sparse ``(2, ndof)`` map from global DOFs to ``r`` (``field="S"``), ``r_x``
        (``"Sx"``) or ``r_y`` (``"Sy"``) at ``(xi, y)`` of ``element``."""
        cols, maps = self.point_basis(element, xi, y)
        k = len(cols)
        return sp.csr_matrix((maps[field].ravel(), np.tile(cols, 2), [0, k, 2 * k]), shape=(2, self.ndof))

    def node_location(self, node: int) -> tuple[int, float]:
        """Element and ``xi`` at which node ``node`` sits (the element to its right, or the
        last of its beam)."""
        b, k, first, _ = self._locate(node)
        n = self.beam_elements[b]
        return (first + k, 0.0) if k < n else (first + n - 1, 1.0)

    def node_dofs(self, node: int, parts: tuple[str, ...] = NODE_PARTS) -> np.ndarray:
        """Global DOF indices that hold ``parts`` of node ``node``.

        ``position`` fixes ``r``, ``director`` fixes ``r_y`` (given the position),
        ``tangent`` fixes ``r_x`` (for C0 Bézier: the handles of both adjacent elements).
        """
        b, node, _, start = self._locate(node)
        n = self.beam_elements[b]
        out: list[int] = []
        if self.continuity == "C1":  # ANCF [r, r_x, r_y], Bézier [pos, handle, director]
            offset = {"position": 0, "tangent": 2, "director": 4}
            for part in parts:
                out += [6 * node + offset[part], 6 * node + offset[part] + 1]
        else:
            for part in parts:
                if part == "position":
                    out += [8 * node, 8 * node + 1]
                elif part == "director":
                    out += [8 * node + 2, 8 * node + 3]
                elif part == "tangent":
                    if node < n:
                        out += [8 * node + 4, 8 * node + 5]
                    if node > 0:
                        out += [8 * (node - 1) + 6, 8 * (node - 1) + 7]
        return start + np.array(out, dtype=int)


def build_mesh(reference: ReferenceMesh, element: str = "bezier") -> BeamMesh:
    """Discretise a reference mesh (one beam or several) with the chosen element; the maps
    of all beams are built at once (a drawing may have hundreds)."""
    if element not in ELEMENTS:
        raise GeometryError(f"unknown element {element!r}; use one of {ELEMENTS}")
    l = reference.lengths
    beams = reference.beam_elements
    if element == "ancf":
        if reference.continuity != "C1":
            raise GeometryError("the ANCF element is C1 only; C0 needs element = 'bezier'")
        q0 = np.concatenate(
            [nets_to_ancf(reference.beam(b).nets, reference.beam(b).lengths) for b in range(len(beams))]
        )
        E = ancf_gather(len(l), beams)
        tinv = element_maps_inverse(l)
        e0 = np.einsum("eij,ej->ei", tinv, reference.nets.reshape(-1, 12)).reshape(-1, 6, 2)
    else:
        E = bezier_gather(l, reference.continuity, beams)
        q0 = bezier_pick(l, reference.continuity, beams) @ reference.nets.reshape(-1)
        e0 = reference.nets.copy()
    return BeamMesh(
        element=element,
        continuity=reference.continuity,
        lengths=l.copy(),
        E=E,
        q0=q0,
        e0=e0,
        beams=reference.beams if len(beams) > 1 else (),
    )
