"""Line charts drawn straight with aggdraw (AGG): the pictures every run writes.

A run waits for ``sensors.png`` and ``load_path.png``; matplotlib's import alone takes
about 0.3 s, and these charts need only lines, dashes, markers, ticks, a grid, a legend and
labels. aggdraw (a binding of Anti-Grain Geometry, the renderer of matplotlib's Agg
backend) draws them at the final resolution. The look follows matplotlib's defaults (tab10,
DejaVu Sans, 5 % data margins, "nice" ticks, the legend where it covers the fewest data
points). Inside a console run (``benchmarks/chart_phases.py``) the pendulum's chart takes
18-25 ms of CPU (aggdraw's import 2-3 ms, its ``PIL.ImageColor`` left lazy by
:data:`bezbeam.cli.UNUSED_MODULES`; the PNG 5-7 ms), against 45-52 ms drawn by Pillow.
Kept cheap: the PNG written here with zlib (:func:`png`), no clipping layer unless needed
(``_Axes.draw``), no ``np.union1d`` (which imports ``numpy.ma``), colours as tuples.
"""

from __future__ import annotations

import importlib.util
import math
import os
import struct
import zlib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

RGB = tuple[int, int, int]
COLOURS: tuple[RGB, ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)  # matplotlib's default cycle (tab10)
DPI = 110
BLACK = (0, 0, 0)
WHITE = (255, 255, 255)
GRID = (231, 231, 231)  # matplotlib's grid colour #b0b0b0 at alpha 0.3 on white
LOCATIONS = (  # matplotlib's order of legend places for loc="best"
    "upper right",
    "upper left",
    "lower left",
    "lower right",
    "right",
    "center left",
    "center right",
    "lower center",
    "upper center",
    "center",
)
MINUS = "\u2212"
PNG_LEVEL = 3  # zlib level of the PNG files: as fast as 1 on these charts, the size of Pillow's level 1


def colour(i: int) -> RGB:
    """The ``i``-th colour of the cycle (matplotlib's ``C{i}``)."""
    return COLOURS[i % len(COLOURS)]


@dataclass
class Line:
    """A polyline (``marker`` None) or markers only (``"^"`` triangle, ``"D"`` diamond);
    NaN breaks a line. Widths and sizes in points."""

    x: np.ndarray
    y: np.ndarray
    colour: RGB
    width: float = 1.5
    dashed: bool = False
    marker: str | None = None
    size: float = 6.0
    label: str | None = None


@dataclass
class Panel:
    """One axes: its lines, horizontal reference lines, y label and legend font size."""

    ylabel: str = ""
    lines: list[Line] = field(default_factory=list)
    hlines: list[float] = field(default_factory=list)
    legend_size: float = 10.0

    def plot(self, x: Any, y: Any, colour: RGB, **kw: Any) -> None:
        self.lines.append(Line(np.asarray(x, dtype=float), np.asarray(y, dtype=float), colour, **kw))


def nice_ticks(lo: float, hi: float, bins: int) -> np.ndarray:
    """Ticks inside ``[lo, hi]``: the smallest step of 1, 2, 2.5, 5, 10 times a power of
    ten that gives at most ``bins`` intervals, or a smaller one until two ticks show
    (matplotlib's ``MaxNLocator`` with ``min_n_ticks = 2``)."""
    span = hi - lo
    if not (math.isfinite(span) and span > 0):
        return np.array([lo])
    raw = span / max(bins, 1)
    magnitude = 10.0 ** math.floor(math.log10(raw))
    steps = magnitude * np.array([0.1, 0.2, 0.25, 0.5, 1.0, 2.0, 2.5, 5.0, 10.0, 20.0])
    large = np.flatnonzero(steps >= raw * (1 - 1e-12))
    first = int(large[0]) if len(large) else len(steps) - 1
    ticks = np.array([lo])
    for step in steps[: first + 1][::-1]:
        k0, k1 = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
        ticks = np.arange(k0, k1 + 1) * step
        if len(ticks) >= 2:
            break
    ticks[np.abs(ticks) < float(step) * 1e-9] = 0.0
    return ticks


