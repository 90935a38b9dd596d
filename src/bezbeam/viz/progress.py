"""A one-line progress bar on stderr, shared by runs, sweeps and rendering."""

from __future__ import annotations

import sys
import time


class Progress:
    """A one-line progress bar on stderr: fraction done, elapsed time, estimated time
    left and a note; shown only once the work has taken ``delay`` seconds.

    The estimate extrapolates the rate since the first update that reported progress,
    not since the start: the work before it (numba compiling the kernels on a first
    run, 16 s at N = 8 on this machine, or PyVista's start before a first frame) would
    otherwise count as the rate of the rest, and a run that ends 0.1 s later showed 236 s
    left. Until a second update there is no rate, and the estimate reads ``?``."""

    def __init__(self, total: float, quiet: bool, delay: float = 2.0) -> None:
        self.total, self.quiet, self.delay = total, quiet, delay
        self.start = time.perf_counter()
        self.last = 0.0
        self.shown = False
        self.first: tuple[float, float] | None = None  # (time, done) of the first progress

    def update(self, done: float, note: str = "") -> None:
        now = time.perf_counter() - self.start
        if self.first is None and done > 0:
            self.first = (now, done)
        final = done >= self.total
        if self.quiet or now < self.delay or (now - self.last < 0.2 and not final):
            return
        self.last, self.shown = now, True
        frac = min(done / self.total, 1.0) if self.total > 0 else 1.0
        bar = "#" * int(30 * frac)
        print(
            f"\r[{bar:<30}] {100 * frac:5.1f}%  {now:6.1f} s  eta {self._left(now, done)}  {note}",
            end="",
            file=sys.stderr,
            flush=True,
        )

    def _left(self, now: float, done: float) -> str:
        """The estimated time left, ``"%6.1f s"``, from the rate since :attr:`first`."""
        if done >= self.total:
            return f"{0.0:6.1f} s"
        if self.first is None or done <= self.first[1]:
            return f"{'?':>6} s"
        since, before = self.first
        return f"{(now - since) * (self.total - done) / (done - before):6.1f} s"

    def close(self) -> None:
        if self.shown:
            print(file=sys.stderr)
