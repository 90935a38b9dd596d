"""How the curves of a drawing touch: snapped ends, duplicates, chains and loops.

The input is a list of :class:`Piece`: smooth runs of planar cubic segments, each from
one entity of the file (a curve split at its corners gives several). Then:

* :func:`snap` groups piece ends closer than the tolerance into nodes (a k-d tree, so
  thousands of entities cost little) and moves the ends onto their node;
* :func:`duplicates` finds pieces that lie on another piece with the same end nodes
  (a line drawn twice, the coincident edges a projection of a 3D part makes);
* :func:`chain_pieces` strings the pieces into chains through every node where exactly two
  ends meet: through smooth joins always, through corners where kinks are allowed
  (continuity C0) and the turn is at most ``kink_limit``; elsewhere (free ends,
  branches, sharper corners) a chain ends, and the scenario joins the chains there;
* :func:`loops` groups the chains into connected sets (the outline, each hole, ...).

Axis convention: a piece's segments are ``(n, 4, 2)``; a node is an index into the
node positions ``(m, 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...isogeo import sets
from ...isogeo.fit import closest_on_cubic, distance_to_cubic
from ...isogeo.vec import cross2, dot2


@dataclass(frozen=True, eq=False)
class Piece:
    """A smooth run of cubic segments ``(n, 4, 2)`` from the entity ``source``."""

    name: str
    source: str
    entity: str
    degree: int
    segments: np.ndarray
    exact: bool
    deviation: float


@dataclass(frozen=True)
class Chain:
    """Pieces end to start: ``(piece index, reversed)``; ``kinks`` corners inside it."""

    pieces: tuple[tuple[int, bool], ...]
    start: int
    end: int
    kinks: int

    @property
    def closed(self) -> bool:
        return self.start == self.end


def oriented(piece: Piece, reverse: bool) -> np.ndarray:
    """The piece's segments, traversed the other way when ``reverse``."""
    return piece.segments[::-1, ::-1] if reverse else piece.segments


def _tangent_out(segments: np.ndarray) -> np.ndarray:
    """Direction leaving the start of a chain of segments (first non-degenerate handle)."""
    s = segments[0]
    for k in (1, 2, 3):
        d = s[k] - s[0]
        if np.any(d != 0):
            return d
    return np.zeros(2)


def turn(into: np.ndarray, out_of: np.ndarray) -> float:
    """The angle (radians, 0 = straight on) from arriving along the end of ``into`` to
    leaving along the start of ``out_of``."""
    a = -_tangent_out(into[::-1, ::-1])
    b = _tangent_out(out_of)
    return float(abs(np.arctan2(cross2(a, b), dot2(a, b))))


def snap(pieces: list[Piece], tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Group the piece ends closer than ``tol`` (transitively) into nodes, and move every
    end onto its node (the mean of its ends), in place.

    Returns ``ends (n_pieces, 2)`` (start and end node of every piece) and the node
    positions ``(n_nodes, 2)``.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pts = np.array([[p.segments[0, 0], p.segments[-1, 3]] for p in pieces]).reshape(-1, 2)
    pairs = cKDTree(pts).query_pairs(tol, output_type="ndarray")
    graph = sp.csr_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts)))
    _, label = connected_components(graph, directed=False)
    # nodes numbered in order of first appearance
    _, first = np.unique(label, return_index=True)
    rank = np.empty(len(first), dtype=int)
    rank[np.argsort(first)] = np.arange(len(first))
    node = rank[label]
    counts = np.bincount(node)
    positions = np.zeros((len(first), 2))
    np.add.at(positions, node, pts)
    positions /= counts[:, None]
    for i, p in enumerate(pieces):
        p.segments[0, 0] = positions[node[2 * i]]
        p.segments[-1, 3] = positions[node[2 * i + 1]]
    return node.reshape(-1, 2), positions


