"""Regenerate the gallery pictures in docs/images from the shipped samples.

    .venv/bin/python docs/gen_gallery.py          # after `make demo` (reuses results/)

Pictures: the pendulum frame and sensor plot (results/pendulum), the Figure 2
comparison (results/figure2), the sensor plots of the arch, the SVG frame and the DXF
hook (results/arch, results/frame, results/hook), the dt convergence sweep
(results/pendulum_dt), the load path of the snapping arch (results/arch_snap), and drawings of the arch control net and of the imported CAD
samples, the flying spaghetti's flight (results/spaghetti, run here if missing) and the
two linkages with rigid bodies (four_bar.toml, linkage.toml, run here), made here.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"
COPIES = {
    "results/pendulum/frames/frame_0055.png": "pendulum_frame.png",
    "results/pendulum/sensors.png": "pendulum_sensors.png",
    "results/figure2/compare.png": "figure2.png",
    "results/arch/sensors.png": "arch_sensors.png",
    "results/frame/sensors.png": "frame_sensors.png",
    "results/hook/sensors.png": "hook_sensors.png",
    "results/pendulum_dt/convergence.png": "pendulum_dt_convergence.png",
    "results/arch_snap/load_path.png": "arch_snap_load_path.png",
}


def _pyplot():
    """matplotlib.pyplot, drawing off-screen (Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, target: Path, dpi: int = 100) -> None:
    """``fig`` laid out, written to ``target`` and closed."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(target, dpi=dpi)
    plt.close(fig)


def _beam_axis(problem) -> list:
    """Sensors along the beam's axis: every element at x = 0, 1/4, 1/2, 3/4 and the end."""
    from bezbeam.solver.problem import Sensor

    n = problem.mesh.n_elements
    return [Sensor("axis", e, x) for e in range(n) for x in (0.0, 0.25, 0.5, 0.75)] + [
        Sensor("axis", n - 1, 1.0)
    ]


def _in_time(ax, ylabel: str, legend: bool = True) -> None:
    """A plot over time: its labels, the legend (``legend``) and a light grid."""
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)
    if legend:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _exudyn_w(ax, ref: dict, label: str) -> None:
    """Exudyn's reference ``w`` (tests/data/exudyn_references.json), mm, open circles."""
    ax.plot(ref["times"], 1e3 * np.asarray(ref["values"]["w"]), "o", color="k", ms=4, mfc="none", label=label)


def draw_net(source: Path, target: Path) -> None:
    """The Bézier control net of every element and the axis it spans."""

    from bezbeam.io.dofs import read_dofs
    from bezbeam.isogeo import evaluate

    nets = read_dofs(source).dofs
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3))
    t = np.linspace(0, 1, 40)
    for k, net in enumerate(nets):
        axis = evaluate(net[[1, 2, 3, 5]], t)
        ax.plot(axis[:, 0], axis[:, 1], "k-", lw=1.5, label="axis" if k == 0 else None)
        ax.plot(
            *net[[1, 2, 3, 5]].T,
            "o--",
            color="tab:blue",
            ms=3,
            lw=0.8,
            label="P1-P2-P3-P5" if k == 0 else None,
        )
        for a, b in ((1, 0), (5, 4)):
            ax.plot(
                *net[[a, b]].T,
                "-",
                color="tab:orange",
                lw=0.8,
                label="directors P1-P0, P5-P4" if k == 0 and a == 1 else None,
            )
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="lower center")
    ax.set_title(f"{source.name}: {len(nets)} Bézier elements, C1")
    _save(fig, target, dpi=110)


def draw_cad(target: Path) -> None:
    """The three CAD samples as imported: cubic segments and their control polygons."""

    from bezbeam.io.cad import read_cad
    from bezbeam.io.cad.chains import import_curves
    from bezbeam.isogeo import as_chain, evaluate

    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
    t = np.linspace(0, 1, 40)
    for ax, name in zip(axes, ("frame.svg", "hook.dxf", "arch.step")):
        path = ROOT / "samples" / "cad" / name
        result = import_curves(str(path), read_cad(path), scale=0.001)
        for curve in result.curves:
            for seg in as_chain(curve.points):
                ax.plot(*evaluate(seg, t).T, "k-", lw=1.5)
                ax.plot(*seg.T, "o--", color="tab:blue", ms=3, lw=0.7)
        ax.set_aspect("equal")
        ax.set_title(f"{name}: {len(result.curves)} curve(s)", fontsize=9)
    _save(fig, target)


