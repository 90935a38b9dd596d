"""VTK time series of a run: ``OUT/<name>.pvd`` + ``OUT/<name>/<name>_NNNNNN.vtu``.

:class:`SeriesWriter` writes one binary ``.vtu`` (meshio) per output step and keeps the
ParaView collection ``OUT/<name>.pvd`` valid after every step: each file is written
beside its target and renamed into place, so an interrupted run leaves a collection
that lists exactly the steps on disk. :class:`XdmfSeriesWriter` is the XDMF + HDF5
alternative (meshio's ``TimeSeriesWriter``: fixed reference points, fields per step).

:class:`SeriesOutput` feeds both series of a run from the solver's states through a
sampling function it is given: ``beam`` (the sampled body, quads) and ``control``
(the control polygon, lines, with the displacement of every control point from the
reference nets) and, for a problem with rigid bodies, ``bodies`` (each body's outline
moved with it, one polygon cell per body, cell data ``body`` its index). 2D vectors are
written as 3-vectors with ``z = 0``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .files import atomic_write, writing

Cells = list[tuple[str, np.ndarray]]


def _xyz(a: np.ndarray) -> np.ndarray:
    """``(m, 2)`` -> ``(m, 3)`` with ``z = 0``; other shapes unchanged."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 2 and a.shape[1] == 2:
        return np.column_stack([a, np.zeros(len(a))])
    return a


def pvd_document(entries: list[tuple[float, str]]) -> bytes:
    """ParaView collection XML listing ``(time, relative file)`` entries."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for t, file in entries:
        # repr: the shortest string that reads back as the same float
        lines.append(f'    <DataSet timestep="{float(t)!r}" group="" part="0" file="{file}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines).encode()


def read_pvd(path: str | os.PathLike[str]) -> list[tuple[float, Path]]:
    """``(time, file)`` of every dataset of a ``.pvd`` (files resolved beside it).

    Raises ``ValueError`` if it is not a ParaView collection.
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"not XML: {exc}") from None
    collection = root.find("Collection")
    if root.tag != "VTKFile" or root.get("type") != "Collection" or collection is None:
        raise ValueError('not a ParaView collection (VTKFile type="Collection")')
    out = []
    for i, ds in enumerate(collection.findall("DataSet")):
        try:
            t = float(ds.get("timestep", "nan"))
        except ValueError:
            raise ValueError(f"DataSet {i}: timestep is not a number") from None
        file = ds.get("file")
        if not file:
            raise ValueError(f"DataSet {i}: no file")
        out.append((t, path.parent / file))
    return out


