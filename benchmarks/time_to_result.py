"""Time to result: whole processes of bezbeam and of an Exudyn script, side by side.

    .venv/bin/python benchmarks/time_to_result.py [--elements 8 64 256] [--repeat 3]
        [--only pendulum cold sweep samples profile memory] [--cases 200]

A user waits for the whole process, not for the steps. Each measurement is a fresh
process started here (``subprocess``), timed from its start to its exit
(``time.perf_counter``), its peak resident memory from ``os.wait4`` (the rusage of that
child alone: ``resource.getrusage(RUSAGE_CHILDREN)`` would give the largest child so
far). The cases of one table run interleaved, ``--repeat`` rounds, and the median is
printed, so a load that changes during the run hits every column alike: read the
ratios. ``uptime``'s load is printed with every table.

- ``pendulum``: the flexible pendulum of samples/pendulum.toml (1 s, dt = 1e-3,
  generalized-alpha rho_inf = 0.8) with N elements:
  ``bezbeam run samples/pendulum.toml --elements N --no-vtk`` (every other default
  output: sensors.csv with the energies the sample asks for, summary.json,
  sensors.png), the same on one thread (``BEZBEAM_AHEAD=0``: the kernel not run one
  block ahead on a second thread, :mod:`bezbeam.study.ahead`), the same with
  ``--no-plot``, and the Exudyn script (import exudyn,
  build the ObjectBeamGeometricallyExact2D model of benchmarks/exudyn_pendulum.py,
  SolveDynamic, the tip every 10 steps into a CSV), and ``bezbeam run`` handed to a warm
  server (``bezbeam serve``, started once before the table; its worker's peak memory
  from the server's log). Also each one's solve time:
  bezbeam's ``wall_time_s`` of summary.json, Exudyn's SolveDynamic.
- ``cold``: the first run on a fresh installation, N = 8, with ``NUMBA_CACHE_DIR`` an
  empty temporary folder: the run that compiles, the next one, and the installation's
  route: ``python -m bezbeam.study.warm`` (what ``make install`` runs) into another
  empty folder, then the run.
- ``sweep``: the per-case overhead inside a warm worker, in this process: ``--cases``
  cases of the pendulum (N = 8, t_end = 0.05 s) through the sweep's task
  :func:`bezbeam.study.sweep.execute.run_case` (a run into its folder, VTK included as
  the sample asks, plus the collected outputs), with ``output.plot = false`` and
  without, and :func:`bezbeam.simulate`; against the same solves in a plain loop
  (``generalized_alpha`` on one problem and engine built once). The overhead is the
  difference per case.
- ``samples``: every static, modal and buckling sample, ``bezbeam run`` as shipped and
  with ``--no-plot``.
- ``memory``: the resident memory of one run of the pendulum (N = 64, --no-vtk) after
  each phase (the imports, the engine, the run, the plot; ``/proc/self/status``) on the
  ahead-of-time kernels and on numba's JIT (``BEZBEAM_AOT=0``), and what numba alone
  costs: its import and the load of one trivial kernel from its cache.
- ``profile``: where one ``bezbeam run`` of the pendulum (N = 64, --no-vtk, warm cache)
  spends its time, phase by phase in a fresh process (the phases of
  :func:`bezbeam.study.run.run`, timed from outside; ``--only profile``); and each static
  sample's run as shipped, phase by phase in CPU seconds (imports, reading the scenario
  with its CAD import, the run, of it the pictures).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PENDULUM = ROOT / "samples" / "pendulum.toml"
STATIC_SAMPLES = ("arch", "arch_snap", "frame_svg", "hook_dxf", "arch_step", "column_buckling")

EXUDYN_SCRIPT = """
import sys, time
sys.path.insert(0, {here!r})
import numpy as np
import exudyn_pendulum as ex
settings = ex.simulation_settings(1e-3, 1.0, 0.8, 10)
system, mbs, sensor, _, _ = ex.build({n}, "ge")
start = time.perf_counter()
mbs.SolveDynamic(settings)
solve = time.perf_counter() - start
tip = np.asarray(mbs.GetSensorStoredData(sensor))
np.savetxt({csv!r}, tip[:, :3], delimiter=",", header="t,end_x,end_y", comments="")
print(solve)
"""


PROFILE_SCRIPT = """
import time
T = time.perf_counter
t0 = T()
from bezbeam import cli
cli.own_process()  # as the bezbeam command's process: one BLAS thread, numpy's test helpers lazy
cli.lean_imports()
import numpy, scipy.sparse
t1 = T()
from bezbeam.io.scenario import read_scenario
from bezbeam.study.simulate import prepare, solve
from bezbeam.study import run as runner
cli.settle()  # as the run command, once its modules are imported: the collector on again
t2 = T()
scenario = read_scenario({pendulum!r}).with_overrides(elements={n}, vtk=False)
from bezbeam.study.build import build_problem
problem = build_problem(scenario)
t3 = T()
import sys
from bezbeam.solver.dynamics.compiled import kernels
kind = "numba's JIT" if "numba" in sys.modules else "the ahead-of-time extensions, no numba"
t4 = T()
setup = prepare(scenario)
t5 = T()
engine = setup.stepper
list(zip(range(2), __import__("bezbeam.solver.dynamics", fromlist=["x"]).generalized_alpha(
    setup.problem, 2e-3, scenario.dt, scenario.rho_inf, engine=engine)))
