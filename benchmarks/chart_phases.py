"""Where a run's pictures spend their time: ``bezbeam run`` in a fresh process, with the
phases of :mod:`bezbeam.viz.chart` timed in CPU milliseconds inside the run.

    .venv/bin/python benchmarks/chart_phases.py [samples/pendulum.toml --elements 8] [--repeat 5]

Each repeat is its own process, set up as the console command's (``cli.own_process``:
aggdraw imported inside the run, as a user's run does);
the median of each phase is printed. ``_plots`` is the whole of the pictures (import,
drawing, PNG files); the phases below it overlap (``render`` holds the canvas
``__init__``, the data ``draw``, ``frame``, ``legend`` and ``pixels``; ``save`` the PNG
encoding ``png``). ``BEZBEAM_SRC=/other/checkout/src`` measures another checkout (an
older one, whose charts Pillow drew, gets its Pillow import and ``reduce`` timed)."""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import functools, json, sys, time
T = {}
def wrap(owner, name):
    f = getattr(owner, name, None)
    if f is None:  # an older chart module
        return
    @functools.wraps(f)
    def g(*a, **k):
        t = time.process_time()
        try:
            return f(*a, **k)
        finally:
            T[name] = T.get(name, 0.0) + 1e3 * (time.process_time() - t)
    setattr(owner, name, g)
from bezbeam.study import run as R
plots = R._plots
def timed(*a, **k):
    t = time.process_time()
    from bezbeam.viz import chart
    if hasattr(chart._Canvas, "pixels"):  # aggdraw's canvas
        import aggdraw
        T["import aggdraw"] = 1e3 * (time.process_time() - t)
        wrap(chart._Canvas, "pixels")
    else:  # an older checkout: Pillow's
        import PIL.Image, PIL.ImageDraw, PIL.ImageFont
        T["import Pillow"] = 1e3 * (time.process_time() - t)
        wrap(PIL.Image.Image, "reduce")
    for name in ("render", "_polyline", "png", "save"):
        wrap(chart, name)
    wrap(chart._Canvas, "__init__")
    for name in ("draw", "frame", "legend"):
        wrap(chart._Axes, name)
    plots(*a, **k)
    T["_plots"] = 1e3 * (time.process_time() - t)
R._plots = timed
from bezbeam import cli
cli.own_process()  # as the console command: its lazy modules (cli.UNUSED_MODULES) too
status = cli.main(sys.argv[1:])
print("PHASES " + json.dumps(T))
sys.exit(status)
"""


def main() -> None:
    args = sys.argv[1:]
    repeat = 5
    if "--repeat" in args:
        i = args.index("--repeat")
        repeat = int(args[i + 1])
        del args[i : i + 2]
    args = args or [str(ROOT / "samples" / "pendulum.toml"), "--elements", "8"]
    env = dict(os.environ)
    src = env.get("BEZBEAM_SRC", str(ROOT / "src"))
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [src, env.get("PYTHONPATH")]))
    seen: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(repeat):
            command = [sys.executable, "-c", CHILD, "run", *args, "--no-vtk", "--quiet", "-o", work]
            done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
            line = next(x for x in done.stdout.splitlines() if x.startswith("PHASES "))
            for name, ms in json.loads(line[len("PHASES ") :]).items():
                seen.setdefault(name, []).append(ms)
    print(f"{src}: {' '.join(args)}: CPU ms, median of {repeat} processes (load {os.getloadavg()[0]:.1f})")
    for name, values in seen.items():
        print(f"  {name:14s} {statistics.median(values):6.1f}  [{min(values):.1f}-{max(values):.1f}]")


if __name__ == "__main__":
    main()
