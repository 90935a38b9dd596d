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

    def __init__(self, total: float, quiet: bool, delay: float = 2.0, compiles: bool = False) -> None:
        self.total, self.quiet, self.delay = total, quiet, delay
        self.start = time.perf_counter()
        self.last = 0.0
        self.shown = False
        self.first: tuple[float, float] | None = None  # (time, done) of the first progress
        self._listener = _compile_note(self) if compiles and not quiet else None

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
        if self._listener is not None:
            from numba.core import event

            event.unregister("numba:compile", self._listener)
            self._listener = None
        if self.shown:
            print(file=sys.stderr)


COMPILE_NOTE = (
    "bezbeam: numba is compiling the solver's kernels for this machine, once for this version"
    " (15-40 s); `python -m bezbeam.study.warm`, which `make install` runs, compiles them ahead,"
    " into kernels that load without numba"
)
"""What a bar made with ``compiles=True`` prints when numba starts to compile."""

_TOLD = {"compile": False}  # COMPILE_NOTE is printed once a process


def _compile_note(bar: Progress) -> object | None:
    """While a bar made with ``compiles=True`` is open (a dynamic run's, not quiet) and the
    kernels run on numba's JIT (no ahead-of-time extensions: an installation without
    ``make install``), :data:`COMPILE_NOTE` on stderr when numba starts compiling, once
    a process: the listener registered for numba's ``numba:compile`` event
    (:mod:`numba.core.event`), which starts only on a cache miss, not for a kernel loaded
    from its cache; :meth:`Progress.close` unregisters it. ``None`` when numba is not
    imported (the ahead-of-time kernels) or the note was printed."""
    if "numba" not in sys.modules or _TOLD["compile"]:
        return None
    from numba.core import event

    class Note(event.Listener):
        def on_start(self, ev: object) -> None:
            if not _TOLD["compile"]:
                _TOLD["compile"] = True
                print(("\n" if bar.shown else "") + COMPILE_NOTE, file=sys.stderr, flush=True)

        def on_end(self, ev: object) -> None:
            pass

    listener = Note()
    event.register("numba:compile", listener)
    return listener