def tick_labels(ticks: np.ndarray, view: tuple[float, float] | None = None) -> tuple[list[str], str]:
    """The labels of ``ticks`` and the note at the axis' end, as matplotlib's
    ``ScalarFormatter``: an offset (``+1e3``) when every tick shares four or more leading
    digits, a power of ten (``1e−5``) when the largest tick (with an offset: the span of
    the ``view``) is below 1e-4 or from 1e6 on (``axes.formatter.limits``), and the fewest
    decimals that show every tick exactly."""
    locs = np.asarray(ticks, dtype=float)
    if not len(locs):
        return [], ""
    offset = _offset(locs)
    lo, hi = view if view is not None else (float(locs.min()), float(locs.max()))
    big = (hi - lo) if offset else float(np.abs(locs).max())
    order = math.floor(math.log10(big)) if big > 0 else 0
    order = order if order <= -5 or order >= 6 else 0
    values = (locs - offset) / 10.0**order
    span = float(np.ptp(values)) or float(np.max(np.abs(values))) or 1.0
    span_order = math.floor(math.log10(span))
    decimals = max(0, 3 - span_order)
    while decimals >= 0 and np.abs(values - np.round(values, decimals)).max() < 1e-3 * 10.0**span_order:
        decimals -= 1
    decimals += 1
    note = (f"1e{order}" if order else "") + (("+" if offset > 0 else "") + _short(offset) if offset else "")
    return [_number(float(v), decimals) for v in values], note.replace("-", MINUS)


def _offset(locs: np.ndarray) -> float:
    """matplotlib's ``ScalarFormatter`` offset: the leading digits every tick shares,
    when there are at least four of them (``axes.formatter.offset_threshold``)."""
    lmin, lmax = float(locs.min()), float(locs.max())
    if lmin == lmax or lmin <= 0 <= lmax:
        return 0.0
    small, large = sorted([abs(lmin), abs(lmax)])
    top = math.ceil(math.log10(large))
    order = top
    while small // 10.0**order == large // 10.0**order:
        order -= 1
    order += 1
    if (large - small) / 10.0**order <= 1e-2:
        order = top
        while large // 10.0**order - small // 10.0**order <= 1:
            order -= 1
        order += 1
    return (
        math.copysign(1, lmin) * (large // 10.0**order) * 10.0**order if large // 10.0**order >= 1e3 else 0.0
    )


def _short(value: float) -> str:
    """``value`` as matplotlib writes an offset: ``5``, ``1.5e3``."""
    e = math.floor(math.log10(abs(value)))
    m = round(value / 10.0**e, 10)
    significand = f"{m:.0f}" if m % 1 == 0 else f"{m:1.10g}"
    return significand if e == 0 else f"{significand}e{e}"


def _number(value: float, decimals: int) -> str:
    text = f"{value:.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")
    return text.replace("-", MINUS)


def data_limits(values: list[np.ndarray]) -> tuple[float, float]:
    """The finite range of ``values`` widened by 5 % each side (1 each side when empty
    or flat at zero, 5 % of the value when flat elsewhere)."""
    finite = [v[np.isfinite(v)] for v in values]
    finite = [v for v in finite if v.size]
    if not finite:
        return -1.0, 1.0
    lo = min(float(v.min()) for v in finite)
    hi = max(float(v.max()) for v in finite)
    if hi - lo <= 1e-12 * max(abs(lo), abs(hi)):
        pad = 0.05 * abs(lo) if lo else 1.0
        return lo - pad, hi + pad
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


def _font_file() -> str | None:
    """matplotlib's DejaVu Sans, found without importing matplotlib."""
    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.submodule_search_locations:
        path = (
            Path(list(spec.submodule_search_locations)[0]) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        )
        if path.is_file():
            return str(path)
    return None  # pragma: no cover - matplotlib is a dependency


