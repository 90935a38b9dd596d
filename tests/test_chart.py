"""The run's pictures drawn with aggdraw (:mod:`bezbeam.viz.chart`): ticks and labels
against matplotlib's own locator and formatter, lines where the data puts them, dashes,
gaps at NaN, joints, the legend away from the data, clipping, and the files of a run
(read back by Pillow's own PNG decoder)."""

import numpy as np
import pytest
from PIL import Image

from bezbeam.viz import chart, plots

ticker = pytest.importorskip("matplotlib.ticker")


def _ranges(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        e = float(rng.integers(-8, 8))
        lo = rng.uniform(-1, 1) * 10.0**e
        hi = lo + 10.0 ** rng.uniform(-5, 0.5) * 10.0**e
        yield lo, hi, int(rng.integers(2, 10))


def test_ticks_are_matplotlibs_maxnlocator():
    for lo, hi, bins in _ranges(1500, 1):
        ref = ticker.MaxNLocator(nbins=bins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        ref = ref[(ref >= lo) & (ref <= hi)]
        mine = chart.nice_ticks(lo, hi, bins)
        assert len(mine) == len(ref) and np.allclose(mine, ref, rtol=1e-9, atol=1e-9 * (hi - lo)), (
            lo,
            hi,
            bins,
        )


def test_tick_labels_are_matplotlibs_scalarformatter():
    """Labels and the axis note (offset, power of ten), unicode minus included."""
    for lo, hi, bins in _ranges(1500, 2):
        ticks = ticker.MaxNLocator(nbins=bins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        ticks = ticks[(ticks >= lo) & (ticks <= hi)]
        formatter = ticker.ScalarFormatter()
        formatter.create_dummy_axis()
        formatter.axis.set_view_interval(lo, hi)
        labels = formatter.format_ticks(ticks)
        assert chart.tick_labels(ticks, (lo, hi)) == (labels, formatter.get_offset()), (lo, hi)


def test_tick_labels_examples():
    assert chart.tick_labels(np.array([-0.1, -0.05, 0.0])) == (["\u22120.10", "\u22120.05", "0.00"], "")
    assert chart.tick_labels(np.array([0.0, 2e-5, 4e-5])) == (["0", "2", "4"], "1e\u22125")


def test_data_limits_widen_by_five_percent_and_survive_flat_or_empty_data():
    assert chart.data_limits([np.array([0.0, 1.0]), np.array([0.5, np.nan])]) == pytest.approx((-0.05, 1.05))
    assert chart.data_limits([np.zeros(4)]) == (-1.0, 1.0)
    assert chart.data_limits([np.full(3, 2.0)]) == pytest.approx((1.9, 2.1))
    assert chart.data_limits([np.array([np.nan])]) == (-1.0, 1.0)


def _box(width, height, title=False):
    """The axes' pixel box of a one-panel chart (the fixed margins of chart.render)."""
    dpi = chart.DPI
    return 0.95 * dpi, (0.4 if title else 0.2) * dpi, width * dpi - 0.2 * dpi, height * dpi - 0.55 * dpi


def _pixels(image, colour, tolerance=60):
    a = np.asarray(image.convert("RGB") if hasattr(image, "convert") else image, dtype=int)
    near = np.abs(a - np.array(colour)).sum(axis=2) < tolerance
    rows, cols = np.nonzero(near)
    return cols + 0.5, rows + 0.5  # pixel centres


def test_a_line_lands_where_its_data_puts_it():
    """y = x on [0, 1] with limits [-0.05, 1.05] both ways: every pixel of the line's
    colour lies within its half width (plus the antialiasing pixel) of the image of the
    diagonal, which it covers end to end."""
    panel = chart.Panel()
    panel.plot([0.0, 1.0], [0.0, 1.0], chart.colour(3))
    image = chart.render([panel], 6, 4)
    assert image.shape == (440, 660, 3) and image.dtype == np.uint8
    x0, y0, x1, y1 = _box(6, 4)
    a = np.array([x0 + (x1 - x0) * 0.05 / 1.1, y1 - (y1 - y0) * 0.05 / 1.1])  # (0, 0)
    b = np.array([x0 + (x1 - x0) * 1.05 / 1.1, y1 - (y1 - y0) * 1.05 / 1.1])  # (1, 1)
    px, py = _pixels(image, chart.colour(3))
    d = b - a
    along = ((px - a[0]) * d[0] + (py - a[1]) * d[1]) / (d @ d)
    across = np.abs((px - a[0]) * d[1] - (py - a[1]) * d[0]) / np.hypot(*d)
    half_width = 1.5 * chart.DPI / 72 / 2
    assert across.max() < half_width + 1.0
    assert along.min() < 0.01 and along.max() > 0.99


def test_dashes_leave_gaps_and_nan_breaks_a_line():
    panel = chart.Panel()
    panel.plot([0.0, 1.0], [1.0, 1.0], chart.colour(0), dashed=True)
    panel.plot([0.0, 0.4, np.nan, 0.6, 1.0], [0.0] * 5, chart.colour(1))
    image = chart.render([panel], 6, 4)
    x0, y0, x1, y1 = _box(6, 4)
    px, _ = _pixels(image, chart.colour(0))
    covered = np.unique(px.astype(int)).size / (0.909 * (x1 - x0))  # the data spans 1/1.1 of the box
    assert 0.55 < covered < 0.85  # on 3.7, off 1.6 line widths: 70 %
    px, _ = _pixels(image, chart.colour(1))
    u = -0.05 + 1.1 * (px - x0) / (x1 - x0)
    assert not np.any((u > 0.42) & (u < 0.58))
    assert u.min() < 0.01 and u.max() > 0.99


def _legend_centre(image):
    px, py = _pixels(image, (204, 204, 204), tolerance=12)  # the legend's frame
    return px.mean(), py.mean()


@pytest.mark.parametrize(
    ("x", "y", "left", "top"),
    [([0, 1], [0, 1], True, True), ([0, 1], [1, 0], False, True), ([0, 0.3, 1], [1, 1, 1], False, False)],
)
def test_the_legend_goes_where_it_covers_the_least_data(x, y, left, top):
    panel = chart.Panel()
    panel.plot(x, y, chart.colour(0), label="a line")
    panel.plot([0.0], [0.0], chart.colour(1), marker="^", label="a point")
    image = chart.render([panel], 6, 4)
    x0, y0, x1, y1 = _box(6, 4)
    cx, cy = _legend_centre(image)
    assert (cx < (x0 + x1) / 2) == left and (cy < (y0 + y1) / 2) == top


def test_plot_sensors_and_load_path_write_the_run_pictures(tmp_path):
    t = np.linspace(0.0, 1.0, 41)
    columns = {"t": t, "tip_ux": -(t**2), "tip_uy": np.sin(3 * t), "kinetic": t, "total": 0 * t}
    plots.plot_sensors(columns, tmp_path / "sensors.png", title="a title")
    plots.plot_sensors(
        {k: columns[k] for k in ("t", "tip_ux", "tip_uy")}, tmp_path / "static.png", static=True
    )
    unstable = (t > 0.3) & (t < 0.6)
    plots.plot_load_path(
        t,
        {"tip": np.column_stack([columns["tip_ux"], columns["tip_uy"]])},
        tmp_path / "load_path.png",
        stability=unstable.astype(int),
        limit_rows=np.array([12, 24]),
        bifurcation_rows=np.array([30]),
        title="a title",
    )
    sizes = {
        name: Image.open(tmp_path / name).size for name in ("sensors.png", "static.png", "load_path.png")
    }
    assert sizes == {"sensors.png": (770, 704), "static.png": (770, 352), "load_path.png": (704, 484)}
    assert not list(tmp_path.glob(".*"))  # written atomically: no temporary left
    black = _pixels(Image.open(tmp_path / "load_path.png"), (0, 0, 0), tolerance=30)[0].size
    assert black > 0  # frame, text and markers


@pytest.mark.parametrize(
    "columns",
    [
        {"t": np.array([0.0]), "a_ux": np.array([0.0]), "a_uy": np.array([0.0])},
        {
            "t": np.linspace(0, 1, 5),
            "a_ux": np.array([0, np.nan, np.inf, 1, 2.0]),
            "a_uy": np.full(5, np.nan),
        },
        {
            "t": np.linspace(0, 1e7, 5),
            "a_ux": np.linspace(1e9, 1e9 + 1, 5),
            "a_uy": np.linspace(-5e6, 3e8, 5),
        },
        {"t": np.linspace(0, 1, 5)},
    ],
    ids=["one state", "nan and inf", "large and offset", "no sensor"],
)
def test_degenerate_data_still_gives_a_picture(tmp_path, columns):
    plots.plot_sensors(columns, tmp_path / "sensors.png", static=True, title="t")
    sensors = {
        k[:-3]: np.column_stack([columns[k], columns[k[:-1] + "y"]]) for k in columns if k.endswith("_ux")
    }
    plots.plot_load_path(columns["t"], sensors, tmp_path / "load_path.png", limit_rows=np.array([0]))
    assert Image.open(tmp_path / "sensors.png").size == (770, 352)
    assert Image.open(tmp_path / "load_path.png").size == (704, 484)


def test_png_writer_round_trips_through_pillows_reader(tmp_path):
    """chart.png (unfiltered rows, zlib) read back by Pillow's own PNG decoder gives the
    pixels written, and the file holds only IHDR, IDAT and IEND, as Pillow's writer did."""
    rng = np.random.default_rng(3)
    noise = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    panel = chart.Panel("y", legend_size=8)
    panel.plot(np.linspace(0, 1, 101), np.sin(np.linspace(0, 6, 101)), chart.colour(0), label="sin")
    for image in (noise, chart.render([panel], 6, 4, "x", "a title"), np.full((3, 5, 3), 7, np.uint8)):
        path = tmp_path / "a.png"
        chart.save(image, path)
        back = Image.open(path)
        assert back.format == "PNG" and back.mode == "RGB" and back.size == image.shape[1::-1]
        assert np.array_equal(np.asarray(back), image)
        data, kinds, i = path.read_bytes(), [], 8
        while i < len(data):
            (n,) = np.frombuffer(data[i : i + 4], ">u4")
            kinds.append(data[i + 4 : i + 8])
            i += 12 + int(n)
        assert kinds == [b"IHDR", b"IDAT", b"IEND"]


def test_a_polyline_is_joined_at_its_sharp_turns():
    """A zigzag of 1.5-point strokes: the pixels at and around every vertex carry the
    line's colour (the strokes are joined there, no notch at a turn), and away from the
    vertices (where a mitred joint reaches further) the line stays within its half width
    (plus the antialiasing pixel) of the path."""
    panel = chart.Panel()
    x = np.linspace(0.0, 1.0, 9)
    y = (np.arange(9) % 2).astype(float)
    panel.plot(x, y, chart.colour(0))
    image = chart.render([panel], 6, 4)
    x0, y0, x1, y1 = _box(6, 4)
    vx = x0 + (x1 - x0) * (x + 0.05) / 1.1
    vy = y1 - (y1 - y0) * (y + 0.05) / 1.1
    a = image.astype(int)
    for px, py in zip(vx[1:-1], vy[1:-1]):  # each turn's pixel and its neighbours
        patch = a[int(py) - 1 : int(py) + 2, int(px) - 1 : int(px) + 2]
        assert (np.abs(patch - np.array(chart.colour(0))).sum(axis=2) < 120).sum() >= 3, (px, py)
    px, py = _pixels(image, chart.colour(0))
    points = np.column_stack([px, py])
    far = np.hypot(points[:, :1] - vx, points[:, 1:] - vy).min(axis=1) > 6.0
    points = points[far]
    d = np.full(len(points), np.inf)
    for (ax, ay), (bx, by) in zip(np.column_stack([vx, vy])[:-1], np.column_stack([vx, vy])[1:]):
        ab = np.array([bx - ax, by - ay])
        t = np.clip(((points - [ax, ay]) @ ab) / (ab @ ab), 0.0, 1.0)
        d = np.minimum(d, np.hypot(*(points - [ax, ay] - t[:, None] * ab).T))
    assert d.max() < 1.5 * chart.DPI / 72 / 2 + 1.0


def test_the_data_drawn_unclipped_or_on_a_clipping_layer_gives_the_same_pixels(monkeypatch):
    """Lines, dashes, a gap, markers and a reference line, drawn straight onto the canvas
    (they keep inside the box) and forced onto the clipping layer: the same picture (a
    few pixels differ by a level or four, AGG's accumulation of coverage); a
    marker at the data's corner of a small panel reaches over the box and is clipped."""
    panel = chart.Panel("y", hlines=[0.0])
    t = np.linspace(0.0, 1.0, 301)
    panel.plot(t, np.sin(7 * t), chart.colour(0), label="a")
    panel.plot(t, np.cos(5 * t), chart.colour(1), dashed=True, label="b")
    panel.plot([0.2, 0.5, np.nan, 0.7], [0.1, -0.5, 0.0, 0.9], chart.colour(2), width=1.8)
    panel.plot([0.5], [0.5], (0, 0, 0), marker="D", label="c")
    fits, original = [], chart._fits
    monkeypatch.setattr(chart, "_fits", lambda *a: fits.append(original(*a)) or fits[-1])
    direct = np.asarray(chart.render([panel], 6, 4, "x", "t"))
    assert fits == [True]
    monkeypatch.setattr(chart, "_fits", lambda *a: False)
    layered = chart.render([panel], 6, 4, "x", "t")
    differ = np.abs(direct.astype(int) - layered).max(axis=2)
    assert differ.max() <= 4 and np.count_nonzero(differ) < 1e-4 * differ.size  # AGG's rounding
    monkeypatch.undo()
    small = chart.Panel()
    small.plot([0.0, 1.0], [0.0, 1.0], chart.colour(3), marker="^", size=30)
    image = chart.render([small], 3, 1.2)
    x0, y0, x1, y1 = _box(3, 1.2)
    px, py = _pixels(image, chart.colour(3))
    assert px.size and px.min() > x0 and px.max() < x1 and py.min() > y0 and py.max() < y1


def test_dense_points_are_the_union_of_vertices_and_the_spacing():
    rng = np.random.default_rng(4)
    points = np.cumsum(rng.normal(size=(50, 2)) * 5, axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    grid = np.union1d(s, np.arange(0.0, s[-1], 2.0))
    expected = np.column_stack([np.interp(grid, s, points[:, 0]), np.interp(grid, s, points[:, 1])])
    assert np.array_equal(chart._dense(points, 2.0), expected)


def test_x_tick_labels_never_touch_and_fitting_ones_keep_matplotlibs_ticks():
    """The x axis of the arch's load path (-0.0207 .. 0.0010, 6.4 inches wide): matplotlib's
    locator puts nine labels such as −0.0175 side by side, touching; the chart takes fewer
    ticks until every pair of neighbours is at least half an em apart. On the pendulum's
    time axis (labels of three characters) the ticks are the locator's own."""
    canvas = chart._Canvas(6.4, 4.4, chart.DPI)
    length = (6.4 - 0.95 - 0.2) * chart.DPI
    bins = max(1, min(9, int(length / canvas.pt(30))))
    lim = (-0.0207, 0.0010)
    crowded = chart.nice_ticks(*lim, bins)
    ticks = chart._spaced_ticks(canvas, lim, bins, length)
    assert len(ticks) < len(crowded)
    labels, _ = chart.tick_labels(ticks, lim)
    widths = [canvas.text_size(label, 10)[0] for label in labels]
    centres = [length * (t - lim[0]) / (lim[1] - lim[0]) for t in ticks]
    gaps = [(b - a) - (wa + wb) / 2 for a, b, wa, wb in zip(centres, centres[1:], widths, widths[1:])]
    assert min(gaps) >= canvas.pt(5) - 1e-9
    labels, _ = chart.tick_labels(crowded, lim)
    widths = [canvas.text_size(label, 10)[0] for label in labels]
    step = length * (crowded[1] - crowded[0]) / (lim[1] - lim[0])
    assert max(widths) + canvas.pt(5) > step  # the locator's own would have touched
    time_axis = (-0.05, 1.05)
    assert np.array_equal(
        chart._spaced_ticks(canvas, time_axis, bins, length), chart.nice_ticks(*time_axis, bins)
    )


def test_wide_y_tick_labels_widen_the_left_margin_so_the_y_label_stays_on_the_picture():
    """y data of -0.00088 .. 0.00059 (labels such as −0.00075, as an imported bracket's
    run gave): the y label reading upwards stays whole on the picture, clear of its left
    edge and of the tick labels; y labels that fit keep the margin of 0.95 inches."""
    t = np.linspace(0.0, 1.0, 201)
    panel = chart.Panel("displacement [m]")
    panel.plot(t, 0.00074 * np.sin(20 * t) - 0.00015, chart.colour(0))
    image = chart.render([panel], 7, 3.2, "t [s]")
    dark = np.flatnonzero((image.astype(int).sum(axis=2) < 300).any(axis=0))
    assert dark.min() >= 2  # nothing drawn at the picture's edge
    gap = np.flatnonzero(np.diff(dark) > 1)
    assert gap.size and dark[gap[0]] - dark.min() >= 8  # the label's column, then a gap
    narrow = chart.Panel("displacement [m]")
    narrow.plot(t, t, chart.colour(0))
    x0 = _box(7, 3.2)[0]
    column = chart.render([narrow], 7, 3.2, "t [s]")[:, int(x0)].astype(int)
    frame = np.flatnonzero(column.sum(axis=1) < 100)
    assert frame.size > 100  # the left spine where the fixed margin puts it