def _axis(quads: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The beam axis of a VTK body: the middle of each quad's two cross-section edges."""
    return np.r_[
        0.5 * (points[quads[:, 0]] + points[quads[:, 3]]),
        0.5 * (points[quads[-1:, 1]] + points[quads[-1:, 2]]),
    ]


def draw_buckling(target: Path) -> None:
    """The column's three buckling modes (results/column_buckling, from `make demo`)."""
    import json

    import meshio

    out = ROOT / "results" / "column_buckling"
    factors = json.loads((out / "summary.json").read_text())["buckling_load_factors"]
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(factors), figsize=(7, 3.6), sharey=True)
    for k, (ax, factor) in enumerate(zip(axes, factors)):
        mesh = meshio.read(out / "buckling" / f"buckling_{k + 1:06d}.vtu")
        quads, p = mesh.cells_dict["quad"], mesh.points[:, :2]
        d = mesh.point_data["displacement"][:, :2]
        reference, shape = _axis(quads, p - d), _axis(quads, d)  # the points are displaced
        ax.plot(*reference.T, "k--", lw=1)
        ax.plot(*(reference + 0.25 / np.abs(shape).max() * shape).T, "-", color="tab:red", lw=2)
        euler = 0.8636 * (2 * k + 1) ** 2
        ax.set_title(f"mode {k + 1}: {factor:.4g}\n(Euler {euler:.4g})", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.4, 0.4)
    _save(fig, target)


def draw_spaghetti(target: Path) -> None:
    """The flying spaghetti tumbling: the beam's axis every 0.5 s of its 10 s flight,
    from its VTK series (the run is made here into results/spaghetti if missing)."""
    import xml.etree.ElementTree as ET

    import meshio

    import bezbeam

    out = ROOT / "results" / "spaghetti"
    if not (out / "beam.pvd").exists():
        bezbeam.run(bezbeam.load(ROOT / "samples" / "spaghetti.toml"), out)
    series = [
        (float(d.get("timestep")), out / str(d.get("file")))
        for d in ET.parse(out / "beam.pvd").getroot().iter("DataSet")
    ]
    shown = [(t, f) for t, f in series if abs(t / 0.5 - round(t / 0.5)) < 1e-6]
    plt = _pyplot()
    cmap = plt.get_cmap("viridis")
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for t, f in shown:
        axis = _axis(meshio.read(f).cells_dict["quad"], meshio.read(f).points[:, :2])
        ax.plot(*axis.T, "-", color=cmap(t / 10.0), lw=2)
        ax.annotate(f"{t:g}", axis[-1], fontsize=7, color="0.3")
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(
        "flying spaghetti (samples/spaghetti.toml): its axis every 0.5 s (t in s at the end x = 0, y = 8 started)",
        fontsize=9,
    )
    _save(fig, target)


def _exudyn(name: str) -> dict:
    import json

    return json.loads((ROOT / "tests" / "data" / "exudyn_references.json").read_text())[name]


def draw_spinup(target: Path) -> None:
    """The spin-up beam: the tip's deflection in the hub frame, bezbeam (the sample as
    shipped) beside Exudyn's converged reference (tests/data/exudyn_references.json)."""

    import bezbeam

    solution = bezbeam.simulate(bezbeam.load(ROOT / "samples" / "spinup.toml"))
    t = solution.t
    angle = np.where(
        t < 15,
        4 / 15 * (t**2 / 2 + (15 / (2 * np.pi)) ** 2 * (np.cos(2 * np.pi * t / 15) - 1)),
        4 * (t - 7.5),
    )
    tip = solution.sensors["end"]
    w = -np.sin(angle) * tip[:, 0] + np.cos(angle) * tip[:, 1]
    ref = _exudyn("spinup")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.plot(t, 1e3 * w, "-", color="tab:blue", label="bezbeam, 32 Bézier elements, dt 0.01 s")
    _exudyn_w(ax, ref, f"Exudyn GE beam, {ref['elements']} elements (converged)")
    _in_time(ax, "tip deflection in the hub frame (mm)")
    _save(fig, target)


