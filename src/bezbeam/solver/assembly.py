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
        rows = (12 * np.arange(n)[:, None, None] + np.arange(12)[None, :, None]) + 0 * np.arange(12)
        cols = (12 * np.arange(n)[:, None, None] + np.arange(12)[None, None, :]) + 0 * rows
        rows, cols = rows.ravel(), cols.ravel()
        I = np.broadcast_to(idx[rows][:, :, None], (rows.size, m, m))
        J = np.broadcast_to(idx[cols][:, None, :], (rows.size, m, m))
        W = val[rows][:, :, None] * val[cols][:, None, :]
        K = np.broadcast_to(np.arange(rows.size)[:, None, None], (rows.size, m, m))
        keep = W != 0
        keys = I[keep] * self.ndof + J[keep]
        unique, inverse = np.unique(keys, return_inverse=True)
        self._indices = (unique % self.ndof).astype(np.int32)
        row_of = unique // self.ndof
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(row_of, minlength=self.ndof))]).astype(
            np.int32
        )
        self._map = sp.csr_matrix((W[keep], (inverse, K[keep])), shape=(unique.size, rows.size))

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
