"""bezbeam.isogeo.sets against numpy's set operations: the same values, dtype, shape and
order (bit for bit, signed zeros and NaNs included) on random and edge-case inputs, and
none of them executes numpy.ma."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from bezbeam.isogeo import sets
from command_process import ROOT


def _same(ours: np.ndarray, theirs: np.ndarray) -> None:
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    assert ours.dtype == theirs.dtype
    assert ours.shape == theirs.shape
    assert ours.tobytes() == theirs.tobytes()  # bit for bit: -0.0 is not 0.0, NaNs alike


def _cases() -> list[tuple[object, object]]:
    rng = np.random.default_rng(17)
    cases: list[tuple[object, object]] = [
        (np.zeros(0, np.int64), np.zeros(0, np.int64)),  # empty
        (np.zeros(0, np.int64), np.array([3, 1])),
        (np.array([3, 1]), np.zeros(0, np.int64)),
        ([], []),  # lists: float64, as numpy makes them
        ([5, 5, 5], [5]),  # duplicates only
        (np.array([7]), np.array([7, 7])),
        (np.array([[4, -2], [9, -2]]), np.array([[-2], [11]])),  # 2-D: flattened
        (np.array([-5, 3, -5, 0, 2**40]), np.array([2**40, -7])),  # negative, a wide range
        (np.array([3, 1, 2], np.int32), np.array([2, 9], np.int32)),
        (np.array([3, 1, 2], np.int32), np.array([2, 9], np.int64)),  # mixed widths
        (np.array([1, 0, 1], np.uint8), np.array([1], np.uint8)),
        (np.array([True, False, True]), np.array([True])),
        (np.array([0.5, -0.0, 0.0, 0.5, np.nan, 1.0, np.nan]), np.array([np.nan, 1.0, -0.0])),
        (np.array([0.0, -0.0, 2.0]), np.array([-0.0, 3.0])),
        (np.array([np.nan, np.nan]), np.array([np.nan])),
        (np.array([np.inf, -np.inf, 1.0, np.inf]), np.array([-np.inf])),
    ]
    for size in (1, 2, 10, 100, 1000, 5000):
        cases.append((rng.integers(-50, 50, size), rng.integers(-50, 50, size // 2 + 1)))
        cases.append((rng.integers(0, 10 * size, size), rng.integers(0, 10 * size, 3)))
        cases.append((rng.integers(-(2**62), 2**62, size), rng.integers(-(2**62), 2**62, size)))
        cases.append((rng.permutation(size), rng.permutation(size)[: size // 3]))
        x = np.round(rng.normal(size=size), 1)
        x[rng.random(size) < 0.1] = np.nan
        x[rng.random(size) < 0.1] = -0.0
        cases.append((x, np.round(rng.normal(size=size), 1)))
    return cases


CASES = _cases()


@pytest.mark.parametrize(("a", "b"), CASES)
def test_the_set_operations_are_numpys(a, b):
    _same(sets.unique(a), np.unique(a))
    _same(sets.union(a, b), np.union1d(a, b))
    _same(sets.difference(a, b), np.setdiff1d(a, b))
    _same(sets.member(a, b), np.isin(a, b))
    _same(sets.member(b, a), np.isin(b, a))


def test_membership_keeps_the_shape_of_its_values():
    values = np.array([[1, 5], [2, 1]])
    _same(sets.member(values, [1, 2]), np.isin(values, [1, 2]))
    _same(sets.member(3, [1, 3]), np.isin(3, [1, 3]))  # a scalar: a 0-d array


def test_no_set_operation_executes_numpy_ma():
    """numpy's own (np.unique, via np.ma.is_masked) executes a lazy numpy.ma; these do not."""
    program = f"""
import sys, importlib.util
sys.path.insert(0, {str(ROOT / "src")!r})
import numpy as np
spec = importlib.util.find_spec("numpy.ma")
spec.loader = importlib.util.LazyLoader(spec.loader)
module = importlib.util.module_from_spec(spec)
sys.modules["numpy.ma"] = module
spec.loader.exec_module(module)
np.ma = module
from bezbeam.isogeo import sets
for a, b in ([3, 1, 3], [1]), (np.array([0.5, np.nan]), np.array([np.nan])):
    sets.unique(a), sets.union(a, b), sets.difference(a, b), sets.member(a, b)
print("numpy.ma.core" in sys.modules)
np.unique([3, 1, 3])
print("numpy.ma.core" in sys.modules)
"""
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]