t6 = T()
engine.strain_energy(problem.q0)
t7 = T()
from pathlib import Path
out = Path({out!r})
result = runner.run(scenario.with_overrides(plot=False), out)
t8 = T()
from bezbeam.viz.plots import plot_sensors
t9 = T()
plot_sensors(runner._columns(result.solution), out / "sensors.png", title=scenario.title)
t10 = T()
rows = [
    ("numpy, scipy.sparse", t1 - t0),
    ("bezbeam's modules (scenario, study, solver)", t2 - t1),
    ("read the scenario, build the problem", t3 - t2),
    (f"the kernels module: {{kind}}", t4 - t3),
    ("prepare again: problem + compiled engine (the kernels module)", t5 - t4),
    ("first two steps (a JIT loads the step kernel from its cache here)", t6 - t5),
    ("first strain energy (a JIT loads the energy kernel here)", t7 - t6),
    ("a whole run without the plot (build, engine, 1000 steps, energies, sensors.csv, summary)", t8 - t7),
    ("  of it summary.json's wall_time_s (the solve loop)", result.summary["wall_time_s"]),
    ("import aggdraw, draw and write sensors.png (viz.chart)", t10 - t8),
]
for label, seconds in rows:
    print(f"| {{label}} | {{seconds:.3f}} s |")
print(f"| numba imported at the end | {{'numba' in sys.modules}} |")
"""


STATIC_PROFILE_SCRIPT = """
import time
T = time.process_time
t0 = T()
from bezbeam import cli
cli.own_process()  # as the bezbeam command's process: one BLAS thread, numpy's test helpers lazy
cli.lean_imports()
import numpy, scipy.sparse
t1 = T()
from pathlib import Path
from bezbeam.io.scenario import read_scenario
from bezbeam.study import run as runner
cli.settle()  # as the run command, once its modules are imported: the collector on again
t2 = T()
scenario = read_scenario({path!r})
t3 = T()
pictures = []
draw = runner._plots
def timed(*args):
    start = T()
    draw(*args)
    pictures.append(T() - start)
runner._plots = timed
result = runner.run(scenario, Path({out!r}))
t4 = T()
print(f"| {name} | {{t1 - t0:.3f}} | {{t2 - t1:.3f}} | {{t3 - t2:.3f}} | {{t4 - t3:.3f}} | {{sum(pictures):.3f}} |"
      f" {{t4 - t0:.3f}} s |")
"""

MEMORY_SCRIPT = """
import sys
def mark(label):
    d = dict(line.split(":", 1) for line in open("/proc/self/status") if line.startswith(("VmRSS", "VmHWM")))
    print(label + "|" + str(int(d["VmRSS"].split()[0]) / 1024) + "|" + str(int(d["VmHWM"].split()[0]) / 1024))
