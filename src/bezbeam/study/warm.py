"""Compile the numba kernels into their cache before a user's first run.

    python -m bezbeam.study.warm          # `make install` runs it

numba compiles the compiled engine's kernels on their first call and keeps the machine
code in its cache (:func:`bezbeam.solver.dynamics.compiled.cache_dir`); the first run
after an installation would otherwise spend that compile (seconds to a minute) before
its first step. :func:`warm` runs a two-element pendulum for two steps with each element
(Bézier and ANCF) through :func:`bezbeam.study.simulate.simulate`, i.e. the calls and
argument types of a real run, and a pendulum hung from a rigid link (the step of problems with rigid bodies and
joints), so every kernel a dynamic run dispatches from Python (the steps and the strain
energy) is compiled. Nothing is written but the cache.

Then :func:`build_ahead` compiles the same kernels ahead of time into extension modules
(:mod:`bezbeam.solver.dynamics.compiled.aot`), which later runs load without numba;
``BEZBEAM_AOT=0`` skips it, and a build that fails leaves the JIT's cache serving.
"""

from __future__ import annotations

import sys
import time

from ..io.scenario import Scenario, parse_scenario
from .simulate import simulate

ELEMENTS = ("bezier", "ancf")
MECHANISM = "mechanism"
"""The warm-up of the kernel of problems with rigid bodies (a step with multipliers)."""


def scenario(element: str, mechanism: bool = False) -> Scenario:
    """A two-element pendulum, two steps, on the compiled engine; with ``mechanism`` hung
    from a rigid link on a revolute joint (the kernel of rigid bodies and joints)."""
    document: dict = {
        "title": "bezbeam kernel warm-up",
        "geometry": {"line": {"start": [0.0, 0.0], "end": [1.2, 0.0]}},
        "section": {"height": 0.009, "width": 0.2},
        "material": {"E": 0.7e6, "nu": 0.3, "rho": 5540.0},
        "mesh": {"element": element, "elements": 2},
        "support": [{"at": "start", "type": "pin"}],
        "load": [{"type": "gravity", "g": [0.0, -9.81]}],
        "analysis": {"type": "dynamic", "t_end": 2e-3, "dt": 1e-3, "engine": "compiled"},
        "output": {"vtk": False, "plot": False, "energies": True},
    }
    if mechanism:
        document["support"] = []
        document["body"] = [
            {"name": "link", "mass": 1.0, "inertia": 0.01, "center": [-0.1, 0.0], "radius": 0.02}
        ]
        document["joint"] = [
            {"type": "revolute", "connects": ["ground", "link"], "at": [-0.2, 0.0]},
            {"type": "revolute", "connects": ["link", "beam"], "at": [0.0, 0.0]},
        ]
    return parse_scenario("<warm-up>", document)


def warm() -> dict[str, float]:
    """Run :func:`scenario` of each element; the seconds each took (the first includes
    the compile when the cache is cold, about a second when it is warm)."""
    seconds = {}
    for name in (*ELEMENTS, MECHANISM):
        start = time.perf_counter()
        solution = simulate(scenario(ELEMENTS[0], True) if name == MECHANISM else scenario(name))
        if not solution.ok:  # pragma: no cover - the pendulum's two steps converge
            raise RuntimeError(f"warm-up run failed: {solution.message}")
        seconds[name] = time.perf_counter() - start
    return seconds


def build_ahead() -> dict[str, float]:
    """Compile the ahead-of-time extensions (:mod:`bezbeam.solver.dynamics.compiled.aot`)
    of every part, each in a process of its own that runs :func:`warm` on numba's JIT
    first (the signatures to export); the seconds each took. Nothing to do when the
    extensions of the current sources are there. A build that fails (no C compiler, a
    numba without ``pycc``) raises :class:`RuntimeError` with its last line of stderr."""
    import os
    import subprocess

    from ..solver.dynamics.compiled import aot

    seconds: dict[str, float] = {}
    if aot.load() is not None:
        return seconds
    env = {**os.environ, aot.AOT_ENV: "0"}  # the JIT in the builder: its signatures
    for part in aot.PARTS:
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "bezbeam.study.warm", "--ahead-part", part],
            env=env,
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            lines = done.stderr.strip().splitlines() or [f"exit {done.returncode}"]
            raise RuntimeError(f"{part}: {lines[-1]}")
        seconds[part] = time.perf_counter() - start
    return seconds


def _build_part(part: str) -> None:
    """One extension: the warm-up on the JIT, then numba.pycc with its signatures."""
    from ..solver.dynamics.compiled import aot, kernels

    warm()
    aot.compile_part(part, {name: getattr(kernels, name) for name in aot.PARTS[part]})


def main(argv: list[str] | None = None) -> int:
    from ..solver.dynamics.compiled import aot, cache_dir

    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--ahead-part"]:
        _build_part(argv[1])
        return 0
    seconds = warm()
    spent = ", ".join(f"{name} {s:.1f} s" for name, s in seconds.items())
    print(f"bezbeam: numba kernels cached in {cache_dir()} ({spent})", file=sys.stderr)
    if aot.enabled():
        try:
            built = build_ahead()
        except RuntimeError as exc:  # the JIT's cache serves: an installation goes on
            print(f"bezbeam: ahead-of-time kernels not built ({exc}); numba's JIT runs", file=sys.stderr)
            return 0
        spent = ", ".join(f"{name} {s:.1f} s" for name, s in built.items()) or "already built"
        print(f"bezbeam: ahead-of-time kernels in {aot.folder()} ({spent})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