def split_at_nodes(pieces: list[Piece], nodes: np.ndarray, tol: float) -> list[Piece]:
    """Pieces split where a node (another piece's end) lies on them: at an interior
    segment end, or inside a segment (a T-junction, the segment cut there exactly), so
    that curves that touch there meet at a node."""
    from scipy.spatial import cKDTree

    from ...isogeo.bezier import sub_segment

    if not len(nodes):
        return pieces
    tree = cKDTree(nodes)
    segs = np.concatenate([p.segments for p in pieces])
    lo, hi = segs.min(axis=1), segs.max(axis=1)
    near_all = tree.query_ball_point(0.5 * (lo + hi), 0.5 * np.linalg.norm(hi - lo, axis=1) + tol)
    first = np.r_[0, np.cumsum([len(p.segments) for p in pieces])[:-1]]
    out: list[Piece] = []
    for i, p in enumerate(pieces):
        cuts: list[tuple[int, float]] = []  # (segment, parameter) where to cut
        for k, seg in enumerate(p.segments):
            found = near_all[first[i] + k]
            if not found:
                continue
            near = nodes[found]
            near = near[np.all((near >= lo[first[i] + k] - tol) & (near <= hi[first[i] + k] + tol), axis=1)]
            if not len(near):
                continue
            u, d = closest_on_cubic(seg, near)
            length = float(np.linalg.norm(seg[3] - seg[0])) or float(np.ptp(seg, axis=0).max())
            for uk in sets.unique(u[d <= tol]):
                ends = (uk <= 0 or uk >= 1) or min(uk, 1 - uk) * length <= tol
                if ends and (0 < k or uk > 0.5) and (k < len(p.segments) - 1 or uk < 0.5):
                    cuts.append((k, 0.0 if uk < 0.5 else 1.0))  # an interior segment end
                elif not ends:
                    cuts.append((k, float(uk)))
        if not cuts:
            out.append(p)
            continue
        # interior segment ends become "before segment k"; inner parameters cut a segment
        before = {k + 1 if u == 1.0 else k for k, u in cuts if u in (0.0, 1.0)}
        inner: dict[int, list[float]] = {}
        for k, cut in cuts:
            if 0.0 < cut < 1.0:
                inner.setdefault(k, []).append(cut)
        runs: list[list[np.ndarray]] = [[]]
        for k, seg in enumerate(p.segments):
            if k in before and runs[-1]:
                runs.append([])
            bounds = [0.0, *sorted(set(inner.get(k, []))), 1.0]
            for i, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
                if i:
                    runs.append([])
                runs[-1].append(seg if (a, b) == (0.0, 1.0) else sub_segment(seg, a, b))
        runs = [r for r in runs if r]
        if len(runs) == 1:
            out.append(p)
            continue
        for j, r in enumerate(runs):
            out.append(
                Piece(f"{p.name}/{j + 1}", p.source, p.entity, p.degree, np.array(r), p.exact, p.deviation)
            )
    return out


def collapse(
    pieces: list[Piece], ends: np.ndarray, nodes: np.ndarray, limit: float
) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Pieces no longer than ``limit`` (slivers that T-junctions and near-misses leave)
    shrunk to a point: their end nodes merged (at the mean), the pieces dropped; every
    other piece's ends moved onto the merged nodes, in place. Returns the new ends, the
    node positions and the dropped pieces."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    length = np.array([np.linalg.norm(np.diff(p.segments[:, [0, 3]], axis=1), axis=-1).sum() for p in pieces])
    tiny = np.nonzero(length <= limit)[0]
    if not len(tiny):
        return ends, nodes, []
    a, b = ends[tiny, 0], ends[tiny, 1]
    graph = sp.csr_matrix((np.ones(len(tiny)), (a, b)), shape=(len(nodes), len(nodes)))
    _, label = connected_components(graph, directed=False)
    merged = np.zeros((label.max() + 1, 2))
    np.add.at(merged, label, nodes)
    merged /= np.bincount(label)[:, None]
    new_ends = label[ends]
    for i, p in enumerate(pieces):
        p.segments[0, 0] = merged[new_ends[i, 0]]
        p.segments[-1, 3] = merged[new_ends[i, 1]]
    return new_ends, merged, [int(i) for i in tiny]