mark("python")
from bezbeam import cli
cli.own_process()  # as the bezbeam command's process: one BLAS thread, numpy's test helpers lazy
cli.lean_imports()
import numpy
mark("import numpy")
from bezbeam.io.scenario import read_scenario
mark("bezbeam.io.scenario (scipy.sparse)")
from bezbeam.study import run as runner
cli.settle()  # as the run command, once its modules are imported: the collector on again
mark("bezbeam.study.run (the solver)")
scenario = read_scenario({pendulum!r}).with_overrides(elements={n}, vtk=False)
from bezbeam.study.simulate import prepare
setup = prepare(scenario)
mark("problem and compiled engine (kernels.py: numba, or the extensions)")
from pathlib import Path
result = runner.run(scenario.with_overrides(plot=False), Path({out!r}))
mark("a run without the plot (kernels loaded, 1000 steps, energies, sensors.csv)")
from bezbeam.viz.plots import plot_sensors
plot_sensors(runner._columns(result.solution), Path({out!r}) / "sensors.png", title=scenario.title)
mark("sensors.png (aggdraw, viz.chart)")
print("numba|" + str("numba" in sys.modules) + "|" + str("llvmlite" in sys.modules))
"""

NUMBA_SCRIPT = """
def mark(label):
    d = dict(line.split(":", 1) for line in open("/proc/self/status") if line.startswith(("VmRSS", "VmHWM")))
    print(label + "|" + str(int(d["VmRSS"].split()[0]) / 1024) + "|" + str(int(d["VmHWM"].split()[0]) / 1024))
import numpy as np
mark("import numpy")
import numba
mark("import numba (llvmlite's LLVM library)")
@numba.njit(cache=True)
def total(x):
    s = 0.0
    for v in x:
        s += v
    return s
total(np.ones(3))
mark("one trivial kernel from numba's cache (typing and target contexts, LLVM JIT)")
"""


def load() -> str:
    return os.getloadavg().__repr__() if hasattr(os, "getloadavg") else "?"


def run(argv: list[str], env: dict[str, str] | None = None) -> tuple[float, float, str]:
    """Wall seconds, peak RSS (MB, ``os.wait4``) and stdout of one process."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        proc = subprocess.Popen(argv, env=env, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0), err.seek(0)
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: {err.read().strip()[-400:]}")
        rss_mb = usage.ru_maxrss / 1024.0  # kilobytes on Linux
        return wall, rss_mb, out.read()


