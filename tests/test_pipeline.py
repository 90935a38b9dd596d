"""The compiled kernel one block ahead (bezbeam.study.ahead): the kernel releases the GIL,
the pipelined solve loop gives what the loop on one thread gives, and its errors,
interrupts and early ends come out as they do there, with no thread left behind."""

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import bezbeam.study.run as runner
from bezbeam.errors import OutputError, SolverError
from bezbeam.io.scenario import read_scenario
from bezbeam.study import ahead as ah
from bezbeam.study import warm
from bezbeam.study.interrupts import interrupts
from bezbeam.study.simulate import simulate

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture(autouse=True)
def two_cores(monkeypatch, request):
    """The pipelined path on any machine (on one core it runs, only not faster)."""
    if request.node.name != "test_one_core_runs_on_one_thread" and hasattr(os, "sched_getaffinity"):
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})


def engine_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "bezbeam-engine" and t.is_alive()]


# -- the kernel releases the GIL ------------------------------------------------------------

PARTIAL = """
import threading
import numpy as np
from bezbeam.solver.dynamics.alpha import Newton, StepState
from bezbeam.solver.dynamics.system import initial_acceleration
from bezbeam.study import warm
from bezbeam.study.simulate import prepare


def partial_progress(elements=96, calls=20):
    '''While one kernel call (ga_run, 64 steps) runs, a second Python thread reads the
    call's iteration counts (its[j], written as step j converges): it sees some steps done
    and others not only if it runs during the call, i.e. if the call released the GIL
    (holding it, the thread runs before the call or after it, never during). The counts
    the thread saw strictly between none and the call's final count, over ``calls`` calls.'''
    setup = prepare(warm.scenario("bezier").with_overrides(elements=elements))
    problem, stepper = setup.problem, setup.stepper
    u = problem.elimination.reduce(problem.q0)
    v = np.zeros_like(u)
    qdd = initial_acceleration(problem, u, 0.0, v, stepper.solve_mass)
    m = stepper.run_steps
    hs = np.full(m, 1e-3)
    ts = [1e-3 * (j + 1) for j in range(m)]
    stepper._newton = (None, (1e-10 * problem.size, 25, True))
    f_ext, torques, pressures = stepper._values(ts)
    seen, partial = set(), []
    for _ in range(calls):
        out, full = np.empty((m, 4, stepper.n_free)), np.empty((m, 3, stepper.ndof))
        its = np.zeros(m, dtype=np.int64)
        done, started = threading.Event(), threading.Event()
        seen.clear()

        def watch():
            started.set()
            while not done.is_set():
                seen.add(int(np.count_nonzero(its)))

        thread = threading.Thread(target=watch)
        thread.start()
        started.wait()
        stepper.invalidate()
        accepted = stepper._kernel((u, v, qdd.copy(), qdd, 0.0), qdd, hs, f_ext, torques, pressures, out, full, its)
        final = int(np.count_nonzero(its))
        done.set()
        thread.join()
        assert accepted == m, accepted
        partial += [k for k in seen if 0 < k < final]
        if partial:
            break
    return m, sorted(set(partial))
"""


def test_the_kernel_call_releases_the_gil():
    """The JIT's ga_run (nogil=True; the tests' kernels): another thread runs during a call."""
    namespace: dict = {}
    exec(PARTIAL, namespace)
    m, partial = namespace["partial_progress"]()
    assert m == 64
    assert partial, "no other thread ran while the kernel ran: it holds the GIL"


def test_the_ahead_of_time_kernel_releases_the_gil(cold_warm_up):
    """The extensions' ga_run (numba.pycc, with release_gil: aot._release_gil), loaded
    without numba, releases the GIL too."""
    env, _ = cold_warm_up
    script = (
        PARTIAL
        + "\nimport sys\nm, partial = partial_progress()\nprint('numba' in sys.modules, m, len(partial) > 0)\n"
    )
    done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "64", "True"], done.stdout


# -- the pipelined loop: the same results -------------------------------------------------


def solutions(scenario, monkeypatch):
    """``simulate(scenario)`` on one thread and pipelined, with the pipelined run's worker."""
    monkeypatch.setenv(ah.AHEAD_ENV, "0")
    ah._last.clear()
    alone = simulate(scenario)
    assert not ah._last  # no worker
    monkeypatch.setenv(ah.AHEAD_ENV, "1")
    piped = simulate(scenario)
    assert len(ah._last) == 1 and ah._last[0].blocks > 1
    assert not engine_threads()
    return alone, piped