def duplicates(pieces: list[Piece], ends: np.ndarray, tol: float) -> list[int]:
    """Indices of pieces that lie on an earlier piece with the same end nodes (within
    ``tol``, both ways: one is not merely a part of the other); rows of ``-1`` (pieces
    already dropped) are left out."""
    by_nodes: dict[tuple[int, int], list[int]] = {}
    for i, (a, b) in enumerate(ends.tolist()):
        if a < 0:
            continue
        by_nodes.setdefault((min(a, b), max(a, b)), []).append(i)
    t = np.linspace(0.0, 1.0, 5)[:, None, None]
    drop: list[int] = []
    for group in by_nodes.values():
        kept: list[int] = []
        for i in group:
            if any(_on(pieces[i], pieces[j], t, tol) and _on(pieces[j], pieces[i], t, tol) for j in kept):
                drop.append(i)
            else:
                kept.append(i)
    return sorted(drop)


def _on(a: Piece, b: Piece, t: np.ndarray, tol: float) -> bool:
    """Every sample of ``a`` within ``tol`` of ``b``."""
    s = a.segments
    pts = (
        (1 - t) ** 3 * s[:, 0]
        + 3 * t * (1 - t) ** 2 * s[:, 1]
        + 3 * t**2 * (1 - t) * s[:, 2]
        + t**3 * s[:, 3]
    )
    pts = pts.reshape(-1, 2)
    d = np.min([distance_to_cubic(seg, pts) for seg in b.segments], axis=0)
    return bool(d.max() <= tol)


def chain_pieces(
    pieces: list[Piece],
    ends: np.ndarray,
    n_nodes: int,
    kinks: bool,
    angle_tol: float = 1e-6,
    kink_limit: float = np.radians(120.0),
) -> list[Chain]:
    """String the pieces into chains (see the module doc); pieces already excluded are
    those whose ``ends`` row is ``-1``."""
    at: list[list[tuple[int, int]]] = [[] for _ in range(n_nodes)]  # (piece, 0 start / 1 end)
    for i, (a, b) in enumerate(ends.tolist()):
        if a >= 0:
            at[a].append((i, 0))
            at[b].append((i, 1))

    def through(node: int) -> tuple[bool, bool]:
        """Whether a chain passes through ``node``, and whether it makes a kink there."""
        if len(at[node]) != 2:
            return False, False
        (i, ei), (j, ej) = at[node]
        into = oriented(pieces[i], ei == 0)  # arrives at the node
        out_of = oriented(pieces[j], ej == 1)  # leaves it
        angle = turn(into, out_of)
        if angle <= angle_tol:
            return True, False
        return (kinks and angle <= kink_limit), True

    passes = [through(v) for v in range(n_nodes)]
    used = np.zeros(len(pieces), dtype=bool)
    used[ends[:, 0] < 0] = True

    def tail(i: int, rev: bool) -> int:
        return int(ends[i, 0] if rev else ends[i, 1])

    def head(i: int, rev: bool) -> int:
        return int(ends[i, 1] if rev else ends[i, 0])

    out: list[Chain] = []
    for first in range(len(pieces)):  # in file order, each piece keeps its direction
        if used[first]:
            continue
        used[first] = True
        path = [(first, False)]
        node = tail(first, False)
        while passes[node][0]:  # forward
            nxt = [e for e in at[node] if not used[e[0]]]
            if not nxt:
                break
            path.append((nxt[0][0], nxt[0][1] == 1))
            used[nxt[0][0]] = True
            node = tail(*path[-1])
        end = node
        node = head(first, False)
        while passes[node][0]:  # backward
            prev = [e for e in at[node] if not used[e[0]]]
            if not prev:
                break
            path.insert(0, (prev[0][0], prev[0][1] == 0))
            used[prev[0][0]] = True
            node = head(*path[0])
        start = node
        if start == end and not passes[start][1]:  # a loop: its seam at a corner, if it has one
            corners = [j for j in range(1, len(path)) if passes[head(*path[j])][1]]
            if corners:
                path = path[corners[0] :] + path[: corners[0]]
                start = end = head(*path[0])
        kinked = sum(passes[head(*path[j])][1] for j in range(1, len(path)))
        out.append(Chain(tuple(path), start, end, int(kinked)))
    return out


