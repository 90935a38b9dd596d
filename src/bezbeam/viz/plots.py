"""Plots: sensor histories, energies and load paths of runs; comparisons, convergence
and curves.

The pictures of every run (``sensors.png``, ``load_path.png``: :func:`plot_sensors`,
:func:`plot_load_path`) are drawn by :mod:`.chart` with aggdraw: a run waits for them, and
matplotlib's import alone took longer than the solve of most static samples. The others
use matplotlib on a bare :class:`matplotlib.figure.Figure` (Agg, no pyplot) with fixed
margins."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Figure, path: str | os.PathLike[str]) -> None:
    path = Path(path)
    temporary = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(
        temporary, dpi=110, pil_kwargs={"compress_level": 1}
    )  # encodes in 0.7 the time, 1.15 the size
    os.replace(temporary, path)


def _finish(
    fig: Figure,
    ax: Any,
    path: str | os.PathLike[str],
    xlabel: str,
    ylabel: str,
    title: str,
    which: str = "major",
) -> None:
    """Labels, grid, legend and title of a one-axis figure; save it atomically."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which=which, alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    _margins(fig, bool(title))
    _save(fig, path)


def _figure(width: float, height: float) -> Figure:
    """A figure on the Agg canvas, without pyplot (no figure manager, no backend switch)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _margins(fig: Figure, title: bool) -> None:
    """Fixed margins in inches (room for tick labels, axis labels and a title) instead of
    ``tight_layout``, which lays out every tick label once more: half of the drawing."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(
        left=0.95 / width,
        right=1.0 - 0.2 / width,
        bottom=0.55 / height,
        top=1.0 - (0.4 if title else 0.2) / height,
        hspace=0.08,
    )


def plot_sensors(
    columns: dict[str, np.ndarray], path: str | os.PathLike[str], static: bool = False, title: str = ""
) -> None:
    """Displacements of every sensor against time (or load factor), and the energies
    below when the columns have them: ``OUT/sensors.png``.

    The picture of every run, so drawn by :mod:`.chart` (aggdraw) instead of matplotlib."""
    from . import chart

    names = [c[:-3] for c in columns if c.endswith("_ux")]
    energies = [k for k in ("kinetic", "gravitational", "strain", "total") if k in columns]
    top = chart.Panel("displacement [m]", legend_size=8)
    for i, name in enumerate(names):
        top.plot(columns["t"], columns[f"{name}_ux"], chart.colour(2 * i), label=f"{name} u_x")
        top.plot(columns["t"], columns[f"{name}_uy"], chart.colour(2 * i + 1), label=f"{name} u_y")
    panels = [top]
    if energies:
        below = chart.Panel("energy [J]", legend_size=8)
        for i, k in enumerate(energies):
            below.plot(columns["t"], columns[k], chart.colour(i), label=k)
        panels.append(below)
    image = chart.render(panels, 7, 3.2 * len(panels), "load factor" if static else "t [s]", title)
    chart.save(image, path)


def warm() -> None:
    """Draw the run's chart and a matplotlib figure into memory: loads aggdraw, the fonts,
    the drawing code and matplotlib (its Figure and Agg canvas, for the comparison,
    convergence and curve plots); the warm server, :mod:`bezbeam.cli.serve`, does it once
    for every later command."""
    import io

    from . import chart

    t = np.linspace(0.0, 1.0, 11)
    panels = [chart.Panel("warm-up [1]", legend_size=8), chart.Panel("warm-up [1]", legend_size=8)]
    for panel in panels:
        panel.plot(t, t, chart.colour(0), label="warm-up", dashed=True)
        panel.plot(t, t, chart.colour(1), marker="^", label="warm-up")
    chart.png(chart.render(panels, 7, 6.4, "t [s]", "warm-up"))
    fig = _figure(6, 4)
    ax = fig.subplots()
    ax.plot(t, t, label="warm-up")
    ax.legend()
    fig.savefig(io.BytesIO(), dpi=110, format="png")


