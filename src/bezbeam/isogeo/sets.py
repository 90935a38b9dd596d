"""Set operations on 1-D arrays of numbers: numpy's ``unique``, ``union1d``, ``setdiff1d``
and ``isin``, the same values, dtype and order, without numpy.ma.

numpy's ``np.unique`` asks ``np.ma.is_masked`` of its argument (when no indices or counts
are asked for), and ``union1d``, ``setdiff1d`` and ``isin`` (its sorting path) call it, so
the first of them in a process executes numpy.ma (11-14 ms at import on this machine), which
the ``bezbeam`` command otherwise leaves a lazy module (:data:`bezbeam.cli.UNUSED_MODULES`).
These functions sort and compare as ``np.unique`` does (its sorting path, which for
integers gives what its hash path gives, and for floats is its own path: signed zeros
and NaNs come out alike); tests/test_sets.py compares them with numpy's on random and
edge-case inputs. ``np.unique`` with ``return_index`` / ``return_inverse`` / ``return_counts``
does not ask numpy.ma and is used as it is.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def unique(values: Any) -> np.ndarray:
    """``np.unique(values)``: the sorted distinct values of the flattened array, its dtype
    (NaNs counted as one value, as ``np.unique`` does by default)."""
    aux = np.asarray(values).flatten()
    aux.sort()
    mask = np.empty(aux.shape, dtype=np.bool_)
    mask[:1] = True
    if aux.shape[0] > 0 and aux.dtype.kind in "cfmM" and np.isnan(aux[-1]):
        if aux.dtype.kind == "c":
            first_nan = int(np.searchsorted(np.isnan(aux), True, side="left"))
        else:
            first_nan = int(np.searchsorted(aux, aux[-1], side="left"))
        if first_nan > 0:
            mask[1:first_nan] = aux[1:first_nan] != aux[: first_nan - 1]
        mask[first_nan] = True
        mask[first_nan + 1 :] = False
    else:
        mask[1:] = aux[1:] != aux[:-1]
    return aux[mask]


def union(a: Any, b: Any) -> np.ndarray:
    """``np.union1d(a, b)``: the sorted distinct values in either."""
    return unique(np.concatenate((a, b), axis=None))


def member(values: Any, pool: Any) -> np.ndarray:
    """``np.isin(values, pool)``: whether each of ``values`` (its shape) is one of ``pool``."""
    values = np.asarray(values)
    sorted_pool = unique(pool)
    if sorted_pool.size == 0:
        return np.zeros(values.shape, dtype=np.bool_)
    at = np.minimum(np.searchsorted(sorted_pool, values), sorted_pool.size - 1)
    return np.asarray(sorted_pool[at] == values)


def difference(a: Any, b: Any) -> np.ndarray:
    """``np.setdiff1d(a, b)``: the sorted distinct values of ``a`` that are not in ``b``."""
    distinct = unique(a)
    return distinct[~member(distinct, b)]