def _normal(segment: np.ndarray, end: int) -> np.ndarray:
    """Unit normal (tangent turned +90 degrees) at the start (0) or end (1) of a segment."""
    d = _tangent_out(segment[None]) if end == 0 else -_tangent_out(segment[None, ::-1])
    n = np.array([-d[1], d[0]])
    return n / (np.linalg.norm(n) or 1.0)


def limit_director_turn(
    pieces: list[Piece], chains: list[Chain], ends: np.ndarray, limit: float = np.radians(120.0)
) -> list[Chain]:
    """Chains cut at kinks where a segment's cross-section would turn by more than
    ``limit`` between its ends. At a kink the C0 beam's director is the mean of the two
    normals; on a segment between two such kinks (a cusped outline) it could turn by
    half a turn and vanish in between: the chain ends at the sharper kink instead, and
    the chains are joined there."""
    out: list[Chain] = []
    todo = list(chains)
    while todo:
        ch = todo.pop(0)
        if not ch.kinks:
            out.append(ch)
            continue
        segs = np.concatenate([oriented(pieces[i], rev) for i, rev in ch.pieces])
        first = np.cumsum([0] + [len(pieces[i].segments) for i, _ in ch.pieces])  # piece starts
        starts = np.array([_normal(x, 0) for x in segs])
        stops = np.array([_normal(x, 1) for x in segs])
        kink = np.zeros(len(segs) + 1)
        for k in first[1:-1]:
            kink[k] = turn(segs[k - 1 : k], segs[k : k + 1])
        directors = np.concatenate([starts[:1], stops[:-1] + starts[1:], stops[-1:]])
        directors[1:-1][kink[1:-1] <= 1e-6] = starts[1:][kink[1:-1] <= 1e-6]
        directors /= np.linalg.norm(directors, axis=1, keepdims=True).clip(1e-300)
        swing = np.arccos(np.clip(np.einsum("ij,ij->i", directors[:-1], directors[1:]), -1.0, 1.0))
        bad = np.nonzero(swing > limit)[0]
        if not len(bad):
            out.append(ch)
            continue
        k = int(bad[0])
        boundary = k if kink[k] >= kink[k + 1] else k + 1  # the sharper kink at its ends
        cut = int(np.searchsorted(first, boundary))
        if not 0 < cut < len(ch.pieces) or kink[boundary] <= 1e-6:
            out.append(ch)  # no kink to cut at (a smooth segment turning that much)
            continue
        i, rev = ch.pieces[cut]
        node = int(ends[i, 1] if rev else ends[i, 0])
        # two shorter chains (a loop too: cut at its seam and here), so this ends
        todo.insert(0, _count_kinks(pieces, Chain(ch.pieces[cut:], node, ch.end, 0)))
        todo.insert(0, _count_kinks(pieces, Chain(ch.pieces[:cut], ch.start, node, 0)))
    return out


def _count_kinks(pieces: list[Piece], ch: Chain, angle_tol: float = 1e-6) -> Chain:
    segs = [oriented(pieces[i], rev) for i, rev in ch.pieces]
    k = sum(turn(segs[j - 1], segs[j]) > angle_tol for j in range(1, len(segs)))
    return Chain(ch.pieces, ch.start, ch.end, int(k))


def loops(chains: list[Chain]) -> np.ndarray:
    """The connected set (0, 1, ...) of every chain: chains that share a node belong together."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    if not chains:
        return np.zeros(0, dtype=int)
    nodes = np.array([[c.start, c.end] for c in chains])
    n = int(nodes.max()) + 1
    k = len(chains)
    rows = np.r_[np.arange(k), np.arange(k)]
    graph = sp.csr_matrix((np.ones(2 * k), (rows, k + nodes.T.reshape(-1))), shape=(k + n, k + n))
    _, label = connected_components(graph, directed=False)
    _, first = np.unique(label[:k], return_index=True)
    rank = {int(label[i]): r for r, i in enumerate(sorted(first))}
    return np.array([rank[int(x)] for x in label[:k]])