class SeriesWriter:
    """A time series of meshes written as ``.vtu`` files listed by a ``.pvd`` collection.

    Parameters
    ----------
    out_dir
        Output folder; the collection is ``out_dir/<name>.pvd`` and the steps go to
        ``out_dir/<name>/<name>_NNNNNN.vtu`` (``NNNNNN`` the step number).
    name
        Series name.
    compression
        meshio's VTU compression (``"zlib"``, ``"lzma"`` or ``None``); data is binary.

    Steps left in ``out_dir/<name>/`` by an earlier run are removed when the first
    step is written.
    """

    def __init__(self, out_dir: str | os.PathLike[str], name: str, compression: str | None = "zlib") -> None:
        self.out_dir = Path(out_dir)
        self.name = name
        self.folder = self.out_dir / name
        self.pvd = self.out_dir / f"{name}.pvd"
        self.compression = compression
        self.entries: list[tuple[float, str]] = []
        self.steps: set[int] = set()

    def _start(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        for old in self.folder.glob(f"{self.name}_*.vtu"):
            old.unlink()

    def write(
        self,
        step: int,
        t: float,
        points: np.ndarray,
        cells: Cells,
        point_data: dict[str, np.ndarray] | None = None,
        cell_data: dict[str, list[np.ndarray]] | None = None,
    ) -> Path:
        """Write step ``step`` at time ``t`` and rewrite the collection; returns the ``.vtu``
        (``cell_data``: one array per cell block)."""
        import meshio

        if not self.entries:
            self._start()
        if step in self.steps:
            raise ValueError(f"step {step} of series {self.name!r} written twice")
        data = {k: _xyz(v) for k, v in (point_data or {}).items()}
        mesh = meshio.Mesh(_xyz(points), cells, point_data=data, cell_data=cell_data or {})
        file = self.folder / f"{self.name}_{step:06d}.vtu"
        temporary = file.with_name(f".{file.name}.tmp")
        try:
            with writing(file):
                meshio.write(temporary, mesh, file_format="vtu", binary=True, compression=self.compression)
                os.replace(temporary, file)
        except BaseException:
            temporary.unlink(missing_ok=True)
            raise
        self.entries.append((float(t), f"{self.name}/{file.name}"))
        self.steps.add(step)
        atomic_write(self.pvd, pvd_document(self.entries))
        return file


class XdmfSeriesWriter:
    """XDMF + HDF5 time series (``out_dir/<name>.xdmf`` and ``out_dir/<name>.h5``).

    The geometry is written once (the reference ``points``); every step adds point data,
    so moving bodies are shown with "Warp By Vector" on ``displacement``. The ``.xdmf``
    is rewritten after every step, so an interrupted run still leaves a readable file.
    """

    def __init__(self, out_dir: str | os.PathLike[str], name: str, points: np.ndarray, cells: Cells) -> None:
        from meshio.xdmf import TimeSeriesWriter

        self.path = (Path(out_dir) / f"{name}.xdmf").resolve()
        self._writer = TimeSeriesWriter(self.path)
        # meshio opens the .h5 named after the .xdmf in the working directory
        cwd = os.getcwd()
        os.chdir(self.path.parent)
        try:
            self._writer.__enter__()
        finally:
            os.chdir(cwd)
        self._writer.write_points_cells(_xyz(points), cells)

    def write(self, t: float, point_data: dict[str, np.ndarray]) -> None:
        with writing(self.path):
            self._writer.write_data(float(t), point_data={k: _xyz(v) for k, v in point_data.items()})
            self._flush()

    def _flush(self) -> None:
        from meshio.xdmf import time_series

        h5 = getattr(self._writer, "h5_file", None)
        tree = getattr(self._writer, "xdmf_file", None)
        if h5 is None or tree is None:  # another meshio version: valid at close only
            return
        h5.flush()
        temporary = self.path.with_name(f".{self.path.name}.tmp")
        time_series.write_xml(temporary, tree)
        os.replace(temporary, self.path)

    def close(self) -> None:
        self._writer.__exit__(None, None, None)


class SeriesOutput:
    """The ``beam`` and ``control`` series of a run, fed with solver states.

    Parameters
    ----------
    out_dir
        Output folder.
    sample
        ``sample(q, v) -> ((points, quads, point_data), (nets, lines))``: the sampled
        beam body and the control polygon of a state (the study layer passes it, so
        this module needs no solver).
    reference_nets
        Control points of the reference ``(n, 2)``: the control series' displacement is
        measured from them.
    every
        Write every ``every``-th step; the first state offered and the last (at
        :meth:`close`) are always written.
    xdmf
        Also write ``beam.xdmf`` / ``control.xdmf`` (+ ``.h5``); call :meth:`start`
        with the reference state first.
    bodies
        ``bodies(q) -> (points, polygons, ids)``: the rigid bodies' outlines of a state
        (``polygons`` a list of point-index arrays, ``ids`` each one's body index), or
        ``None`` (no ``bodies`` series).
    """

    def __init__(
        self,
        out_dir: str | os.PathLike[str],
        sample,
        reference_nets: np.ndarray,
        every: int = 10,
        xdmf: bool = False,
        compression: str | None = "zlib",
        bodies=None,
    ) -> None:
        if every < 1:
            raise ValueError(f"every must be at least 1, got {every}")
        self.out_dir, self.sample, self.every, self.xdmf = out_dir, sample, every, xdmf
        self.beam = SeriesWriter(out_dir, "beam", compression)
        self.control = SeriesWriter(out_dir, "control", compression)
        self.reference_nets = reference_nets
        self.body_sample = bodies
        self.bodies = SeriesWriter(out_dir, "bodies", compression) if bodies is not None else None
        self._pending: tuple[int, float, np.ndarray, np.ndarray | None] | None = None
        self._written: set[int] = set()
        self._xdmf: list[XdmfSeriesWriter] = []

    def start(self, q0: np.ndarray) -> None:
        """Open the XDMF series (their topology is the reference state's)."""
        if self.xdmf and not self._xdmf:
            (points, quads, _), (nets, lines) = self.sample(q0, None)
            self._xdmf = [
                XdmfSeriesWriter(self.out_dir, "beam", points, [("quad", quads)]),
                XdmfSeriesWriter(self.out_dir, "control", nets, [("line", lines)]),
            ]

    def offer(self, step: int, t: float, q: np.ndarray, v: np.ndarray | None = None) -> bool:
        """Write the state if it is due (first, or ``step % every == 0``); remember it as
        the latest. Returns whether it was written."""
        self._pending = (step, t, q, v)
        if self._written and step % self.every:
            return False
        self._write(step, t, q, v)
        return True

    def _write(self, step: int, t: float, q: np.ndarray, v: np.ndarray | None) -> None:
        (points, quads, point_data), (nets, lines) = self.sample(q, v)
        control_data = {"displacement": nets - self.reference_nets}
        # a series already holding the step was written before an interrupt hit the other
        if step not in self.beam.steps:
            self.beam.write(step, t, points, [("quad", quads)], point_data)
        if step not in self.control.steps:
            self.control.write(step, t, nets, [("line", lines)], control_data)
        if self.bodies is not None and step not in self.bodies.steps:
            points, polygons, ids = self.body_sample(q)
            cells = [("polygon", np.asarray(c, dtype=np.int64)[None]) for c in polygons]
            body = [np.array([i], dtype=np.int64) for i in ids]
            self.bodies.write(step, t, points, cells, cell_data={"body": body})
        for writer, data in zip(self._xdmf, (point_data, control_data)):
            writer.write(t, data)
        self._written.add(step)

    def close(self) -> None:
        """Write the latest state offered (if not yet written) and close the XDMF files."""
        try:
            if self._pending is not None and self._pending[0] not in self._written:
                self._write(*self._pending)
        finally:
            for writer in self._xdmf:
                writer.close()
            self._xdmf = []

    def __enter__(self) -> SeriesOutput:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
