"""Sparse assembly through the element-DOF map, with the pattern built once.

``E`` maps global DOFs ``q`` to stacked element DOFs ``E @ q`` (``12 n``). A global
matrix is ``E^T blockdiag(K_e) E``; its sparsity pattern and the linear map from the
block entries to its CSR data are computed here once, so every later assembly only
multiplies the block data by that map.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Assembler:
    """Gather, scatter and assemble through a fixed element-DOF map.

    Parameters
    ----------
    E
        Sparse ``(12 n, ndof)`` map from global to element DOFs.
    """

    def __init__(self, E: sp.spmatrix) -> None:
        E = sp.csr_matrix(E)
        E.sum_duplicates()
        self.E = E
        self.Et = E.T.tocsr()
        self.n_elements = E.shape[0] // 12
        self.ndof = E.shape[1]
        counts = np.diff(E.indptr)
        m = int(counts.max())
        idx = np.full((E.shape[0], m), 0, dtype=np.int64)
        val = np.zeros((E.shape[0], m))
        for j in range(m):
            has = counts > j
            idx[has, j] = E.indices[E.indptr[:-1][has] + j]
            val[has, j] = E.data[E.indptr[:-1][has] + j]
        n = self.n_elements
        # Every product of a block entry (e, r, c) with a pair (a, b) of E's nonzeros in
        # rows 12 e + r and 12 e + c: block entry K = 144 e + 12 r + c goes with weight
        # W to the global entry key = I ndof + J (laid out (a, b, r, c, e): long loops).
        idx = idx.reshape(n, 12, m).transpose(2, 1, 0)[:, None, :, None, :]  # (a, 1, r, 1, e)
        val = val.reshape(n, 12, m).transpose(2, 1, 0)[:, None, :, None, :]
        W = val * val.transpose(1, 0, 3, 2, 4)
        keep = W != 0
        keys = (idx * self.ndof + idx.transpose(1, 0, 3, 2, 4))[keep]
        K = (144 * np.arange(n) + 12 * np.arange(12)[:, None, None] + np.arange(12)[:, None])[None, None]
        K = np.broadcast_to(K, W.shape)[keep]
        # The global entries in key order (row-major), each one's products in block order
        # (the pairs (key, K) are distinct): the canonical CSR of the map from the blocks
        # to the global matrix's data.
        order = np.argsort(keys * (144 * n) + K)
        sorted_keys = keys[order]
        first = np.flatnonzero(np.diff(sorted_keys, prepend=-1))  # (keys >= 0)
        unique = sorted_keys[first]
        self._indices = (unique % self.ndof).astype(np.int32)
        row_of = unique // self.ndof
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(row_of, minlength=self.ndof))]).astype(
            np.int32
        )
        self._map = sp.csr_matrix(
            (W[keep][order], K[order], np.r_[first, keys.size]), shape=(unique.size, 144 * n)
        )

    @property
    def nnz(self) -> int:
        """Non-zeros of an assembled global matrix."""
        return int(self._indices.size)

    def gather(self, q: np.ndarray) -> np.ndarray:
        """Element DOFs ``(n, 6, 2)`` of the global vector ``q``."""
        return (self.E @ q).reshape(self.n_elements, 6, 2)

    def vector(self, blocks: np.ndarray) -> np.ndarray:
        """Global vector ``E^T f`` from element vectors ``(n, 12)`` (or ``(n, 6, 2)``)."""
        return self.Et @ np.asarray(blocks).reshape(-1)

    def matrix(self, blocks: np.ndarray) -> sp.csr_matrix:
        """Global sparse matrix ``E^T blockdiag(K_e) E`` from ``(n, 12, 12)`` blocks.

        The matrix shares this assembler's index arrays (no copy): copy it before any
        in-place change of its structure (``eliminate_zeros``, ``sort_indices``), which
        would corrupt every later assembly."""
        data = self._map @ np.asarray(blocks).reshape(-1)
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndof, self.ndof), copy=False)

    def matrix_csc(self, blocks: np.ndarray) -> sp.csc_matrix:
        """The same matrix as :meth:`matrix`, in CSC form: the CSR data of the transpose
        (``E^T blockdiag(K_e^T) E``) read as CSC, no conversion. Shares the index arrays as
        :meth:`matrix` does."""
        data = self._map @ np.swapaxes(np.asarray(blocks), -1, -2).reshape(-1)
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self.ndof, self.ndof), copy=False)