def plot_load_path(
    load_factor: np.ndarray,
    displacements: dict[str, np.ndarray],
    path: str | os.PathLike[str],
    stability: np.ndarray | None = None,
    limit_rows: np.ndarray | None = None,
    bifurcation_rows: np.ndarray | None = None,
    title: str = "",
) -> None:
    """The load factor against each sensor's displacement (the component that moves
    more): ``OUT/load_path.png``. States with a negative eigenvalue of the tangent
    (unstable) are drawn dashed; limit points are triangles, bifurcation points diamonds.
    Drawn by :mod:`.chart` (aggdraw), as :func:`plot_sensors`."""
    from . import chart

    panel = chart.Panel("load factor", hlines=[0.0])
    lam = np.asarray(load_factor, dtype=float)
    stable = np.ones(len(lam), bool) if stability is None or len(stability) != len(lam) else stability == 0
    marks: list[tuple[np.ndarray, np.ndarray, str, str | None]] = []
    for i, (name, d) in enumerate(displacements.items()):
        d = np.asarray(d, dtype=float)
        k = int(np.argmax(np.abs(d).max(axis=0, initial=0.0)))
        x = d[:, k]
        c = chart.colour(i)
        panel.plot(x, lam, c, width=1.2, dashed=True)
        panel.plot(np.where(stable, x, np.nan), lam, c, width=1.8, label=f"{name} u_{'xy'[k]}")
        for rows, marker, what in ((limit_rows, "^", "limit point"), (bifurcation_rows, "D", "bifurcation")):
            if rows is not None and len(rows):
                marks.append((x[rows], lam[rows], marker, what if i == 0 else None))
    for x, y, marker, label in marks:  # markers over every line, as matplotlib's later artists
        panel.plot(x, y, (0, 0, 0), marker=marker, label=label)
    chart.save(chart.render([panel], 6.4, 4.4, "displacement [m]", title), path)


def plot_compare(
    series: list[tuple[str, np.ndarray, np.ndarray]],
    path: str | os.PathLike[str],
    ylabel: str = "tip vertical displacement [m]",
    title: str = "",
) -> None:
    """Several ``(label, t, y)`` curves on one axis, e.g. the paper's Figure 2."""
    fig = _figure(7, 4)
    ax = fig.subplots()
    styles = ["-", "--", ":", "-."]
    for i, (label, t, y) in enumerate(series):
        ax.plot(t, y, styles[i % len(styles)], label=label, lw=1.6)
    _finish(fig, ax, path, "t [s]", ylabel, title)


def plot_convergence(
    h: list[float],
    error: list[float],
    rate: float,
    path: str | os.PathLike[str],
    xlabel: str = "h",
    ylabel: str = "error",
    title: str = "",
) -> None:
    """Error against h on log-log axes with the fitted power law: ``OUT/convergence.png``."""
    h_arr, e_arr = np.asarray(h, dtype=float), np.asarray(error, dtype=float)
    keep = e_arr > 0
    fig = _figure(6, 4.2)
    ax = fig.subplots()
    ax.loglog(h_arr[keep], e_arr[keep], "o-", lw=1.6, label="error")
    if keep.sum() >= 2:
        logh, loge = np.log(h_arr[keep]), np.log(e_arr[keep])
        offset = float(np.mean(loge - rate * logh))
        line = np.exp(offset + rate * logh)
        ax.loglog(h_arr[keep], line, "--", lw=1.2, label=f"fitted rate {rate:.2f}")
    _finish(fig, ax, path, xlabel, ylabel, title, which="both")


def plot_curves(
    curves: list[tuple[str, np.ndarray, int]],
    path: str | os.PathLike[str],
    title: str = "",
    supports: list[tuple[float, float]] | None = None,
) -> None:
    """The imported curves ``(name, points (3n+1, 2), loop)`` in metres, coloured by loop,
    each named at its middle, segment ends dotted, supports marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    t = np.linspace(0.0, 1.0, 24)[:, None]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for name, points, loop in curves:
        segs = np.stack([points[3 * i : 3 * i + 4] for i in range((len(points) - 1) // 3)])
        xy = (
            (1 - t) ** 3 * segs[:, None, 0]
            + 3 * t * (1 - t) ** 2 * segs[:, None, 1]
            + 3 * t**2 * (1 - t) * segs[:, None, 2]
            + t**3 * segs[:, None, 3]
        ).reshape(-1, 2)
        colour = colours[loop % len(colours)]
        ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.2)
        ax.plot(points[::3, 0], points[::3, 1], ".", color=colour, ms=3)
        mid = xy[len(xy) // 2]
        ax.annotate(name, mid, fontsize=7, color=colour, xytext=(2, 2), textcoords="offset points")
    if supports:
        s = np.asarray(supports)
        ax.plot(s[:, 0], s[:, 1], "k^", ms=8, label="support")
        ax.legend(loc="best", fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
