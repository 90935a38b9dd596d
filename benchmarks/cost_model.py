"""Calibrate the cost model of the announced estimates (``bezbeam.study.estimate``).

Measures, on this machine, for the pendulum sample meshed with N elements: the set-up
(``prepare``: meshing, assembly, the engine with its factorisation; numba's cache warm),
the time of a dynamic step of each engine (a run of the sample's settings: dt = 1e-3 s,
energies every step, the VTK series every 10 steps), of a static load step (the
pendulum clamped, E = 2e11 Pa: a few Newton iterations a step) and of a mode (``count``
modes of that cantilever), and fits ``seconds = a + b N`` (least squares, relative
errors). The constants ``COST_*`` in ``bezbeam/vocabulary.py`` are these fits, rounded
up; the N of each kind are where its runs stay short.

The import of a CAD file (``COST_IMPORT_S``) is fitted in the file's size instead,
``seconds = a + b MB`` for each reader (SVG, DXF, IGES, STEP, BREP, .geo):
``bezbeam import`` in a fresh process, as a user runs it, on drawings made here of 500
to 8,000 unit lines on a grid (each a curve, within the segment limit; STEP, IGES and
BREP written by gmsh), the SVG and DXF padded with text entities (read, then ignored).

    PYTHONPATH=src python benchmarks/cost_model.py [setup step_compiled step_numpy static_step mode]
                                                   [import_svg import_dxf import_iges import_step ...]
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from bezbeam.io.scenario import parse_scenario, read_scenario
from bezbeam.study.run import run
from bezbeam.study.simulate import prepare, solve

ROOT = Path(__file__).resolve().parents[1]
PENDULUM = ROOT / "samples" / "pendulum.toml"

SIZES = {
    "setup": [16, 1000, 4000, 8000],
    "step_compiled": [16, 1000, 4000, 8000],
    "step_numpy": [16, 250, 1000, 2000],
    "static_step": [16, 250, 1000],
    "mode": [16, 1000, 4000],
}
IMPORTS = {  # (lines, text entities of padding) of each drawing
    "import_svg": [(500, 0), (2000, 20_000), (4000, 60_000), (8000, 120_000)],
    "import_dxf": [(500, 0), (2000, 40_000), (4000, 80_000), (8000, 160_000)],
    "import_step": [(500, 0), (2000, 0), (4000, 0), (8000, 0)],
    "import_iges": [(500, 0), (2000, 0), (4000, 0), (8000, 0)],
    "import_brep": [(500, 0), (2000, 0), (4000, 0), (8000, 0)],
    "import_geo": [(500, 0), (2000, 0), (4000, 0), (8000, 0)],
}


def drawing(kind: str, folder: Path, lines: int, texts: int) -> Path:
    """A drawing of ``lines`` unit lines on a grid (2 apart) and ``texts`` text entities."""
    k = math.ceil(math.sqrt(lines))
    grid = [(2.0 * (i % k), 2.0 * (i // k)) for i in range(lines)]
    suffix = {"iges": "igs"}.get(kind.removeprefix("import_"), kind.removeprefix("import_"))
    path = folder / f"{kind}_{lines}_{texts}.{suffix}"
    if suffix == "svg":
        with path.open("w") as f:
            f.write(
                '<svg xmlns="http://www.w3.org/2000/svg" width="1000mm" height="1000mm" viewBox="0 0 1000 1000">\n'
            )
            f.writelines(f'<path d="M {x} {y} L {x + 1} {y}"/>\n' for x, y in grid)
            f.writelines(f'<text x="{i % 900}" y="{i % 700}">note {i}</text>\n' for i in range(texts))
            f.write("</svg>\n")
    elif suffix == "dxf":
        import ezdxf

        doc = ezdxf.new()
        msp = doc.modelspace()
        for x, y in grid:
            msp.add_line((x, y), (x + 1, y))
        for i in range(texts):
            msp.add_text(f"note {i}", dxfattribs={"insert": (i % 900, i % 700)})
        doc.saveas(path)
    elif suffix == "geo":
        with path.open("w") as f:
            for i, (x, y) in enumerate(grid):
                f.write(f"Point({2 * i + 1}) = {{{x}, {y}, 0}};\nPoint({2 * i + 2}) = {{{x + 1}, {y}, 0}};\n")
                f.write(f"Line({i + 1}) = {{{2 * i + 1}, {2 * i + 2}}};\n")
    else:  # STEP, IGES, BREP: written by gmsh (OpenCASCADE)
        import gmsh

        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 0)
        for x, y in grid:
            gmsh.model.occ.addLine(gmsh.model.occ.addPoint(x, y, 0), gmsh.model.occ.addPoint(x + 1, y, 0))
        gmsh.model.occ.synchronize()
        gmsh.write(str(path))
        gmsh.finalize()
    return path


def import_fit(kind: str) -> None:
    """``bezbeam import`` of each drawing of ``IMPORTS[kind]`` in a fresh process, and the
    fit of its seconds in the file's size."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), BEZBEAM_SERVER="0")
    mb, seconds = [], []
    with tempfile.TemporaryDirectory() as folder:
        for lines, texts in IMPORTS[kind]:
            path = drawing(kind, Path(folder), lines, texts)
            command = [
                sys.executable,
                "-m",
                "bezbeam",
                "import",
                str(path),
                "-q",
                "-o",
                str(path.with_suffix(".toml")),
            ]
            start = time.perf_counter()
            done = subprocess.run(command, env=env, capture_output=True, text=True)
            wall = time.perf_counter() - start
            assert done.returncode == 0, done.stderr[-500:]
            mb.append(path.stat().st_size / 2**20)
            seconds.append(wall)
            print(
                f"  {kind:14s} {lines:6d} lines, {texts:7d} texts, {mb[-1]:7.2f} MB: {wall:7.2f} s",
                flush=True,
            )
    n, y = np.array(mb), np.array(seconds)
    A = np.stack([np.ones_like(n), n], axis=1) / y[:, None]
    a, b = np.linalg.lstsq(A, np.ones_like(y), rcond=None)[0]
    print(f"  {kind:14s} a = {a:.3e} s, b = {b:.3e} s per MB", flush=True)


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def cantilever():
    doc = tomllib.loads(PENDULUM.read_text())
    doc["support"][0]["type"] = "clamp"
    doc["material"]["E"] = 2e11
    return parse_scenario(PENDULUM, doc)