@lru_cache(maxsize=32)
def _font(pixels: float, fill: RGB = BLACK) -> Any:
    import aggdraw

    path = _font_file()
    if path is None:  # pragma: no cover - matplotlib is a dependency
        raise RuntimeError("the charts' font (matplotlib's DejaVuSans.ttf) is missing")
    return aggdraw.Font(fill, path, pixels)


@lru_cache(maxsize=64)
def _pen(colour: RGB, width: float) -> Any:
    import aggdraw

    return aggdraw.Pen(colour, width)


@lru_cache(maxsize=64)
def _brush(colour: RGB) -> Any:
    import aggdraw

    return aggdraw.Brush(colour)


@lru_cache(maxsize=1024)
def _text_size(text: str, pixels: float) -> tuple[float, float]:
    """Width (the advance) and height (ascender to descender) of ``text``, pixels."""
    import aggdraw

    width, height = aggdraw.Draw("L", (1, 1), 255).textsize(text, _font(pixels))
    return float(width), float(height)


@lru_cache(maxsize=16)
def _ink_height(text: str, pixels: float) -> int:
    """The rows of pixels that ``text``'s glyphs cover (a legend's row: ``"Xg"``)."""
    return int(np.count_nonzero((_mask(text, pixels) > 0).any(axis=1)))


def _mask(text: str, pixels: float) -> np.ndarray:
    """The coverage (0..1) of ``text`` drawn horizontally on a surface of its own."""
    import aggdraw

    w, h = _text_size(text, pixels)
    width, height = int(math.ceil(w)) + 2, int(math.ceil(h)) + 2
    surface = aggdraw.Draw("L", (width, height), 255)
    surface.text((1, 1), text, _font(pixels))
    surface.flush()
    gray = np.frombuffer(surface.tobytes(), np.uint8).reshape(height, width)
    return (255 - gray.astype(np.float32)) / 255.0


def _snap(v: float) -> float:
    """A pixel's centre: an axis-aligned rule drawn there stays sharp."""
    return math.floor(v) + 0.5


