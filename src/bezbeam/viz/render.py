"""Off-screen frames and animations of a VTK time series (PyVista, EGL).

:func:`render_series` reads ``OUT/beam.pvd`` and writes ``OUT/frames/frame_NNNN.png``
and ``OUT/animation.mp4`` (and/or ``.gif``): a fixed 2D camera framing the whole
motion, one colour scale over all frames, a time label and, optionally, the control
polygon on top. PyVista is imported only when rendering, after
``VTK_DEFAULT_OPENGL_WINDOW`` defaults to ``vtkEGLRenderWindow`` (head-less, no X);
a machine without a usable OpenGL context raises :class:`RenderError`.
"""

from __future__ import annotations

import functools
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, RenderError
from .progress import Progress

UNITS = {"displacement": "m", "velocity": "m/s", "curvature": "1/m"}

_PROBE = r"""
import sys
from vtkmodules.vtkFiltersSources import vtkSphereSource
from vtkmodules.vtkRenderingCore import (vtkActor, vtkPolyDataMapper, vtkRenderWindow,
                                         vtkRenderer, vtkWindowToImageFilter)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL back end)
window = vtkRenderWindow()
window.SetOffScreenRendering(1)
window.SetSize(32, 32)
renderer = vtkRenderer()
window.AddRenderer(renderer)
mapper = vtkPolyDataMapper()
sphere = vtkSphereSource()  # keep a reference: a temporary source crashes VTK
mapper.SetInputConnection(sphere.GetOutputPort())
actor = vtkActor()
actor.SetMapper(mapper)
renderer.AddActor(actor)
window.Render()
grab = vtkWindowToImageFilter()
grab.SetInput(window)
grab.Update()
low, high = grab.GetOutput().GetScalarRange()
if not high > low:
    sys.exit("the test render came out blank")
print(window.GetClassName())
"""


def _gl_environment() -> None:
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


