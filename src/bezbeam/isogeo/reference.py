"""Reference configuration of a beam along a chain of cubic segments.

A cubic piece ``Q0..Q3`` of element length ``l`` becomes the net
``P1=Q0, P2=Q1, P3=Q2, P5=Q3, P0=Q0+l n(0), P4=Q3+l n(1)`` with ``n`` the unit
normal, so the reference director ``r_y`` is the unit normal at both nodes.

Element length ``l`` is the scale of the element coordinate ``x = t l`` (``t`` the
Bézier parameter). For ``C0`` nets it is the arc length of the piece. For ``C1``
(and ANCF) the tangent ``r_x = Q'(t)/l`` must be continuous at every node, so the
lengths follow the parametrisation: within one segment ``l`` is proportional to the
parameter span; across a smooth junction the ratio of neighbouring lengths equals
the ratio of the parametric speeds. The lengths are then scaled so they add up to
the arc length of the chain. For a straight line with evenly spaced handles (and
any uniform-speed curve) this is exactly the arc length of each element.
Strains never depend on this choice: they are measured through ``J0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError
from . import bezier
from .transform import element_maps_inverse_scalar, element_maps_scalar, nets_to_ancf
from .vec import cross2, dot2


@dataclass(frozen=True)
class ReferenceMesh:
    """The reference of one beam, or of several (``beams``): element nets and lengths.

    Attributes
    ----------
    nets
        ``(n, 6, 2)`` Bézier control points ``P0..P5`` of every element.
    lengths
        ``(n,)`` element lengths ``l_e``.
    continuity
        ``"C1"`` or ``"C0"``.
    pieces
        ``(n, 4, 2)`` the cubic axis of every element.
    beams
        Elements of each beam, in order (empty: one beam). Nodes are numbered beam by
        beam, ``n_b + 1`` per beam, so two beams that meet have a node each there.
    """

    nets: np.ndarray
    lengths: np.ndarray
    continuity: str
    pieces: np.ndarray
    beams: tuple[int, ...] = ()

    @property
    def n_elements(self) -> int:
        return len(self.lengths)

    @property
    def beam_elements(self) -> tuple[int, ...]:
        """Elements of each beam."""
        return self.beams or (self.n_elements,)

    @property
    def node_positions(self) -> np.ndarray:
        """Reference position of every node ``(n_nodes, 2)``, beam by beam."""
        out, start = [], 0
        for n in self.beam_elements:
            out += [self.pieces[start : start + n, 0], self.pieces[start + n - 1 : start + n, 3]]
            start += n
        return np.concatenate(out)

    def nearest_node(self, point: np.ndarray | tuple[float, float] | str) -> int:
        """Index of the node at ``"start"`` (first beam), ``"end"`` (last beam) or nearest
        to ``[x, y]``."""
        n_nodes = self.n_elements + len(self.beam_elements)
        if isinstance(point, str):
            return 0 if point == "start" else n_nodes - 1
        return int(np.argmin(np.linalg.norm(self.node_positions - np.asarray(point, float), axis=1)))

    def beam(self, index: int) -> ReferenceMesh:
        """The reference of beam ``index`` alone."""
        counts = self.beam_elements
        a = sum(counts[:index])
        b = a + counts[index]
        return ReferenceMesh(self.nets[a:b], self.lengths[a:b], self.continuity, self.pieces[a:b])

    def ancf(self) -> np.ndarray:
        """ANCF mesh vector of the reference (C1 only)."""
        return nets_to_ancf(self.nets, self.lengths)


def _norms(v: np.ndarray) -> np.ndarray:
    """``np.linalg.norm`` of every row of ``v`` ``(n, 2)`` as of each row alone, bit for
    bit: the square root of the row's dot product with itself (numpy's matmul makes the
    same dot per row; ``norm(v, axis=-1)`` sums the squares otherwise)."""
    return np.sqrt((v[:, None, :] @ v[:, :, None])[:, 0, 0])


def reference_mesh(pieces: np.ndarray, continuity: str = "C1", angle_tol: float = 1e-6) -> ReferenceMesh:
    """Reference nets of a chain of cubic pieces (each piece one element, end to start).

    Parameters
    ----------
    pieces
        ``(n, 4, 2)`` cubic control points; piece ``e`` ends where piece ``e+1`` starts.
    continuity
        ``"C1"``: tangents must be continuous (raises at a corner); ``"C0"``: corners
        allowed, the shared director at a corner is the mean of both normals.
    angle_tol
        Largest tangent-direction jump (radians) still counted as smooth.
    """
    pieces = np.asarray(pieces, dtype=float)
    n = len(pieces)
    gaps = np.linalg.norm(pieces[1:, 0] - pieces[:-1, 3], axis=-1)
    scale = max(float(np.abs(pieces).max()), 1e-300)
    if np.any(gaps > 1e-12 * scale):
        k = int(np.argmax(gaps))
        raise GeometryError(f"pieces {k} and {k + 1} do not meet (gap {gaps[k]:.3g})")
    arc = bezier.chain_lengths(pieces)
    if np.any(arc <= 0):
        raise GeometryError(f"element {int(np.argmin(arc))} has zero length")
    # Every piece at once; each row is the per-piece scalar function's, bit for bit
    # (tests/test_build_batched.py holds the per-piece loop as the reference).
    n_start, n_end = bezier.unit_normals(pieces, 0.0), bezier.unit_normals(pieces, 1.0)
    # Tangent-direction jump at every interior node.
    jump = np.abs(np.arctan2(cross2(n_end[:-1], n_start[1:]), dot2(n_end[:-1], n_start[1:])))

    if continuity == "C1":
        corners = np.where(jump > angle_tol)[0]
        if corners.size:
            k = int(corners[0])
            raise GeometryError(
                f"corner at node {k + 1} ({np.degrees(jump[k]):.3g} degrees): a C1 beam needs a"
                " smooth curve; split it into beams joined there, or use continuity C0"
            )
        out_speed = _norms(bezier.evaluate_each(pieces[:-1], 1.0, 1))
        in_speed = _norms(bezier.evaluate_each(pieces[1:], 0.0, 1))
        smooth = (out_speed > 0) & (in_speed > 0)
        ratio = np.where(smooth, in_speed / np.where(smooth, out_speed, 1.0), arc[1:] / arc[:-1])
        lengths = np.ones(n)
        lengths[1:] = np.cumprod(ratio)  # (sequential: lengths[e + 1] = lengths[e] * ratio[e])
        lengths *= arc.sum() / lengths.sum()
    elif continuity == "C0":
        lengths = arc.copy()
    else:
        raise GeometryError(f"unknown continuity {continuity!r}; use 'C1' or 'C0'")

    directors = np.empty((n + 1, 2))
    directors[0], directors[n] = n_start[0], n_end[-1]
    mean = n_end[:-1] + n_start[1:]
    directors[1:n] = mean / _norms(mean)[:, None]
    nets = np.empty((n, 6, 2))
    nets[:, 1:4] = pieces[:, 0:3]
    nets[:, 5] = pieces[:, 3]
    nets[:, 0] = pieces[:, 0] + lengths[:, None] * directors[:-1]
    nets[:, 4] = pieces[:, 3] + lengths[:, None] * directors[1:]
    if continuity == "C1":
        # Average the two sides' nodal values (equal to round-off for a smooth curve).
        e = np.einsum("eij,ejc->eic", element_maps_inverse_scalar(lengths), nets)
        nodes = np.concatenate([e[:1, :3], 0.5 * (e[1:, :3] + e[:-1, 3:]), e[-1:, 3:]])
        T = element_maps_scalar(lengths)
        nets = np.einsum("eij,ejc->eic", T, np.concatenate([nodes[:-1], nodes[1:]], axis=1))
        pieces = nets[:, [1, 2, 3, 5]]
    return ReferenceMesh(nets=nets, lengths=lengths, continuity=continuity, pieces=pieces)


def mesh_chain(
    chain: np.ndarray,
    elements: int | None = None,
    max_length: float | None = None,
    continuity: str = "C1",
) -> ReferenceMesh:
    """Split a chain of cubic segments into elements and build its reference mesh."""
    pieces, _ = bezier.split_chain(chain, elements=elements, max_length=max_length)
    return reference_mesh(pieces, continuity=continuity)


def join_beams(references: list[ReferenceMesh]) -> ReferenceMesh:
    """Several beams' references as one (nodes numbered beam by beam)."""
    if len({r.continuity for r in references}) != 1:
        raise GeometryError("all beams need the same continuity")
    return ReferenceMesh(
        nets=np.concatenate([r.nets for r in references]),
        lengths=np.concatenate([r.lengths for r in references]),
        continuity=references[0].continuity,
        pieces=np.concatenate([r.pieces for r in references]),
        beams=tuple(n for r in references for n in r.beam_elements),
    )


def mesh_chains(
    chains: list[np.ndarray],
    elements: int | None = None,
    max_length: float | None = None,
    continuity: str = "C1",
) -> ReferenceMesh:
    """Several chains as beams: ``elements`` spread by arc length over all of them."""
    lengths = [bezier.chain_lengths(c) for c in chains]
    counts = bezier.allocate_elements(np.concatenate(lengths), elements, max_length)
    refs, start = [], 0
    for chain, seg_lengths in zip(chains, lengths):
        n = int(counts[start : start + len(seg_lengths)].sum())
        start += len(seg_lengths)
        refs.append(
            mesh_chain(chain, elements=n, continuity=continuity)
            if max_length is None
            else mesh_chain(chain, max_length=max_length, continuity=continuity)
        )
    return join_beams(refs)