class _Canvas:
    """The image being drawn (an aggdraw surface), with sizes in points and inches
    turned into pixels; ``text`` anchors as Pillow's (``"ma"``: middle, ascender)."""

    def __init__(self, width: float, height: float, dpi: float) -> None:
        import aggdraw

        self.px_per_in = dpi
        self.width, self.height = round(width * dpi), round(height * dpi)
        self.draw = aggdraw.Draw("RGB", (self.width, self.height), WHITE)
        self._turned: list[tuple[float, float, str, float]] = []  # vertical texts, drawn last

    def layer(self, w: int, h: int) -> _Canvas:
        """A white canvas of ``w`` x ``h`` pixels at this one's resolution (a clipping layer)."""
        return _Canvas(w / self.px_per_in, h / self.px_per_in, self.px_per_in)

    def pt(self, points: float) -> float:
        return points * self.px_per_in / 72.0

    def font(self, points: float, fill: RGB = BLACK) -> Any:
        return _font(self.pt(points), fill)

    def text_size(self, text: str, points: float) -> tuple[float, float]:
        """Width (the advance) and height (ascender to descender) of ``text``, pixels."""
        return _text_size(text, self.pt(points))

    def text(self, xy: tuple[float, float], text: str, points: float, anchor: str, fill: RGB = BLACK) -> None:
        w, h = self.text_size(text, points)
        x = xy[0] - {"l": 0.0, "m": w / 2, "r": w}[anchor[0]]
        y = xy[1] - {"a": 0.0, "m": h / 2, "d": h}[anchor[1]]
        self.draw.text((x, y), text, self.font(points, fill))

    def vertical_text(self, right: float, middle: float, text: str, points: float) -> None:
        """Text turned by 90° (reading upwards), its right edge at ``right``."""
        self._turned.append((right, middle, text, points))

    def line(self, points: Any, fill: RGB, width: float) -> None:
        """A polyline through ``points`` (``[(x, y), ...]`` or an ``(n, 2)`` array)."""
        self.draw.line(np.asarray(points, dtype=float).ravel().tolist(), _pen(fill, width))

    def rule(self, a: tuple[float, float], b: tuple[float, float], fill: RGB, width: float) -> None:
        """A horizontal or vertical line, on pixel centres across it (sharp)."""
        if a[0] == b[0]:
            a, b = (_snap(a[0]), a[1]), (_snap(b[0]), b[1])
        else:
            a, b = (a[0], _snap(a[1])), (b[0], _snap(b[1]))
        self.draw.line((*a, *b), _pen(fill, width))

    def polygon(self, points: list[tuple[float, float]], fill: RGB) -> None:
        self.draw.polygon([v for p in points for v in p], _brush(fill))

    def rectangle(
        self,
        box: tuple[float, float, float, float],
        width: float,
        radius: float = 0.0,
        fill: RGB | None = None,
        outline: RGB = BLACK,
    ) -> None:
        """A rectangle's outline (and fill), its edges on pixel centres; with ``radius``,
        its corners quarter circles (cubic Béziers: aggdraw before 1.4 has no
        ``rounded_rectangle``, and its 1.3 wheels are the ones for older macOS)."""
        x0, y0, x1, y1 = (_snap(v) for v in box)
        pen, brush = _pen(outline, width), (_brush(fill) if fill is not None else None)
        if radius > 0:
            self.draw.path(_rounded(x0, y0, x1, y1, radius), pen, brush)
        elif brush is not None:
            self.draw.rectangle((x0, y0, x1, y1), pen, brush)
        else:
            self.draw.rectangle((x0, y0, x1, y1), pen)

    def pixels(self) -> np.ndarray:
        """The picture: ``(height, width, 3)`` uint8, the vertical texts drawn in."""
        rgb = self._rgb()
        for right, middle, text, points in self._turned:
            _paste_turned(rgb, right, middle, _mask(text, self.pt(points)))
        return rgb

    def _rgb(self) -> np.ndarray:
        """A writable copy of what is drawn so far, ``(height, width, 3)`` uint8."""
        self.draw.flush()
        return np.frombuffer(self.draw.tobytes(), np.uint8).reshape(self.height, self.width, 3).copy()

    def paste(self, layer: np.ndarray, at: tuple[int, int]) -> None:
        """Replace the pixels from ``at`` (x, y) by ``layer``'s (a clipping layer)."""
        rgb = self._rgb()
        x, y = at
        h, w = layer.shape[:2]
        rgb[y : y + h, x : x + w] = layer
        self.draw.frombytes(rgb.tobytes())


ARC = 4.0 * (math.sqrt(2.0) - 1.0) / 3.0  # a cubic Bézier quarter circle's handles, in radii


def _rounded(x0: float, y0: float, x1: float, y1: float, radius: float) -> Any:
    """The outline of a rectangle with quarter-circle corners of ``radius`` (at most
    half its shorter side), as an aggdraw path, clockwise from the top edge."""
    import aggdraw

    r = min(radius, (x1 - x0) / 2, (y1 - y0) / 2)
    k = ARC * r
    path = aggdraw.Path()
    path.moveto(x0 + r, y0)
    path.lineto(x1 - r, y0)
    path.curveto(x1 - r + k, y0, x1, y0 + r - k, x1, y0 + r)
    path.lineto(x1, y1 - r)
    path.curveto(x1, y1 - r + k, x1 - r + k, y1, x1 - r, y1)
    path.lineto(x0 + r, y1)
    path.curveto(x0 + r - k, y1, x0, y1 - r + k, x0, y1 - r)
    path.lineto(x0, y0 + r)
    path.curveto(x0, y0 + r - k, x0 + r - k, y0, x0 + r, y0)
    path.close()
    return path


