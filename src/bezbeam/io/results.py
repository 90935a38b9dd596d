"""Result files of a run: streamed sensor CSV, modes and buckling CSV, summary JSON."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .files import AppendFile, atomic_write


class SensorLog:
    """``sensors.csv``: ``t,<name>_x,<name>_y,<name>_ux,<name>_uy`` (+ optional extra columns).

    Rows go to the disk whole (one ``write`` call; a failed one is cut back), so a crash
    or a full disk keeps all rows written so far and no half row: :meth:`write` writes
    one at once; :meth:`add` (or :meth:`hold`, of :meth:`format_rows`) holds rows until
    :meth:`flush` writes them in one call (a solve loop's segment of states),
    :meth:`discard` drops them. A failed write is an
    :class:`~bezbeam.errors.OutputError` naming the file (its rows are dropped).
    """

    def __init__(self, path: str | os.PathLike[str], names: list[str], extra: tuple[str, ...] = ()) -> None:
        self.path = Path(path)
        self.extra = extra
        self._file = AppendFile(self.path)
        header = ["t"] + [f"{n}_{c}" for n in names for c in ("x", "y", "ux", "uy")] + list(extra)
        self._file.write(",".join(header) + "\r\n")
        self.rows = 0
        """Rows on the disk."""
        self._pending: list[str] = []
        self._held = 0  # rows in _pending

    def write(
        self, t: float, positions: np.ndarray, reference: np.ndarray, extra: dict[str, float] | None = None
    ) -> None:
        """One row: time (or load factor), current positions and displacements of the
        sensors; written at once (with the rows :meth:`add` held)."""
        self.add(t, positions, reference, extra)
        self.flush()

    def add(
        self, t: float, positions: np.ndarray, reference: np.ndarray, extra: dict[str, float] | None = None
    ) -> None:
        """The row of :meth:`write`, held until :meth:`flush`."""
        values = [repr(float(t))]
        for (x, y), (x0, y0) in zip(np.asarray(positions).tolist(), np.asarray(reference).tolist()):
            values += [repr(x), repr(y), repr(x - x0), repr(y - y0)]  # Python floats: the same IEEE sums
        values += [repr(float((extra or {})[k])) for k in self.extra]
        self._pending.append(",".join(values) + "\r\n")
        self._held += 1

    def format_rows(
        self,
        t: np.ndarray | list[float],
        positions: np.ndarray,
        reference: np.ndarray,
        extra: dict[str, Any] | None = None,
    ) -> list[str]:
        """The rows of :meth:`add` for ``len(t)`` states at once (``positions`` ``(m, k, 2)``,
        ``extra[name]`` a column of ``m`` values), for :meth:`hold`: the same text (the
        displacements are the same IEEE subtractions on float64 arrays, and the repr of
        the same doubles)."""
        positions = np.asarray(positions, dtype=float)
        m = len(positions)
        if not m:
            return []
        with np.errstate(all="ignore"):  # Python floats' silent inf - inf and overflow
            disp = positions - np.asarray(reference, dtype=float)[None]
        columns = [np.asarray(t, dtype=float).reshape(m, 1)]
        columns.append(np.stack([positions, disp], axis=2).reshape(m, -1))  # x, y, ux, uy per sensor
        if self.extra:
            columns.append(np.array([(extra or {})[k] for k in self.extra], dtype=float).reshape(-1, m).T)
        return [",".join(map(repr, row)) + "\r\n" for row in np.concatenate(columns, axis=1).tolist()]

    def hold(self, rows: list[str]) -> None:
        """Rows of :meth:`format_rows`, held until :meth:`flush`."""
        self._pending.extend(rows)
        self._held += len(rows)

    def flush(self) -> None:
        """Write the rows held, in one call."""
        if not self._pending:
            return
        rows, held, self._pending, self._held = self._pending, self._held, [], 0
        self._file.write("".join(rows))
        self.rows += held

    def discard(self) -> None:
        """Drop the rows held (not written)."""
        self._pending, self._held = [], 0

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> SensorLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_modes(path: str | os.PathLike[str], frequency_hz: np.ndarray) -> None:
    """``modes.csv``: ``mode,frequency_hz``, modes counted from 1."""
    lines = ["mode,frequency_hz"] + [f"{i},{float(f)!r}" for i, f in enumerate(frequency_hz, start=1)]
    atomic_write(path, ("\n".join(lines) + "\n").encode())


def write_buckling(path: str | os.PathLike[str], load_factor: np.ndarray) -> None:
    """``buckling.csv``: ``mode,load_factor``, modes counted from 1."""
    lines = ["mode,load_factor"] + [f"{i},{float(f)!r}" for i, f in enumerate(load_factor, start=1)]
    atomic_write(path, ("\n".join(lines) + "\n").encode())


def write_json(path: str | os.PathLike[str], data: dict[str, Any]) -> None:
    """Write a JSON document atomically (indent 2)."""
    atomic_write(path, (json.dumps(data, indent=2) + "\n").encode())


def read_sensors(path: str | os.PathLike[str]) -> dict[str, np.ndarray]:
    """Columns of a ``sensors.csv`` as arrays (for plots, comparisons and tests)."""
    import csv

    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    header, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    return {name: body[:, i] for i, name in enumerate(header)}