@functools.lru_cache(maxsize=1)
def gl_probe() -> str:
    """``""`` if an off-screen OpenGL context can be made, else why not (one line).

    The probe renders a sphere in a child process, because VTK may crash the process
    that fails to create a context. The answer is cached for the process.
    """
    _gl_environment()
    try:
        child = subprocess.run(
            [sys.executable, "-c", _PROBE],
            capture_output=True,
            text=True,
            timeout=120,
            env=dict(os.environ),
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"the OpenGL probe did not run ({exc})"
    if child.returncode == 0:
        return ""
    text = re.sub(r"\x1b\[[0-9;]*m", "", child.stderr)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    warn = [line.split("WARN|", 1)[1].strip() for line in lines if "WARN|" in line]
    reason = (warn or lines or [f"exit status {child.returncode}"])[0]
    if child.returncode < 0:
        reason = f"the probe crashed (signal {-child.returncode}): {reason}"
    return " ".join(reason.split())


def require_gl() -> None:
    """Raise :class:`RenderError` unless off-screen OpenGL works here."""
    reason = gl_probe()
    if reason:
        window = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW", "")
        raise RenderError(
            f"cannot render off-screen: no OpenGL context ({window}): {reason};"
            " install Mesa's EGL (e.g. libegl1 libgl1-mesa-dri) or run without rendering"
        )


def check_size(size: tuple[int, int], mp4: bool, where: str = "size") -> tuple[int, int]:
    """``(width, height)`` in pixels; both multiples of 16 when writing MP4."""
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise InputError("", where, f"must be WIDTHxHEIGHT in pixels, got {size!r}") from None
    if width < 16 or height < 16 or width > 8192 or height > 8192:
        raise InputError("", where, f"{width}x{height}: width and height must lie in 16..8192 pixels")
    if mp4 and (width % 16 or height % 16):
        fit = f"{16 * round(width / 16)}x{16 * round(height / 16)}"
        raise InputError(
            "", where, f"{width}x{height}: MP4 needs width and height that are multiples of 16 (e.g. {fit})"
        )
    return width, height


def parse_size(text: str, mp4: bool = True, where: str = "--size") -> tuple[int, int]:
    """``"800x608"`` -> ``(800, 608)``, checked by :func:`check_size`."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if not match:
        raise InputError("", where, f"must be WIDTHxHEIGHT in pixels (e.g. 800x608), got {text!r}")
    return check_size((int(match[1]), int(match[2])), mp4, where)


@dataclass(frozen=True)
class Rendering:
    """What :func:`render_series` wrote: the PNG ``frames`` (one per time in ``times``),
    the animations, the field and its colour range, and the wall time per frame from
    the plotter's set-up on (reading the series and the GL probe not counted)."""

    frames: list[Path]
    times: list[float]
    mp4: Path | None = None
    gif: Path | None = None
    field: str = ""
    clim: tuple[float, float] = (0.0, 0.0)
    seconds_per_frame: float = 0.0


def _series(pvd: Path, what: str) -> list[tuple[float, Path]]:
    """Validated ``(time, file)`` entries of a collection (InputError otherwise)."""
    from ..io.vtk import read_pvd

    if not pvd.is_file():
        raise InputError(str(pvd), "", f"no such {what} file" if not pvd.exists() else "not a file")
    try:
        entries = read_pvd(pvd)
    except (ValueError, OSError) as exc:
        raise InputError(str(pvd), "", str(exc)) from None
    if not entries:
        raise InputError(str(pvd), "", "the collection lists no datasets")
    for i, (_, file) in enumerate(entries):
        if not file.is_file():
            raise InputError(str(pvd), f"DataSet {i}", f"missing file {file}")
        with open(file, "rb") as stream:  # catch empty or foreign files before VTK logs about them
            head = stream.read(512)
        if b"<VTKFile" not in head:
            raise InputError(str(pvd), f"DataSet {i}", f"{file} is not a VTK XML file")
    return entries


def _read_all(pvd: Path) -> tuple[list[float], list]:
    import pyvista as pv

    reader = pv.PVDReader(str(pvd))
    times = [float(t) for t in reader.time_values]
    meshes = []
    for i in range(len(times)):
        reader.set_active_time_point(i)
        try:
            with pv.vtk_verbosity("off"):  # the error becomes our one line, not VTK's log
                block = reader.read()
        except RuntimeError as exc:
            what = " ".join(str(exc).split())[:200]
            raise InputError(str(pvd), f"DataSet {i}", f"cannot read the .vtu ({what})") from None
        mesh = block[0] if isinstance(block, pv.MultiBlock) and block.n_blocks else block
        if mesh is None or isinstance(mesh, pv.MultiBlock) or mesh.n_points == 0:
            raise InputError(str(pvd), f"DataSet {i}", "no points (unreadable or empty .vtu)")
        meshes.append(mesh)
    return times, meshes


def _scalars(mesh, name: str) -> np.ndarray:
    values = np.asarray(mesh.point_data[name], dtype=float)
    return np.linalg.norm(values, axis=1) if values.ndim == 2 else values


def _default_label(pvd: Path) -> str:
    """Load factor for a static run (its ``summary.json`` says so), the path step for an
    arc-length run (whose series is ordered by step), time otherwise."""
    import json

    try:
        summary = json.loads((pvd.parent / "summary.json").read_text())
        static, arc = summary.get("analysis") == "static", summary.get("path") == "arc-length"
    except (OSError, ValueError, AttributeError):
        static = arc = False
    if arc:
        return "path step {:.0f}"
    return "load factor {:.3f}" if static else "t = {:.3f} s"


def _frame_camera(plotter, bounds: np.ndarray, size: tuple[int, int]) -> None:
    """Parallel 2D view from +z with the motion's box between the colour bar (bottom)
    and the time label (top)."""
    (x0, y0), (x1, y1) = bounds
    dx, dy = max(x1 - x0, 0.0), max(y1 - y0, 0.0)
    aspect = size[0] / size[1]
    box_w, box_h, box_y = 0.92, 0.70, 0.56  # share of the window; box centre height
    scale = max(dy / (2 * box_h), dx / (2 * aspect * box_w))  # half the visible height
    if not scale > 0:
        scale = 1.0
    height = 2 * scale
    cx = 0.5 * (x0 + x1)
    cy = 0.5 * (y0 + y1) + (0.5 - box_y) * height
    reach = 10.0 * max(dx, dy, 1.0)
    plotter.enable_parallel_projection()
    camera = plotter.camera
    camera.focal_point = (cx, cy, 0.0)
    camera.position = (cx, cy, reach)
    camera.up = (0.0, 1.0, 0.0)
    camera.parallel_scale = scale
    camera.clipping_range = (1e-3 * reach, 10.0 * reach)
    plotter.camera_set = True


def render_series(
    pvd_path: str | os.PathLike[str],
    out_dir: str | os.PathLike[str] | None = None,
    size: tuple[int, int] = (800, 608),
    field: str = "displacement",
    mp4: bool = True,
    gif: bool = False,
    control: str | os.PathLike[str] | None = None,
    progress: bool = True,
    fps: float = 25.0,
    label: str | None = None,
    anti_aliasing: bool = True,
    bodies: str | os.PathLike[str] | None | bool = True,
) -> Rendering:
    """Render every step of a ``.pvd`` series off-screen.

    Parameters
    ----------
    pvd_path
        The beam collection, e.g. ``OUT/beam.pvd``.
    out_dir
        Where ``frames/frame_NNNN.png`` and ``animation.mp4`` / ``animation.gif`` go
        (default: the folder of ``pvd_path``). Frames of an earlier rendering there
        are removed.
    size
        ``(width, height)`` in pixels; multiples of 16 for MP4.
    field
        Point field that colours the body; vectors by their magnitude.
    mp4, gif
        Which animations to write.
    control
        A control-polygon collection (``OUT/control.pvd``) drawn on top, or ``None``.
    progress
        A progress line on stderr.
    fps
        Frames per second of the animations.
    label
        Format of the time label (default ``"t = {:.3f} s"``, or the load factor of a
        static run).
    anti_aliasing
        8x multi-sampling; off renders about 4x faster with software OpenGL.
    bodies
        The rigid bodies' collection (``OUT/bodies.pvd``), drawn as filled polygons
        beside the beams; ``True``: ``bodies.pvd`` beside ``pvd_path`` if it is there;
        ``None`` or ``False``: none.

    Raises
    ------
    InputError
        Missing or unreadable collection, unknown field, bad size.
    RenderError
        No off-screen OpenGL context.
    """
    pvd = Path(pvd_path)
    entries = _series(pvd, "collection")
    size = check_size(size, mp4)
    if not fps > 0:
        raise InputError("", "fps", f"must be positive, got {fps}")
    control_path = Path(control) if control is not None else None
    if control_path is not None:
        control_entries = _series(control_path, "control collection")
        if len(control_entries) != len(entries):
            raise InputError(
                str(control_path), "", f"{len(control_entries)} datasets, but {pvd} has {len(entries)}"
            )
    if bodies is True:
        beside = pvd.with_name("bodies.pvd")
        bodies = beside if beside.is_file() else None
    bodies_path = Path(bodies) if bodies else None
    if bodies_path is not None:
        bodies_entries = _series(bodies_path, "bodies collection")
        if len(bodies_entries) != len(entries):
            raise InputError(
                str(bodies_path), "", f"{len(bodies_entries)} datasets, but {pvd} has {len(entries)}"
            )
    label = label or _default_label(pvd)
    _gl_environment()
    import pyvista as pv

    times, meshes = _read_all(pvd)
    names = list(meshes[0].point_data.keys())
    if field not in names:
        raise InputError(str(pvd), "field", f"unknown field {field!r}; fields: {', '.join(names) or 'none'}")
    polygons = _read_all(control_path)[1] if control_path is not None else []
    shapes = _read_all(bodies_path)[1] if bodies_path is not None else []
    require_gl()

    import time as clock

    import imageio.v2 as imageio

    scalars = [_scalars(m, field) for m in meshes]
    low = float(min(s.min() for s in scalars))
    high = float(max(s.max() for s in scalars))
    if not high > low:
        low, high = low - 0.5, high + 0.5
    clouds = [m.points[:, :2] for m in meshes] + [p.points[:, :2] for p in (*polygons, *shapes)]
    everything = np.concatenate(clouds)
    bounds = np.array([everything.min(axis=0), everything.max(axis=0)])

    out = Path(out_dir) if out_dir is not None else pvd.parent
    frames_dir = out / "frames"
    frames_dir.mkdir(parents=True, exist_ok=True)
    for old in frames_dir.glob("frame_*.png"):
        old.unlink()

    theme = pv.themes.DocumentTheme()  # our own: the global theme is the user's
    theme.multi_samples = 8 if anti_aliasing else 1
    plotter = pv.Plotter(off_screen=True, window_size=list(size), theme=theme)
    writers: list[tuple[Any, Path, Path]] = []  # (writer, temporary, final)
    mp4_path = gif_path = None
    written: list[Path] = []
    started = clock.perf_counter()
    try:
        plotter.set_background("white")
        body = meshes[0].copy()
        body.point_data["_colour"] = scalars[0]
        title = f"{field} magnitude" if np.ndim(meshes[0].point_data[field]) == 2 else field
        if field in UNITS:
            title += f" [{UNITS[field]}]"
        bar = {
            "title": title,
            "vertical": False,
            "position_x": 0.25,
            "position_y": 0.02,
            "width": 0.5,
            "height": 0.1,
            "color": "black",
            "fmt": "%.3g",
            "title_font_size": 14,
            "label_font_size": 12,
            "n_labels": 5,
        }
        common: dict[str, Any] = {"scalars": "_colour", "clim": (low, high), "cmap": "viridis"}
        plotter.add_mesh(body, show_scalar_bar=True, scalar_bar_args=bar, **common)
        plotter.scalar_bar.SetTextPositionToPrecedeScalarBar()  # labels below the bar, title above
        # a beam is thin: its outline, a few pixels wide and in the same colours, keeps it visible
        plotter.add_mesh(body, style="wireframe", line_width=3, show_scalar_bar=False, **common)
        plates = None
        if shapes:  # the rigid bodies: filled, under the beams' outline
            behind = np.array([0.0, 0.0, -0.05 * float(np.ptp(bounds))])  # below the beams (parallel view)
            plates = shapes[0].copy()
            plates.points = plates.points + behind
            plotter.add_mesh(plates, color="lightsteelblue", lighting=False, show_scalar_bar=False)
            plotter.add_mesh(plates, color="midnightblue", style="wireframe", line_width=2)
        polygon = None
        if polygons:
            polygon = polygons[0].copy()
            plotter.add_mesh(polygon, color="dimgray", style="wireframe", line_width=1)
            plotter.add_mesh(
                polygon, color="crimson", style="points", point_size=4, render_points_as_spheres=True
            )
        text = plotter.add_text(
            label.format(times[0]), position=(12, size[1] - 36), font_size=14, color="black"
        )
        _frame_camera(plotter, bounds, size)
        # off-screen, show() only makes the first render (pyvista skips render() before it)
        plotter.show(auto_close=False)
        if mp4:
            mp4_path, temporary = out / "animation.mp4", out / ".animation.tmp.mp4"
            writers.append(
                (
                    imageio.get_writer(
                        temporary,
                        format="FFMPEG",
                        fps=fps,
                        codec="libx264",
                        quality=8,
                        pixelformat="yuv420p",
                        macro_block_size=16,
                        ffmpeg_log_level="error",
                    ),
                    temporary,
                    mp4_path,
                )
            )
        if gif:
            gif_path, temporary = out / "animation.gif", out / ".animation.tmp.gif"
            writers.append(
                (imageio.get_writer(temporary, mode="I", duration=1000.0 / fps, loop=0), temporary, gif_path)
            )
        bar = Progress(len(times), not progress, delay=0.0)
        for i, (t, mesh) in enumerate(zip(times, meshes)):
            body.points = mesh.points
            body.point_data["_colour"] = scalars[i]
            if polygon is not None:
                polygon.points = polygons[i].points
            if plates is not None:
                plates.points = shapes[i].points + behind
            text.SetInput(label.format(t))
            plotter.render()
            path = frames_dir / f"frame_{i:04d}.png"
            image = plotter.screenshot(str(path), return_img=True)
            written.append(path)
            for writer, _, _ in writers:
                writer.append_data(image)
            bar.update(i + 1, f"rendering frame {i + 1}/{len(times)}")
        bar.close()
        while writers:
            writer, temporary, final = writers.pop(0)
            writer.close()
            os.replace(temporary, final)
    finally:
        for writer, temporary, _ in writers:  # interrupted: no half-written animation left behind
            try:
                writer.close()
            finally:
                temporary.unlink(missing_ok=True)
        plotter.close()
    per_frame = (clock.perf_counter() - started) / len(times)
    return Rendering(
        frames=written,
        times=times,
        mp4=mp4_path,
        gif=gif_path,
        field=field,
        clim=(low, high),
        seconds_per_frame=per_frame,
    )
