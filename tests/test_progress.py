"""The progress bar's estimate of the time left (:class:`bezbeam.viz.progress.Progress`),
on a clock the test sets."""

from __future__ import annotations

import re

import pytest

from bezbeam.viz import progress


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
