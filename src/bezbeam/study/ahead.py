"""One block ahead: the engine computes the next block of steps on a thread of its own
while the solve loop records the last one.

A dynamic run on the compiled engine alternates between one call of the kernel
(``ga_run``: up to 64 steps, the GIL released during the call) and the Python work on
the block it returned (energies, sensor positions, ``sensors.csv``'s rows, the
recorder, the bend watch, the progress bar). :func:`ahead` runs the integrator's
generator on a worker thread and hands its blocks over through a queue of one: while
the loop records block ``k``, the worker's kernel computes block ``k + 1``; it waits
there until the loop has taken block ``k + 1`` (never more than one block in flight).
The blocks are the same objects with the same numbers: the worker runs the very
generator the loop would (its states are fresh arrays of each engine call; the engine's
own arrays, its factors, drives and multipliers, are touched by the worker alone; the
loop's energies use the compiled model's own work arrays).

What the loop sees is what it would see without the thread, in order: every block the
generator yields, then its end or its exception (a ``SolverError`` after the converged
blocks). When the loop stops early (an error of a sink, Ctrl-C, a ``break``), leaving
the ``with`` block stops the worker before its next engine call (the generator's
``stop`` hook), waits for it to end (one kernel call at most; signals held meanwhile)
and closes the generator there; the exception goes on as without the thread. Signals
stay with the main thread (:mod:`.interrupts`): the worker never runs Python's signal
handlers, and every wait of the loop is a bounded one.

When the kernel's call ends while the loop holds the GIL, the worker waits for it up
to the switch interval (5 ms by default, about a block's Python work at 64 elements):
:data:`SWITCH_INTERVAL_S` is set while a pipelined loop runs (and restored after).
"""

from __future__ import annotations

import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Generic, TypeVar

from .interrupts import critical

T = TypeVar("T")

AHEAD_ENV = "BEZBEAM_AHEAD"
"""``BEZBEAM_AHEAD=0``: the solve loop runs the engine on its own thread (no worker)."""

SWITCH_INTERVAL_S = 0.0002
"""``sys.setswitchinterval`` while a pipelined loop runs: how long the worker, its
kernel call done, may wait for the GIL the loop holds (Python's default: 5 ms)."""

POLL_S = 0.05
"""The longest single wait of either side on the queue (each then looks again whether
the other is still there)."""

_ITEM, _END, _ERROR = "item", "end", "error"
_switch = {"users": 0, "previous": 0.0}
_switch_lock = threading.Lock()


def enabled() -> bool:
    """Whether the solve loop may run the engine ahead: ``BEZBEAM_AHEAD`` is not 0 and
    the process may run on more than one core (on one, the threads would only take turns)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return os.environ.get(AHEAD_ENV, "1").strip() != "0" and cores > 1


class Ahead(Generic[T]):
    """The worker thread and its queue of one (see the module): iterate it for the
    blocks; ``kernel_idle_s`` is how long the worker waited with a block done for the
    loop to take the last one, ``loop_idle_s`` how long the loop waited for a block."""

    def __init__(self, make: Callable[..., Iterator[T]]) -> None:
        self._make = make
        self._queue: queue.Queue[tuple[str, Any]] = queue.Queue(maxsize=1)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._work, name="bezbeam-engine", daemon=True)
        self.blocks, self.kernel_idle_s, self.loop_idle_s = 0, 0.0, 0.0

    def _work(self) -> None:
        """The worker: the generator's items, then its end or its exception, into the queue."""
        source: Iterator[T] | None = None
        try:
            source = self._make(stop=self._stop.is_set)
            for item in source:
                if not self._put((_ITEM, item)):
                    return
            self._put((_END, None))
        except BaseException as exc:  # handed to the loop, raised there in its place
            self._put((_ERROR, exc))
        finally:
            close = getattr(source, "close", None)
            if close is not None:
                close()

    def _put(self, message: tuple[str, Any]) -> bool:
        """Hand ``message`` over once the loop has taken the last one (``False``: stopped)."""
        started = None
        while not self._stop.is_set():
            try:
                self._queue.put(message, timeout=POLL_S if started else 0.0)
            except queue.Full:
                started = started or time.perf_counter()
                continue
            if started:
                self.kernel_idle_s += time.perf_counter() - started
            return True
        return False

    def __iter__(self) -> Iterator[T]:
        while True:
            started = time.perf_counter()
            while True:
                try:
                    kind, value = self._queue.get(timeout=POLL_S)
                    break
                except queue.Empty:
                    if not self._thread.is_alive() and self._queue.empty():
                        raise RuntimeError("the engine's thread ended without its last block") from None
            self.loop_idle_s += time.perf_counter() - started
            if kind == _ERROR:
                raise value
            if kind == _END:
                return
            self.blocks += 1
            yield value

    def start(self) -> None:
        _switch_interval(+1)
        self._thread.start()

    def finish(self, deliver: bool) -> None:
        """Stop the worker before its next engine call and wait for it (signals held;
        raised after it if ``deliver``)."""
        with critical(deliver):
            self._stop.set()
            while self._thread.is_alive():
                try:  # a worker waiting to hand over a block sees the stop
                    self._queue.get_nowait()
                except queue.Empty:
                    pass
                self._thread.join(POLL_S)
            _switch_interval(-1)
        _last[:] = [self]


def _switch_interval(change: int) -> None:
    """The first pipelined loop of the process sets :data:`SWITCH_INTERVAL_S`, the last
    to end restores the interval it found (loops may run in several threads: a sweep)."""
    with _switch_lock:
        if change > 0 and not _switch["users"]:
            _switch["previous"] = sys.getswitchinterval()
            sys.setswitchinterval(min(SWITCH_INTERVAL_S, _switch["previous"]))
        _switch["users"] += change
        if change < 0 and not _switch["users"]:
            sys.setswitchinterval(_switch["previous"])


@contextmanager
def ahead(make: Callable[..., Iterator[T]], pipelined: bool = True) -> Iterator[Iterator[T]]:
    """The items of ``make(stop=stop)`` (a generator that ends before its next engine call
    once ``stop()`` is true): with ``pipelined``, computed one ahead on a worker thread
    (:class:`Ahead`; stopped and joined when the block is left); else the generator
    itself, run by the caller's thread."""
    if not pipelined:
        yield make(stop=lambda: False)
        return
    worker = Ahead(make)
    worker.start()
    try:
        yield iter(worker)
    except BaseException:
        worker.finish(deliver=False)
        raise
    worker.finish(deliver=True)


_last: list[Ahead] = []
"""The last pipelined loop that ended (its idle times; for measurements and tests)."""


__all__ = ["AHEAD_ENV", "SWITCH_INTERVAL_S", "Ahead", "ahead", "enabled"]