def environment(cache: str | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def bezbeam(args: list[str], out: Path, env: dict[str, str]) -> tuple[float, float, float]:
    """Whole-process seconds, peak RSS and summary.json's wall_time_s of `bezbeam run`."""
    wall, rss, _ = run([sys.executable, "-m", "bezbeam", "run", *args, "-o", str(out), "-q"], env)
    solve = json.loads((out / "summary.json").read_text())["wall_time_s"]
    return wall, rss, solve


def median_table(cases: dict[str, object], repeat: int) -> dict[str, list[tuple[float, ...]]]:
    """Run every case once per round, ``repeat`` rounds; the measurements of each."""
    seen: dict[str, list[tuple[float, ...]]] = {name: [] for name in cases}
    for _ in range(repeat):
        for name, case in cases.items():
            seen[name].append(case())  # type: ignore[operator]
    return seen


def med(values: list[tuple[float, ...]], i: int) -> float:
    return statistics.median(v[i] for v in values)


def pendulum(elements: list[int], repeat: int, work: Path) -> None:
    env = environment()
    try:
        import exudyn  # noqa: F401
    except ImportError:
        print("exudyn is not installed: pip install -e '.[bench]'")
        return
    run([sys.executable, "-m", "bezbeam.study.warm"], env)  # the warm cache of an installation
    served_env = {**env, "BEZBEAM_SERVER_SOCKET": str(work / "server.sock")}
    served_env.pop("BEZBEAM_SERVER", None)
    env = {**env, "BEZBEAM_SERVER": "0"}
    run([sys.executable, "-m", "bezbeam", "serve", "--idle", "30"], served_env)
    log = work / "server.sock.log"
    print(f"\n## Whole process, flexible pendulum, 1 s, dt 1e-3 (load {load()})\n")
    print(
        "| N | bezbeam run | one thread (BEZBEAM_AHEAD=0) | --no-plot | served (`bezbeam serve`) | Exudyn script"
        " | ratio | ratio one thread | ratio --no-plot | ratio served | solve bezbeam / one thread / Exudyn"
        " | peak RSS bezbeam / --no-plot / served worker / Exudyn |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    served_memory: list[tuple[int, float, list[tuple[float, float, float]]]] = []
    try:
        for n in elements:
            common = [str(PENDULUM), "--elements", str(n), "--no-vtk"]
            script = EXUDYN_SCRIPT.format(here=str(HERE), n=n, csv=str(work / f"exudyn_{n}.csv"))

            def exu(script: str = script) -> tuple[float, float, float]:
                wall, rss, out = run([sys.executable, "-c", script], env)
                return wall, rss, float(out.split()[-1])

            cases = {
                "plot": lambda common=common, n=n: bezbeam(common, work / f"b{n}", env),
                "single": lambda common=common, n=n: bezbeam(
                    common, work / f"o{n}", {**env, "BEZBEAM_AHEAD": "0"}
                ),
                "noplot": lambda common=common, n=n: bezbeam([*common, "--no-plot"], work / f"n{n}", env),
                "served": lambda common=common, n=n: bezbeam(common, work / f"s{n}", served_env),
                "exudyn": exu,
            }
            before, before_exit = worker_peaks(log), worker_exit_memory(log)
            seen = median_table(cases, repeat)
            time.sleep(1.5)  # the server logs a worker's peak memory when it reaps it
            peaks = worker_peaks(log)[len(before) :]
            at_exit = worker_exit_memory(log)[len(before_exit) :]
            if len(peaks) != repeat:
                raise RuntimeError(f"{log}: {len(peaks)} served runs logged, {repeat} expected")
            served_memory.append((n, statistics.median(peaks), at_exit))
            b, o, q, v, e = (med(seen[k], 0) for k in ("plot", "single", "noplot", "served", "exudyn"))
            print(
                f"| {n} | {b:.2f} s | {o:.2f} s | {q:.2f} s | {v:.2f} s | {e:.2f} s | {b / e:.2f}x | {o / e:.2f}x |"
                f" {q / e:.2f}x | {v / e:.2f}x | {med(seen['plot'], 2):.3f} / {med(seen['single'], 2):.3f} /"
                f" {med(seen['exudyn'], 2):.3f} s |"
                f" {med(seen['plot'], 1):.0f} / {med(seen['noplot'], 1):.0f} /"
                f" {statistics.median(peaks):.0f} / {med(seen['exudyn'], 1):.0f} MB |",
                flush=True,
            )
    finally:
        run([sys.executable, "-m", "bezbeam", "serve", "--stop"], served_env)
    print("\n## The served worker's memory (MB): peak RSS and, at its exit, RSS / PSS / USS\n")
    print("| N | peak RSS | at exit: RSS | PSS | USS (private) |")
    print("|---|---|---|---|---|")
    for n, peak, at_exit in served_memory:
        rss, pss, uss = (
            statistics.median(m[i] for m in at_exit) if at_exit else float("nan") for i in range(3)
        )
        print(f"| {n} | {peak:.0f} | {rss:.0f} | {pss:.0f} | {uss:.0f} |")


def worker_peaks(log: Path) -> list[float]:
    """Peak RSS (MB) of every worker the server's log reports, in order."""
    out = []
    for line in log.read_text().splitlines():
        if " exit 0, peak RSS " in line:
            out.append(float(line.rsplit("peak RSS ", 1)[1].split()[0]) / 1024.0)
    return out


def worker_exit_memory(log: Path) -> list[tuple[float, float, float]]:
    """RSS, PSS and USS (MB) of every worker at its exit, as the server's log says
    (``/proc/<pid>/smaps_rollup``: PSS shares the pages it has with the server among
    them, USS counts only its private ones)."""
    out = []
    for line in log.read_text().splitlines():
        if " at exit: RSS " in line:
            values = [float(part.split()[1]) / 1024.0 for part in line.split("at exit: ", 1)[1].split(",")]
            out.append((values[0], values[1], values[2]))
    return out


def cold(work: Path) -> None:
    print(f"\n## First run on a fresh installation, N = 8, --no-vtk (load {load()})\n")
    print("| | whole process | peak RSS |")
    print("|---|---|---|")
    args = [str(PENDULUM), "--elements", "8", "--no-vtk"]
    with (
        tempfile.TemporaryDirectory(prefix="bezbeam-numba-") as a,
        tempfile.TemporaryDirectory(prefix="bezbeam-numba-") as b,
    ):
        rows = [
            ("`bezbeam run`, empty cache (compiles)", lambda: bezbeam(args, work / "c1", environment(a))),
            ("the same again (warm cache)", lambda: bezbeam(args, work / "c2", environment(a))),
            (
                "`python -m bezbeam.study.warm`, empty cache (`make install`)",
                lambda: run([sys.executable, "-m", "bezbeam.study.warm"], environment(b)),
            ),
            ("then `bezbeam run`", lambda: bezbeam(args, work / "c3", environment(b))),
        ]
        for label, case in rows:
            wall, rss, _ = case()
            print(f"| {label} | {wall:.2f} s | {rss:.0f} MB |", flush=True)


def sweep(cases: int, work: Path) -> None:
    sys.path.insert(0, str(ROOT / "src"))
    import bezbeam
    from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
    from bezbeam.study.build import build_problem
    from bezbeam.study.sweep.execute import run_case
    from bezbeam.study.sweep.spec import DEFAULT_OUTPUTS

    scenario = bezbeam.load(PENDULUM).with_overrides(elements=8, t_end=0.05)
    quiet = scenario.with_overrides(plot=False)
    problem = build_problem(scenario)
    engine = make_engine(problem, scenario.engine, AlphaParameters.from_rho(scenario.rho_inf))

    def plain(i: int) -> None:
        engine.invalidate()
        for _ in generalized_alpha(problem, scenario.t_end, scenario.dt, scenario.rho_inf, engine=engine):
            pass

    def task(sc, i: int) -> None:
        folder = work / ("sweep" if sc.plot else "sweep_quiet") / f"c{i + 1:04d}"
        out = run_case(
            {
                "case": folder.name,
                "folder": str(folder),
                "scenario": sc,
                "parameters": {},
                "fingerprint": str(i),
                "label": folder.name,
                "outputs": DEFAULT_OUTPUTS,
                "sensor": "end",
                "time": None,
            }
        )
        assert out["status"] == "ok", out

    ways = {
        "plain loop (the solves)": plain,
        "bezbeam.simulate": lambda i: bezbeam.simulate(scenario),
        "run_case, output.plot = false": lambda i: task(quiet, i),
        "run_case (sensors.png)": lambda i: task(scenario, i),
    }
    for way in ways.values():  # warm the worker: imports, kernels, aggdraw
        way(-1)
    print(f"\n## Sweep: {cases} cases of N = 8, 0.05 s in a warm worker (load {load()})\n")
    print("| | per case | overhead per case |")
    print("|---|---|---|")
    base = None
    for label, way in ways.items():
        start = time.perf_counter()
        for i in range(cases):
            way(i)
        each = (time.perf_counter() - start) / cases
        base = each if base is None else base
        print(f"| {label} | {each * 1e3:.1f} ms | {(each - base) * 1e3:.1f} ms |", flush=True)


def samples(repeat: int, work: Path) -> None:
    env = environment()
    print(f"\n## Static, modal and buckling samples, whole process (load {load()})\n")
    print("| sample | analysis | bezbeam run | --no-plot | peak RSS |")
    print("|---|---|---|---|---|")
    for name in STATIC_SAMPLES:
        path = ROOT / "samples" / f"{name}.toml"
        cases = {
            "plot": lambda path=path, name=name: bezbeam([str(path)], work / f"s_{name}", env),
            "noplot": lambda path=path, name=name: bezbeam([str(path), "--no-plot"], work / f"q_{name}", env),
        }
        seen = median_table(cases, repeat)
        analysis = json.loads((work / f"s_{name}" / "summary.json").read_text())["analysis"]
        print(
            f"| {name} | {analysis} | {med(seen['plot'], 0):.2f} s | {med(seen['noplot'], 0):.2f} s |"
            f" {med(seen['plot'], 1):.0f} MB |",
            flush=True,
        )


def _marks(out: str) -> list[tuple[str, float, float]]:
    rows = []
    for line in out.strip().splitlines():
        label, a, b = line.split("|")
        rows.append((label, a, b))
    return rows  # type: ignore[return-value]


def memory(work: Path, n: int = 64) -> None:
    """Resident memory phase by phase of one run (the pendulum, --no-vtk), on the
    ahead-of-time kernels and on numba's JIT (``BEZBEAM_AOT=0``), and the numba share."""
    env = environment()
    run([sys.executable, "-m", "bezbeam.study.warm"], env)  # both kernels' caches
    script = MEMORY_SCRIPT.format(pendulum=str(PENDULUM), n=n, out=str(work / "memory"))
    _, peak_a, out_a = run([sys.executable, "-c", script], env)
    _, peak_j, out_j = run([sys.executable, "-c", script], {**env, "BEZBEAM_AOT": "0"})
    rows_a, rows_j = _marks(out_a), _marks(out_j)
    print(f"\n## Memory phase by phase: pendulum N = {n}, --no-vtk, warm caches (load {load()})\n")
    print("| phase (RSS after it, MB) | ahead-of-time kernels | numba's JIT (BEZBEAM_AOT=0) |")
    print("|---|---|---|")
    for (label, rss_a, _), (_, rss_j, _) in zip(rows_a[:-1], rows_j[:-1]):
        print(f"| {label} | {float(rss_a):.0f} | {float(rss_j):.0f} |")
    print(f"| peak RSS of the process (os.wait4) | {peak_a:.0f} | {peak_j:.0f} |")
    print(
        f"| numba / llvmlite imported | {rows_a[-1][1]} / {rows_a[-1][2]} | {rows_j[-1][1]} / {rows_j[-1][2]} |"
    )
    with tempfile.TemporaryDirectory(prefix="bezbeam-numba-") as cache:
        folder = Path(cache) / "trivial"
        folder.mkdir()
        (folder / "trivial.py").write_text(NUMBA_SCRIPT)
        run([sys.executable, str(folder / "trivial.py")], env)  # compiles into __pycache__
        _, peak, out = run([sys.executable, str(folder / "trivial.py")], env)
    print("\n| numba alone (a fresh process) | RSS, MB |")
    print("|---|---|")
    for label, rss, _ in _marks(out):
        print(f"| {label} | {float(rss):.0f} |")
    print(f"| peak RSS of the process | {peak:.0f} |")


def profile(work: Path) -> None:
    env = environment()
    run([sys.executable, "-m", "bezbeam.study.warm"], env)
    script = PROFILE_SCRIPT.format(pendulum=str(PENDULUM), n=64, out=str(work / "profile"))
    wall, rss, out = run([sys.executable, "-c", script], env)
    print(f"\n## One run, phase by phase: pendulum N = 64, --no-vtk, warm cache (load {load()})\n")
    print("| phase | seconds |")
    print("|---|---|")
    print(out.strip())
    print(f"| the whole process (these phases, a run done twice over) | {wall:.3f} s |")
    print(f"\n## Static samples as shipped, phase by phase, CPU seconds (load {load()})\n")
    print(
        "| sample | numpy, scipy.sparse | bezbeam's modules | read the scenario (CAD import) | the run"
        " | of it the pictures | all (interpreter start-up aside) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in STATIC_SAMPLES:
        path = ROOT / "samples" / f"{name}.toml"
        script = STATIC_PROFILE_SCRIPT.format(path=str(path), out=str(work / f"p_{name}"), name=name)
        print(run([sys.executable, "-c", script], env)[2].strip(), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--elements", type=int, nargs="+", default=[8, 64, 256])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument(
        "--only",
        nargs="+",
        choices=("pendulum", "cold", "sweep", "samples", "profile", "memory"),
        default=None,
    )
    args = parser.parse_args()
    parts = args.only or ["pendulum", "cold", "samples", "sweep", "profile", "memory"]
    print(f"Python {sys.version.split()[0]}, {os.cpu_count()} CPUs; median of {args.repeat}")
    with tempfile.TemporaryDirectory(prefix="bezbeam-ttr-") as tmp:
        work = Path(tmp)
        if "pendulum" in parts:
            pendulum(args.elements, args.repeat, work)
        if "cold" in parts:
            cold(work)
        if "samples" in parts:
            samples(args.repeat, work)
        if "sweep" in parts:
            sweep(args.cases, work)
        if "profile" in parts:
            profile(work)
        if "memory" in parts:
            memory(work)


if __name__ == "__main__":
    main()
