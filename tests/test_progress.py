"""The progress bar (:class:`bezbeam.viz.progress.Progress`): its estimate of the time
left, on a clock the test sets, and a dynamic run's note when numba compiles."""

from __future__ import annotations

import re

import pytest

from bezbeam.viz import progress
from command_process import ROOT


@pytest.fixture
def clock(monkeypatch):
    now = [0.0]
    monkeypatch.setattr(progress.time, "perf_counter", lambda: now[0])
    return now


def _estimates(err: str) -> list[str]:
    return re.findall(r"eta +(\S+) s", err)


def test_a_slow_start_does_not_count_as_the_rate_of_the_rest(clock, capsys):
    """A first run's dynamics: nothing for 16 s (numba compiling the kernels), then the
    first block (6.4 % of 1 s), then half of the run 0.25 s later. The estimate comes
    from the rate since the first block: 0.29 s left at half-way, where the rate since
    the start gave 16.35 s (and 236 s at the first block)."""
    bar = progress.Progress(1.0, quiet=False)
    for t, done in [(4.9, 0.0), (16.1, 0.064), (16.35, 0.5), (16.6, 1.0)]:
        clock[0] = t
        bar.update(done)
    bar.close()
    shown = _estimates(capsys.readouterr().err)
    assert shown[:2] == ["?", "?"]  # no rate before a second update with progress
    assert float(shown[2]) == pytest.approx(0.25 * 0.5 / 0.436, abs=0.051)
    assert shown[3] == "0.0"


def test_a_steady_rate_gives_the_time_that_is_left(clock, capsys):
    """Work done at a steady 10 % a second after a start of 1 s: each estimate is the
    time the rest takes at that rate."""
    bar = progress.Progress(1.0, quiet=False, delay=0.0)
    for k in range(1, 11):
        clock[0] = 1.0 + k
        bar.update(k / 10)
    shown = _estimates(capsys.readouterr().err)
    assert shown[0] == "?"
    assert [float(s) for s in shown[1:]] == pytest.approx([(10 - k) * 1.0 for k in range(2, 11)], abs=0.051)


def test_a_quiet_bar_and_one_before_its_delay_print_nothing(clock, capsys):
    for quiet, t in [(True, 5.0), (False, 1.0)]:
        bar = progress.Progress(1.0, quiet=quiet)
        clock[0] = t
        bar.update(0.5)
        bar.close()
    assert capsys.readouterr().err == ""


def test_a_dynamic_runs_bar_says_once_when_numba_starts_to_compile(monkeypatch, capsys):
    """``Progress(..., compiles=True)``: numba's ``numba:compile`` event (a cache miss)
    while the bar is open prints :data:`~bezbeam.viz.progress.COMPILE_NOTE` once; a
    quiet bar, a bar without ``compiles`` and a closed one say nothing."""
    import numba

    monkeypatch.setitem(progress._TOLD, "compile", False)

    def compile_one(k: int) -> None:  # a function numba has not seen: a compile, no cache
        numba.njit(cache=False)(eval(f"lambda x: x + {k}"))(1.0)

    for bar in (progress.Progress(1.0, quiet=True, compiles=True), progress.Progress(1.0, quiet=False)):
        compile_one(0)
        bar.close()
    assert capsys.readouterr().err == ""
    bar = progress.Progress(1.0, quiet=False, compiles=True)
    compile_one(1)
    compile_one(2)
    assert capsys.readouterr().err == progress.COMPILE_NOTE + "\n"
    bar.close()
    monkeypatch.setitem(progress._TOLD, "compile", False)
    compile_one(3)  # the closed bar's listener is gone
    assert capsys.readouterr().err == ""


def test_a_dynamic_run_shown_opens_its_bar_with_the_compile_note(tmp_path, monkeypatch):
    """``bezbeam run`` of a dynamic scenario installs the note with its bar, and ``-q``
    does not (where numba does not compile, the note's listener prints nothing: see the
    test above)."""
    from bezbeam.cli import main

    opened = []
    monkeypatch.setattr(progress, "_compile_note", lambda bar: opened.append(bar))
    args = [
        "run",
        str(ROOT / "samples" / "pendulum.toml"),
        "--t-end",
        "0.002",
        "--elements",
        "3",
        "--no-vtk",
        "--no-plot",
    ]
    assert main([*args, "-o", str(tmp_path / "shown")]) == 0
    assert main([*args, "-q", "-o", str(tmp_path / "quiet")]) == 0
    assert len(opened) == 1
