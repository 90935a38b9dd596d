"""Connected components of a small undirected graph, without SciPy's csgraph.

``scipy.sparse.csgraph`` imports scipy.linalg and scipy.sparse.linalg: about 11 MB of
memory and 50 ms of every run's start-up (measured in a fresh process), for graphs of a
few hundred nodes (the constraints' rows and coordinates, the beams' ends).
"""

from __future__ import annotations

import numpy as np


def components(n: int, a: np.ndarray, b: np.ndarray) -> tuple[int, np.ndarray]:
    """The number of connected components of the graph on nodes ``0 .. n-1`` with the
    edges ``a[k] -- b[k]``, and each node's component.

    The labels are those of ``scipy.sparse.csgraph.connected_components(graph,
    directed=False)``: the components numbered in the order of their smallest node
    (``int32``). A union-find (union by size, path halving): linear in the nodes and
    edges up to the inverse Ackermann factor.
    """
    parent = list(range(n))
    size = [1] * n

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in zip(np.asarray(a).ravel().tolist(), np.asarray(b).ravel().tolist(), strict=True):
        ri, rj = find(int(i)), find(int(j))
        if ri != rj:
            if size[ri] < size[rj]:
                ri, rj = rj, ri
            parent[rj] = ri
            size[ri] += size[rj]
    roots = np.array([find(i) for i in range(n)], dtype=np.int64)
    # The first node of each root, in node order: the order of the smallest nodes.
    _, first, inverse = np.unique(roots, return_index=True, return_inverse=True)
    label = np.empty(len(first), dtype=np.int32)
    label[np.argsort(first, kind="stable")] = np.arange(len(first), dtype=np.int32)
    return len(first), label[inverse.reshape(-1)]