def one(kind: str, n: int) -> float:
    """Seconds of one unit of ``kind`` (the set-up, a step, a mode) at ``n`` elements."""
    if kind == "setup":
        return timed(lambda: prepare(read_scenario(PENDULUM).with_overrides(elements=n)))[0]
    if kind.startswith("step_"):  # a run as the sample makes it: energies, VTK every 10 steps
        sc = read_scenario(PENDULUM).with_overrides(elements=n, engine=kind[5:], t_end=0.03, plot=False)
        with tempfile.TemporaryDirectory() as out:
            result = run(sc, out)
        assert result.solution is not None
        solution = result.solution
        seconds = solution.wall_time_s
        note = f"{solution.steps} steps, {solution.newton_iterations} iterations, files written"
    elif kind == "static_step":
        setup = prepare(cantilever().with_overrides(elements=n, analysis="static", steps=4))
        seconds, solution = timed(lambda: solve(setup))
        note = f"{solution.steps} steps, {solution.newton_iterations} iterations"
    else:
        sc = cantilever().with_overrides(elements=n, analysis="modes", count=20)
        seconds, solution = timed(lambda: solve(prepare(sc)))
        solution.steps, note = sc.count, f"{sc.count} modes"
    assert solution.status == "ok", solution.message
    print(f"  {kind:14s} {n:6d} elements: {seconds:8.3f} s ({note})", flush=True)
    return seconds / solution.steps


def main(kinds: list[str]) -> None:
    for kind in [k for k in kinds if k in IMPORTS]:
        import_fit(kind)
    kinds = [k for k in kinds if k not in IMPORTS]
    for kind in kinds:
        one(kind, 16)  # imports, the numba cache, first calls
    print("fit: seconds = a + b N")
    for kind in kinds:
        sizes = SIZES[kind]
        n = np.array(sizes, dtype=float)
        y = np.array([one(kind, int(m)) for m in sizes])
        A = np.stack([np.ones_like(n), n], axis=1) / y[:, None]
        a, b = np.linalg.lstsq(A, np.ones_like(y), rcond=None)[0]
        print(f"  {kind:14s} a = {a:.3e} s, b = {b:.3e} s per element", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or [*SIZES, *IMPORTS])
