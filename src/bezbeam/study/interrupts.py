"""Ctrl-C (SIGINT) and SIGTERM: when a signal may stop the program, and when it waits.

One handler, installed by the ``bezbeam`` command as its first act (:func:`install`) and
by :func:`interrupts` for a run called from Python. A signal becomes
``KeyboardInterrupt`` only where it can propagate cleanly:

- inside :func:`interrupts` (the command's work: parsing, set-up, the run), outside a
  :func:`critical` section, and not inside an import, a C library's callback into Python
  (llvmlite's, while numba compiles or loads its cache) or a finaliser (``__del__``, a
  weakref callback). There an exception would leave a half-initialised module (a later
  ImportError, a crash at exit) or be printed as "Exception ignored ... Traceback" and
  lost. Such a signal is held and raised as soon as the main thread is out of it (a
  watcher thread sends it again), or at the section's end. A weakref callback or
  finaliser called from C leaves no trace in the frames: the exception raised there
  reaches ``sys.unraisablehook``, which holds the signal again instead of printing it;
- outside :func:`interrupts` (the command starting up, or reporting its outcome) it is
  held, and raised when the work starts; once the run's files are final
  (:func:`mark_finished`) or the command has its exit status (:func:`ignore`) a signal
  changes nothing and is dropped.

So the arrays, ``sensors.csv``, the VTK series and the summary always agree on the last
step, whatever moment the signal comes, and no moment prints a traceback.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

_state = {"depth": 0, "pending": 0, "live": 0, "finished": False, "resent": False}
_SIGNALS = [signal.SIGINT] + ([signal.SIGTERM] if hasattr(signal, "SIGTERM") else [])
_watcher: list[tuple[threading.Thread, int]] = []  # the thread and its pipe's write end
_hook_before: list[Any] = [sys.unraisablehook]  # the unraisable hook :func:`install` replaced


def _forked() -> None:
    """A fork (``bezbeam serve``'s worker) starts afresh: no watcher thread (threads do
    not survive a fork; :func:`install` starts one), nothing held, nothing live."""
    _watcher.clear()
    _state.update(depth=0, pending=0, live=0, finished=False, resent=False)


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forked)

RESEND_POLL_S = 0.005
"""How often the watcher looks whether a held signal can be raised (seconds)."""


def _handler(signum: int, frame: FrameType | None) -> None:
    if _state["resent"]:  # the watcher's copy of a held signal
        _state["resent"] = False
        if not _state["pending"]:  # raised meanwhile at a section's end
            return
    if _state["finished"]:
        return
    _state["pending"] = signum
    if _state["live"] and not _state["depth"] and _unsafe(frame) is None:
        _state["pending"] = 0
        interrupt = KeyboardInterrupt()
        interrupt.bezbeam_signal = signum  # type: ignore[attr-defined]  # (see _unraisable)
        raise interrupt
    _wake()


def _wake() -> None:
    """Wake the watcher; a pipe takes no lock (a nested signal cannot deadlock)."""
    if _watcher:
        try:
            os.write(_watcher[0][1], b"\0")
        except OSError:  # full: it is awake already
            pass


def _unraisable(unraisable: Any) -> None:
    """``sys.unraisablehook`` while the handler is installed: the handler's
    ``KeyboardInterrupt`` raised where Python cannot propagate an exception and would
    print "Exception ignored" and lose it (a weakref callback or finaliser called from C
    that :func:`_unsafe` cannot see in the frames, e.g. numba's disposal of a type) is
    held again, and the watcher sends the signal once the main thread is out of there;
    anything else goes to the hook found at :func:`install`."""
    signum = getattr(unraisable.exc_value, "bezbeam_signal", 0)
    if not signum:
        _hook_before[0](unraisable)
    elif not _state["finished"]:
        _state["pending"] = signum
        _wake()


def _unsafe(frame: FrameType | None) -> str | None:
    """Why an exception cannot be raised at ``frame`` now (``None``: it can): inside an
    import, a C library's callback (llvmlite) or a finaliser, anywhere up the stack."""
    while frame is not None:
        code = frame.f_code
        name = code.co_filename
        if name.startswith("<frozen importlib"):
            return "import"
        if "llvmlite" in name:
            return "callback"
        if code.co_name == "__del__" or name.endswith(("weakref.py", "_weakrefset.py")):
            return "finaliser"
        frame = frame.f_back
    return None


def _watch(main: int, wake: int) -> None:
    """Send a held signal again once the main thread can raise it (a daemon thread,
    woken through the pipe ``wake``)."""
    while True:
        os.read(wake, 64)
        while _state["pending"] and not _state["finished"]:
            time.sleep(RESEND_POLL_S)
            signum = _state["pending"]
            if not (signum and _state["live"] and not _state["depth"]):
                continue
            if _unsafe(sys._current_frames().get(main)) is None:
                _state["resent"] = True
                signal.pthread_kill(main, signum)
                time.sleep(4 * RESEND_POLL_S)  # the handler runs at the next bytecode


def _ours() -> bool:
    return all(signal.getsignal(s) is _handler for s in _SIGNALS)


def install() -> None:
    """Install the handler for SIGINT and SIGTERM for the rest of the process (the
    ``bezbeam`` command's first act): from here on a signal is held until the command's
    work starts (:func:`interrupts`), then raised where it is safe."""
    for s in _SIGNALS:
        signal.signal(s, _handler)
    if sys.unraisablehook is not _unraisable:
        _hook_before[0] = sys.unraisablehook
        sys.unraisablehook = _unraisable
    if not _watcher and hasattr(signal, "pthread_kill"):
        main = threading.main_thread().ident
        assert main is not None
        read, write = os.pipe()
        os.set_blocking(write, False)
        thread = threading.Thread(target=_watch, args=(main, read), name="bezbeam-signals", daemon=True)
        thread.start()
        _watcher.append((thread, write))


def ignore() -> None:
    """The command has its exit status: SIGINT and SIGTERM are ignored from here to the
    end of the process (interpreter shutdown included)."""
    _state["finished"] = True
    for s in _SIGNALS:
        signal.signal(s, signal.SIG_IGN)


def finished() -> bool:
    """The last run's files are final (its summary written for good): a signal after
    this can no longer change what the run reports (it is dropped)."""
    return bool(_state["finished"])


def mark_finished(done: bool = True) -> None:
    """Say the run's files are final (``done``), or that a new run starts (main thread
    only: a sweep's worker threads leave the command interruptible)."""
    if threading.current_thread() is threading.main_thread():
        _state["finished"] = done
        if done:
            _state["pending"] = 0


def decided() -> None:
    """The run has taken its interrupt and is ending as interrupted: a further signal
    adds nothing and is dropped (so its summary is still written; main thread only)."""
    mark_finished()


def pending() -> bool:
    """A signal came and is held and not yet raised."""
    return bool(_state["pending"])


def take_pending() -> int:
    """The signal held (its number; 0: none), no longer held: for a caller that passes
    it on (the client of ``bezbeam serve`` to its worker)."""
    signum, _state["pending"] = int(_state["pending"]), 0
    return signum


def raise_pending() -> None:
    """Raise ``KeyboardInterrupt`` now if a signal is held (inside :func:`interrupts`,
    outside a section; e.g. a signal held while a run's files were being opened is
    raised where the solve loop reports it)."""
    if _state["pending"] and _state["live"] and not _state["depth"] and not _state["finished"]:
        _state["pending"] = 0
        raise KeyboardInterrupt


@contextmanager
def critical(deliver: bool = True) -> Iterator[None]:
    """Hold SIGINT and SIGTERM inside; raise ``KeyboardInterrupt`` at the end if one came
    (with ``deliver`` false it stays held, for :func:`raise_pending`)."""
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
    if deliver and threading.current_thread() is threading.main_thread():
        raise_pending()


@contextmanager
def interrupts() -> Iterator[None]:
    """The work a signal may stop: inside, a signal is raised where it is safe (a signal
    held before, e.g. while the command started, is raised on entry). Installs the
    handler for the length of the block if it is not installed (a run called from
    Python; main thread only: elsewhere, e.g. a sweep's worker thread, nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = None if _ours() else {s: signal.getsignal(s) for s in _SIGNALS}
    if previous is not None:  # a new command or run, in this process: nothing held, nothing final
        install()
        _state["pending"], _state["finished"] = 0, False
    _state["live"] += 1
    try:
        raise_pending()
        yield
    finally:
        _state["live"] -= 1
        if previous is not None:
            for s, handler in previous.items():
                signal.signal(s, handler)
            sys.unraisablehook = _hook_before[0]
            _state["pending"] = 0