def assert_same(a, b):
    assert (a.status, a.message, a.steps, a.newton_iterations) == (
        b.status,
        b.message,
        b.steps,
        b.newton_iterations,
    )
    assert a.final_energies == b.final_energies and a.constraint_drift == b.constraint_drift
    for name in ("t", "energy_t", "q", "v"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for group in ("sensors", "energies", "bodies"):
        x, y = getattr(a, group), getattr(b, group)
        assert x.keys() == y.keys()
        for k in x:
            assert np.array_equal(x[k], y[k]), (group, k)


@pytest.mark.parametrize(
    "case",
    [
        ("pendulum", lambda: read_scenario(SAMPLES / "pendulum.toml").with_overrides(t_end=0.3, elements=8)),
        ("mechanism", lambda: warm.scenario("bezier", True).with_overrides(elements=4, t_end=0.2)),
        (
            "slider crank (a drive)",
            lambda: read_scenario(SAMPLES / "slider_crank.toml").with_overrides(t_end=0.05),
        ),
    ],
    ids=lambda c: c[0],
)
def test_pipelined_runs_are_the_runs_on_one_thread(case, monkeypatch):
    alone, piped = solutions(case[1](), monkeypatch)
    assert alone.ok and alone.engine == "compiled"
    assert_same(alone, piped)


def test_the_numpy_engine_runs_on_one_thread(monkeypatch):
    monkeypatch.setenv(ah.AHEAD_ENV, "1")
    ah._last.clear()
    scenario = read_scenario(SAMPLES / "pendulum.toml").with_overrides(t_end=0.01, elements=4, engine="numpy")
    assert simulate(scenario).ok and not ah._last


def test_the_files_are_the_files_of_a_run_on_one_thread(tmp_path, monkeypatch):
    scenario = read_scenario(SAMPLES / "pendulum.toml").with_overrides(t_end=0.2, elements=8)
    for flag in ("0", "1"):
        monkeypatch.setenv(ah.AHEAD_ENV, flag)
        assert runner.run(scenario, tmp_path / flag, quiet=True).solution.ok
    for name in ("sensors.csv", "beam.pvd", "control.pvd"):
        assert (tmp_path / "0" / name).read_bytes() == (tmp_path / "1" / name).read_bytes(), name
    vtu = sorted(p.name for p in (tmp_path / "0" / "beam").iterdir())
    assert len(vtu) > 2
    for name in vtu:
        assert (tmp_path / "0" / "beam" / name).read_bytes() == (tmp_path / "1" / "beam" / name).read_bytes()


def test_the_switch_interval_is_lowered_while_the_loop_runs_and_restored(tmp_path, monkeypatch):
    before = sys.getswitchinterval()
    seen = []
    original = runner.SensorLog.flush

    def flush(self, *args, **kwargs):
        seen.append(sys.getswitchinterval())
        return original(self, *args, **kwargs)

    monkeypatch.setattr(runner.SensorLog, "flush", flush)
    monkeypatch.setenv(ah.AHEAD_ENV, "1")
    scenario = read_scenario(SAMPLES / "pendulum.toml").with_overrides(t_end=0.02, elements=4)
    assert runner.run(scenario, tmp_path / "out", quiet=True).solution.ok
    assert seen and all(x == pytest.approx(min(ah.SWITCH_INTERVAL_S, before), rel=1e-6) for x in seen)
    assert sys.getswitchinterval() == before


# -- errors, interrupts, early ends -------------------------------------------------------


def test_a_solver_failure_keeps_every_converged_block(tmp_path, monkeypatch):
    """A Newton failure at t = 0.05 s (a force of 1e12 N, on the worker: the halvings and
    the diagnosis there) comes after every converged block, as on one thread."""
    (tmp_path / "f.csv").write_text("t,f\n0.0,0.0\n0.05,0.0\n0.0505,1e12\n")
    document = {
        "geometry": {"line": {"start": [0.0, 0.0], "end": [1.2, 0.0]}},
        "section": {"height": 0.009, "width": 0.2},
        "material": {"E": 0.7e6, "nu": 0.3, "rho": 5540.0},
        "mesh": {"elements": 4},
        "support": [{"at": "start", "type": "pin"}],
        "load": [
            {"type": "gravity", "g": [0.0, -9.81]},
            {"type": "point", "at": "end", "force": [0.0, -1.0], "time": {"type": "table", "file": "f.csv"}},
        ],
        "analysis": {"type": "dynamic", "t_end": 0.2, "dt": 1e-3, "engine": "compiled"},
        "output": {"sensors": ["end"]},
    }
    from bezbeam.io.scenario import parse_scenario

    scenario = parse_scenario(str(tmp_path / "fail.toml"), document)
    alone, piped = solutions(scenario, monkeypatch)
    assert alone.status == "failed" and "Newton failed" in alone.message
    assert 0.04 < alone.t[-1] < 0.0505
    assert_same(alone, piped)


def failing_sink(error: BaseException, at: int):
    class Sink:
        def __init__(self):
            self.calls = 0

        def record(self, step, *args):
            self.calls += 1
            if self.calls == at:
                raise error

    return Sink()


@pytest.mark.parametrize("error", [OutputError("sensors.csv", "disk full"), KeyboardInterrupt()], ids=repr)
def test_a_sink_that_fails_stops_the_worker(error, monkeypatch):
    """An error of the loop (a sink that cannot write, Ctrl-C in a sink) ends the run as
    on one thread: the same status and rows; the worker stopped and joined."""
    from bezbeam.study.simulate import prepare, solve

    scenario = read_scenario(SAMPLES / "pendulum.toml").with_overrides(t_end=0.5, elements=4)
    results = []
    for flag in ("0", "1"):
        monkeypatch.setenv(ah.AHEAD_ENV, flag)
        with interrupts():
            results.append(solve(prepare(scenario), [failing_sink(error, 150)]))
        assert not engine_threads()
    alone, piped = results
    assert alone.status == ("interrupted" if isinstance(error, KeyboardInterrupt) else "write-failed")
    assert 0 < alone.steps < 500
    assert_same(alone, piped)


def test_a_signal_while_the_loop_waits_for_the_worker(monkeypatch):
    """SIGINT while the loop waits on the queue (the worker's generator busy) is Ctrl-C
    in the main thread; the worker stops at its next check and is joined; its generator
    is closed on its own thread."""
    record = {"closed_on": None, "items": 0}

    def make(stop):
        try:
            yield 0
            while not stop():  # a kernel call that never ends but sees the stop between calls
                threading.Event().wait(0.001)
        finally:
            record["closed_on"] = threading.current_thread().name

    with interrupts(), pytest.raises(KeyboardInterrupt):
        with ah.ahead(make) as items:
            for _ in items:
                record["items"] += 1
                os.kill(os.getpid(), signal.SIGINT)  # raised here or while the loop waits
                threading.Event().wait(1.0)
    assert record == {"closed_on": "bezbeam-engine", "items": 1}
    assert not engine_threads()


def test_items_then_the_generators_exception_in_order():
    def make(stop):
        yield from range(5)
        raise SolverError("Newton failed")

    got = []
    with pytest.raises(SolverError, match="Newton failed"):
        with ah.ahead(make) as items:
            for x in items:
                got.append(x)
    assert got == [0, 1, 2, 3, 4]
    assert not engine_threads()


def test_never_more_than_one_block_in_flight():
    made = []

    def make(stop):
        for i in range(6):
            made.append(i)
            yield i

    with ah.ahead(make) as items:
        for x in items:
            threading.Event().wait(0.01)  # the worker runs ahead meanwhile, by one at most
            assert len(made) <= x + 3  # block x taken, x + 1 in the queue, x + 2 made and waiting
    assert made == list(range(6)) and not engine_threads()


def test_a_loop_that_stops_early_closes_the_generator():
    closed = threading.Event()

    def make(stop):
        try:
            i = 0
            while not stop():
                yield i
                i += 1
        finally:
            closed.set()

    with ah.ahead(make) as items:
        for x in items:
            if x == 3:
                break
    assert closed.is_set() and not engine_threads()


def test_one_core_runs_on_one_thread(monkeypatch):
    monkeypatch.setenv(ah.AHEAD_ENV, "1")
    assert ah.enabled() == (len(os.sched_getaffinity(0)) > 1)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
    assert not ah.enabled()
    monkeypatch.setenv(ah.AHEAD_ENV, "0")
    monkeypatch.undo()
    monkeypatch.setenv(ah.AHEAD_ENV, "0")
    assert not ah.enabled()