def _paste_turned(rgb: np.ndarray, right: float, middle: float, mask: np.ndarray) -> None:
    """Black text of coverage ``mask`` turned by 90° onto ``rgb``, its right edge at
    ``right`` and centred on ``middle`` (clipped to the picture)."""
    turned = np.rot90(mask)
    h, w = turned.shape
    x0, y0 = int(round(right - w)), int(round(middle - h / 2))
    xa, ya = max(x0, 0), max(y0, 0)
    xb, yb = min(x0 + w, rgb.shape[1]), min(y0 + h, rgb.shape[0])
    if xa >= xb or ya >= yb:
        return
    cover = turned[ya - y0 : yb - y0, xa - x0 : xb - x0, None]
    region = rgb[ya:yb, xa:xb].astype(np.float32)
    rgb[ya:yb, xa:xb] = (region * (1.0 - cover) + 0.5).astype(np.uint8)


def _pieces(points: np.ndarray) -> list[np.ndarray]:
    """The runs of finite points of a polyline."""
    good = np.isfinite(points).all(axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], good.astype(np.int8), [0]])))
    return [points[a:b] for a, b in zip(edges[::2], edges[1::2]) if b - a >= 1]


def _dashes(points: np.ndarray, on: float, off: float) -> list[np.ndarray]:
    """The dashes (``on`` long, ``off`` apart, pixels) along a polyline."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    starts = np.arange(0.0, s[-1], on + off)
    out = []
    for a in starts:
        b = min(a + on, s[-1])
        inside = (s > a) & (s < b)
        ends = (
            [np.interp(a, s, points[:, k]) for k in (0, 1)],
            [np.interp(b, s, points[:, k]) for k in (0, 1)],
        )
        out.append(np.vstack([ends[0], points[inside], ends[1]]))
    return out


def _dense(points: np.ndarray, spacing: float) -> np.ndarray:
    """Points along a polyline every ``spacing`` pixels or closer (for the legend's place)."""
    if len(points) < 2:
        return points
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    grid = np.sort(np.concatenate([s, np.arange(0.0, s[-1], spacing)]))
    grid = grid[np.concatenate([[True], grid[1:] != grid[:-1]])]  # np.union1d, without its numpy.ma import
    return np.column_stack([np.interp(grid, s, points[:, 0]), np.interp(grid, s, points[:, 1])])


def _fits(
    rules: list[tuple[float, bool, RGB]],
    strokes: list[tuple[np.ndarray, float]],
    w: int,
    h: int,
    margin: float,
) -> bool:
    """Whether grid rules (``(position, vertical, colour)``) and strokes (``(points,
    reach)``: reach the half width or marker radius) keep ``margin`` pixels inside a
    ``w`` x ``h`` box, so that drawing them unclipped changes no pixel outside it."""
    for r, vertical, _ in rules:
        if not margin <= r <= (w if vertical else h) - 1 - margin:
            return False
    for p, reach in strokes:
        if len(p) and not (
            p[:, 0].min() - reach >= margin
            and p[:, 0].max() + reach <= w - 1 - margin
            and p[:, 1].min() - reach >= margin
            and p[:, 1].max() + reach <= h - 1 - margin
        ):
            return False
    return True


def _marker(canvas: _Canvas, x: float, y: float, kind: str, size: float, fill: RGB) -> None:
    r = size / 2.0
    if kind == "D":
        r *= 0.75
        canvas.polygon([(x, y - r), (x + r, y), (x, y + r), (x - r, y)], fill)
    else:  # "^"
        canvas.polygon([(x, y - r), (x + r, y + r), (x - r, y + r)], fill)


class _Axes:
    """A panel placed on the canvas: pixel box ``(x0, y0, x1, y1)`` and data limits."""

    def __init__(
        self,
        canvas: _Canvas,
        box: tuple[float, float, float, float],
        xlim: tuple[float, float],
        ylim: tuple[float, float],
    ) -> None:
        self.canvas, self.box, self.xlim, self.ylim = canvas, box, xlim, ylim

    def to_px(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x0, y0, x1, y1 = self.box
        px = x0 + (x - self.xlim[0]) / (self.xlim[1] - self.xlim[0]) * (x1 - x0)
        py = y1 - (y - self.ylim[0]) / (self.ylim[1] - self.ylim[0]) * (y1 - y0)
        return np.column_stack([px, py])

    def draw(self, panel: Panel, xticks: np.ndarray, yticks: np.ndarray) -> list[np.ndarray]:
        """Grid, reference lines and data, clipped to the box; the data's pixel points.

        Drawn in the box's own coordinates, on a layer of the box's size pasted over the
        canvas, which clips them; when every stroke keeps a few pixels inside the box (the
        5 % data margins: nearly always), straight onto the canvas, shifted by the box's
        corner, which gives the same pixels without a layer's allocation and paste."""
        c = self.canvas
        x0, y0, x1, y1 = (int(round(v)) for v in self.box)
        w, h = x1 - x0, y1 - y0
        shift = np.array([x0, y0], dtype=float)
        thin = c.pt(0.8)
        rules: list[tuple[float, bool, RGB]] = [  # (position, vertical, colour) in the box
            (float(self.to_px(np.array([t]), np.array([0.0]))[0, 0] - x0), True, GRID) for t in xticks
        ]
        rules += [(float(self.to_px(np.array([0.0]), np.array([t]))[0, 1] - y0), False, GRID) for t in yticks]
        rules += [
            (float(self.to_px(np.array([0.0]), np.array([v]))[0, 1] - y0), False, (153, 153, 153))
            for v in panel.hlines
        ]
        strokes: list[tuple[np.ndarray, Line, float]] = []  # (box points, line, reach in pixels)
        seen = []
        for line in panel.lines:
            pts = self.to_px(line.x, line.y) - shift
            if line.marker:
                finite = pts[np.isfinite(pts).all(axis=1)]
                strokes.append((finite, line, c.pt(line.size) / 2))
                seen.append(finite + shift)
                continue
            width = c.pt(line.width)
            for piece in _pieces(pts):
                seen.append(_dense(piece, c.pt(3.0)) + shift)
                pieces = (
                    _dashes(piece, c.pt(3.7 * line.width), c.pt(1.6 * line.width)) if line.dashed else [piece]
                )
                for stroke in pieces:
                    strokes.append(
                        (np.vstack([stroke, stroke]) if len(stroke) == 1 else stroke, line, width / 2)
                    )
        inside = _fits(rules, [(p, reach) for p, _, reach in strokes], w, h, 2.0 + thin)
        target, at = (c, shift) if inside else (c.layer(w, h), np.zeros(2))
        ax, ay = float(at[0]), float(at[1])
        for r, vertical, fill in rules:
            ends = ((r + ax, ay), (r + ax, ay + h - 1)) if vertical else ((ax, r + ay), (ax + w - 1, r + ay))
            target.rule(*ends, fill, thin)
        for p, line, _ in strokes:
            if line.marker:
                for x, y in (p + at).tolist():
                    _marker(target, x, y, line.marker, c.pt(line.size), line.colour)
            else:
                target.line(p + at, line.colour, c.pt(line.width))
        if not inside:
            c.paste(target.pixels(), (x0, y0))
        return seen

    def frame(self, xticks: np.ndarray, yticks: np.ndarray, xlabels: bool) -> float:
        """Spines, ticks and tick labels; returns the x of the widest y label's left edge."""
        c = self.canvas
        x0, y0, x1, y1 = self.box
        width = c.pt(0.8)
        c.rectangle((x0, y0, x1, y1), width)
        tick, pad = c.pt(3.5), c.pt(3.5)
        labels, note = tick_labels(xticks, self.xlim)
        for t, label in zip(xticks, labels):
            px = self.to_px(np.array([t]), np.array([0.0]))[0, 0]
            c.rule((px, y1), (px, y1 + tick), BLACK, width)
            if xlabels:
                c.text((px, y1 + tick + pad), label, 10, "ma")
        if xlabels and note:
            c.text((x1, y1 + tick + pad + c.pt(12)), note, 10, "ra")
        labels, note = tick_labels(yticks, self.ylim)
        left = x0
        for t, label in zip(yticks, labels):
            py = self.to_px(np.array([0.0]), np.array([t]))[0, 1]
            c.rule((x0 - tick, py), (x0, py), BLACK, width)
            c.text((x0 - tick - pad, py), label, 10, "rm")
            left = min(left, x0 - tick - pad - c.text_size(label, 10)[0])
        if note:
            c.text((x0, y0 - c.pt(2)), note, 10, "ld")
        return left

    def legend(self, lines: list[Line], points: float, seen: list[np.ndarray]) -> None:
        """matplotlib's legend: handles and labels in a framed box, at the place of
        :data:`LOCATIONS` that covers the fewest of the data's points."""
        entries = [line for line in lines if line.label]
        if not entries:
            return
        c = self.canvas
        em = c.pt(points)
        handle, gap, border, spacing = 2.0 * em, 0.8 * em, 0.4 * em, 0.5 * em
        row = _ink_height("Xg", em)
        width = 2 * border + handle + gap + max(c.text_size(e.label or "", points)[0] for e in entries)
        height = 2 * border + len(entries) * row + (len(entries) - 1) * spacing
        x0, y0, x1, y1 = self.box
        inset = 0.5 * em
        data = np.vstack(seen) if seen else np.empty((0, 2))
        best, where = None, (x1 - inset - width, y0 + inset)
        for loc in LOCATIONS:
            vertical, _, horizontal = loc.partition(" ") if " " in loc else ("center", "", loc)
            if loc == "center":
                vertical = horizontal = "center"
            left = {"left": x0 + inset, "right": x1 - inset - width}.get(horizontal, (x0 + x1 - width) / 2)
            top = {"upper": y0 + inset, "lower": y1 - inset - height}.get(vertical, (y0 + y1 - height) / 2)
            inside = int(
                np.count_nonzero(
                    (data[:, 0] >= left)
                    & (data[:, 0] <= left + width)
                    & (data[:, 1] >= top)
                    & (data[:, 1] <= top + height)
                )
            )
            if best is None or inside < best:
                best, where = inside, (left, top)
        left, top = where
        c.rectangle(
            (left, top, left + width, top + height),
            c.pt(0.8),
            radius=0.2 * em,
            fill=WHITE,
            outline=(204, 204, 204),
        )
        for i, e in enumerate(entries):
            y = top + border + i * (row + spacing) + row / 2
            hx = left + border
            if e.marker:
                _marker(c, hx + handle / 2, y, e.marker, c.pt(e.size), e.colour)
            else:
                c.line([(hx, y), (hx + handle, y)], e.colour, c.pt(e.width))
            c.text((hx + handle + gap, y), e.label or "", points, "lm")


def _spaced_ticks(c: _Canvas, lim: tuple[float, float], bins: int, length: float) -> np.ndarray:
    """:func:`nice_ticks` for an x axis ``length`` pixels long: at most ``bins`` intervals,
    and fewer while two neighbouring 10-point labels would come closer than half an em
    (long labels such as ``−0.0175``; matplotlib's locator lets them touch)."""
    for n in range(bins, 0, -1):
        ticks = nice_ticks(*lim, n)
        if len(ticks) < 2:
            return ticks
        labels, _ = tick_labels(ticks, lim)
        spacing = length * float(ticks[1] - ticks[0]) / (lim[1] - lim[0])
        if max(c.text_size(label, 10)[0] for label in labels) + c.pt(5) <= spacing:
            return ticks
    return ticks


def render(
    panels: list[Panel],
    width: float,
    height: float,
    xlabel: str = "",
    title: str = "",
    dpi: float = DPI,
) -> np.ndarray:
    """The chart's pixels (``(height, width, 3)`` uint8): ``panels`` stacked, sharing the x
    axis (labelled on the lowest), ``width`` x ``height`` inches, margins fixed in inches
    (room for tick labels, axis labels and a title); the left one wider where the y tick
    labels and the y label would not fit in it (``−0.00075``)."""
    c = _Canvas(width, height, dpi)
    inch = c.px_per_in
    top, bottom = (0.4 if title else 0.2) * inch, c.height - 0.55 * inch
    n = len(panels)
    each = (bottom - top) / (n + 0.08 * (n - 1))
    ys = []  # each panel's (limits, ticks)
    for panel in panels:
        ylim = data_limits([line.y for line in panel.lines] + [np.asarray(panel.hlines, float)])
        ys.append((ylim, nice_ticks(*ylim, max(1, min(9, int(each / c.pt(20)))))))
    widest = max(
        (c.text_size(label, 10)[0] for lim, ticks in ys for label in tick_labels(ticks, lim)[0]), default=0
    )
    labelled = any(panel.ylabel for panel in panels)
    need = widest + c.pt(3.5 + 3.5 + 4 + 2) + (c.text_size("Xg", 10)[1] + 2 if labelled else 0.0)
    left, right = max(0.95 * inch, need), c.width - 0.2 * inch
    xlim = data_limits([line.x for p in panels for line in p.lines])
    xticks = _spaced_ticks(c, xlim, max(1, min(9, int((right - left) / c.pt(30)))), right - left)
    for i, (panel, (ylim, yticks)) in enumerate(zip(panels, ys)):
        y0 = top + i * each * 1.08
        box = (left, y0, right, y0 + each)
        axes = _Axes(c, box, xlim, ylim)
        seen = axes.draw(panel, xticks, yticks)
        edge = axes.frame(xticks, yticks, xlabels=i == n - 1)
        if panel.ylabel:
            c.vertical_text(edge - c.pt(4), y0 + each / 2, panel.ylabel, 10)
        axes.legend(panel.lines, panel.legend_size, seen)
        if i == 0 and title:
            c.text(((left + right) / 2, y0 - c.pt(6)), title, 12, "md")
    if xlabel:
        c.text(((left + right) / 2, bottom + c.pt(3.5 + 3.5 + 10 + 4)), xlabel, 10, "ma")
    return c.pixels()


def png(rgb: np.ndarray, level: int = PNG_LEVEL) -> bytes:
    """The PNG file of the ``(height, width, 3)`` uint8 pixels ``rgb``: rows unfiltered,
    deflated at zlib ``level``.

    Pillow's own writer first imports its BMP, GIF, JPEG, PPM and PNG plugins
    (``Image.preinit``: 12-22 ms CPU at a load of 2-3) and then encodes the pendulum's
    sensors.png with adaptive row filters in 10-20 ms; unfiltered rows of a chart (white
    runs, few colours) deflate at level 3 in 3-4 ms, and the seven pictures of the samples
    checked come to 292 KB, as with Pillow at its level 1."""
    h, w = rgb.shape[:2]
    rows = np.zeros((h, 3 * w + 1), np.uint8)  # each row: filter type 0 (none), then RGB
    rows[:, 1:] = np.asarray(rgb, np.uint8).reshape(h, 3 * w)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8 bits, truecolour, no interlace
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows.data, level))
        + chunk(b"IEND", b"")
    )


def save(rgb: np.ndarray, path: str | os.PathLike[str]) -> None:
    """Write the PNG of the pixels ``rgb`` (:func:`png`) atomically (:func:`bezbeam.io.files.atomic_write`: a
    failure is an ``OutputError`` naming ``path``, and leaves no temporary file)."""
    from ..io.files import atomic_write

    atomic_write(path, png(rgb))