def draw_slider_crank(target: Path) -> None:
    """The slider-crank: the rod every 5 ms of one revolution at full speed, and its
    midpoint deflection against Exudyn's reference."""

    import bezbeam
    from bezbeam.study.simulate import prepare, solve

    setup = prepare(bezbeam.load(ROOT / "samples" / "slider_crank.toml"))
    solution = solve(setup, keep_states=True)
    start, end, mid = (solution.sensors[k] for k in ("start", "end", "p2"))
    chord = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
    rel = mid - 0.5 * (start + end)
    w = chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]
    ref = _exudyn("slider_crank")
    plt = _pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.4), gridspec_kw={"width_ratios": [1.2, 1]})
    problem = setup.problem
    along = _beam_axis(problem)
    cmap = plt.get_cmap("viridis")
    for t, q, _ in solution.states or []:
        if 0.2 - 1e-9 <= t <= 0.24 + 1e-9 and abs(t * 200 - round(t * 200)) < 1e-6:
            xy = problem.positions(q, along)
            a.plot(xy[:, 0], xy[:, 1], "-", color=cmap((t - 0.2) / 0.04), lw=1.5)
            a.plot(*xy[-1], "s", color=cmap((t - 0.2) / 0.04), ms=5)
    phi = np.linspace(0, 2 * np.pi, 100)
    a.plot(-0.15 + 0.15 * np.cos(phi), 0.15 * np.sin(phi), ":", color="0.5", lw=1)
    a.set_aspect("equal")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.set_title("the rod every 5 ms (t = 0.20-0.24 s), the slider a square", fontsize=9)
    b.plot(solution.t, 1e3 * w, "-", color="tab:blue", label="bezbeam, 16 elements")
    _exudyn_w(b, ref, f"Exudyn GE beam, {ref['elements']} elements")
    _in_time(b, "rod midpoint deflection (mm)")
    _save(fig, target)


def draw_mechanism(sample: str, target: Path, every: float = 0.1) -> None:
    """A mechanism with rigid bodies (four_bar.toml, linkage.toml): the beam's axis and
    the bodies' outlines every ``every`` s of the run, and the bodies' angles."""

    import bezbeam
    from bezbeam.study.mechanism import body_shapes
    from bezbeam.study.simulate import prepare, solve

    setup = prepare(bezbeam.load(ROOT / "samples" / sample))
    solution = solve(setup, keep_states=True)
    problem = setup.problem
    shapes = body_shapes(problem)
    assert shapes is not None
    along = _beam_axis(problem)
    t_end = float(solution.t[-1])
    plt = _pyplot()
    cmap = plt.get_cmap("viridis")
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(14, 3.8), gridspec_kw={"width_ratios": [1.2, 1, 1]})
    for t, q, _ in solution.states or []:
        if abs(t / every - round(t / every)) > 1e-6:
            continue
        colour = cmap(t / t_end)
        xy = problem.positions(q, along)
        a.plot(xy[:, 0], xy[:, 1], "-", color=colour, lw=1.5)
        points, cells, _ = shapes.polygons(q)
        for cell in cells:
            a.fill(*points[cell].T, facecolor=colour, alpha=0.12, edgecolor=colour, lw=0.8)
    a.set_aspect("equal")
    a.set_xlabel("x (m)")
    a.set_ylabel("y (m)")
    a.set_title(f"{sample}: the coupler and the bodies every {every:g} s", fontsize=9)
    for name, pose in solution.bodies.items():
        b.plot(solution.t, np.degrees(pose[:, 2]), "-", label=f"{name} angle")
    _in_time(b, "angle (degrees, unwrapped)")
    start, end, mid = (solution.sensors[k] for k in ("start", "end", "p2"))
    chord = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
    rel = mid - start
    c.plot(solution.t, 1e3 * (chord[:, 0] * rel[:, 1] - chord[:, 1] * rel[:, 0]), "-", color="tab:blue")
    _in_time(c, "coupler midpoint off the chord B-C (mm)", legend=False)
    _save(fig, target)


def main() -> None:
    IMAGES.mkdir(parents=True, exist_ok=True)
    for source, name in COPIES.items():
        path = ROOT / source
        if path.exists():
            shutil.copyfile(path, IMAGES / name)
        else:
            print(f"missing {source}: run `make demo` first")
    draw_net(ROOT / "samples" / "arch_net.json", IMAGES / "arch_net.png")
    draw_cad(IMAGES / "cad_samples.png")
    draw_spaghetti(IMAGES / "spaghetti.png")
    draw_buckling(IMAGES / "column_buckling.png")
    draw_spinup(IMAGES / "spinup.png")
    draw_slider_crank(IMAGES / "slider_crank.png")
    draw_mechanism("four_bar.toml", IMAGES / "four_bar.png")
    draw_mechanism("linkage.toml", IMAGES / "linkage.png")


if __name__ == "__main__":
    main()
