"""``bezbeam serve``: a warm server that runs later commands without their start-up.

    bezbeam serve            # start it in the background (until --stop or idle)
    bezbeam run samples/pendulum.toml     # now runs in a fork of the warm server
    bezbeam serve --status | --stop

The server imports numpy, SciPy, aggdraw, Pillow, matplotlib, meshio, ezdxf, svgelements and
bezbeam once, runs the kernel warm-up (:mod:`bezbeam.study.warm`, which loads the
ahead-of-time kernels, or numba and the compiled kernels from numba's cache where those
are not built) and draws a throw-away chart and plot; then it waits on a Unix socket
(:func:`bezbeam.cli.client.socket_path`). For each command a client sends
(:func:`bezbeam.cli.client.delegate`), it forks a worker: the worker takes the client's
stdin, stdout and stderr, working folder, environment, umask and resource limits, and
runs the command through :func:`bezbeam.cli.main` with the console command's signal
handling, then reports the exit status (and appends its memory at exit, RSS, PSS and
USS, to the server's log). A fork of a loaded process starts in
milliseconds, so a command costs what its own work costs.

The server refuses a command it would not run alike (another Python, ``sys.path`` or
import-time environment: the client then runs it itself), and exits when a source file
of bezbeam has changed since it started, after ``--idle`` minutes without a command, on
``--stop`` and on SIGTERM. Only this user can connect (the socket's folder is 0700).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from .. import vocabulary as V

HELP = "keep a warm bezbeam process that runs later commands without their start-up"


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "serve",
        help=HELP,
        description=HELP
        + ". Later bezbeam commands of this user (same Python, same environment) run in a fork"
        " of it, without the seconds of imports and kernel loading; BEZBEAM_SERVER=0 runs a"
        " command without it.",
    )
    action = p.add_mutually_exclusive_group()
    action.add_argument("--stop", action="store_true", help="stop the running server")
    action.add_argument("--status", action="store_true", help="say whether a server runs (exit 0) or not (1)")
    p.add_argument(
        "--idle",
        type=float,
        default=V.SERVER_IDLE_MINUTES,
        metavar="MINUTES",
        help=f"exit after this many minutes without a command (default {V.SERVER_IDLE_MINUTES:g})",
    )
    p.add_argument("--foreground", action="store_true", help="serve in this process (log on stderr)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .client import socket_path

    path = socket_path()
    pid = _running(path)
    if args.status:
        print(f"bezbeam: server running (pid {pid}, {path})" if pid else "bezbeam: no server running")
        return V.EXIT_OK if pid else 1
    if args.stop:
        if not pid:
            print("bezbeam: no server running", file=sys.stderr)
            return V.EXIT_OK
        import signal

        os.kill(pid, signal.SIGTERM)
        for _ in range(100):
            if not _alive(pid):
                break
            time.sleep(0.05)
        print(f"bezbeam: server stopped (pid {pid})", file=sys.stderr)
        return V.EXIT_OK
    import socket

    if not hasattr(socket, "AF_UNIX") or not hasattr(socket, "send_fds") or not hasattr(os, "fork"):
        raise RuntimeError("bezbeam serve needs Unix sockets and fork (Linux, macOS)")
    if not args.idle > 0:
        from ..errors import InputError

        raise InputError("", "--idle", f"{args.idle:g} minutes: must be positive")
    if pid:
        print(f"bezbeam: server already running (pid {pid}, {path})", file=sys.stderr)
        return V.EXIT_OK
    if args.foreground:
        return serve(path, args.idle * 60.0)
    return _start_background(path, args.idle * 60.0)


def _pid_file(path: str) -> Path:
    return Path(path + ".pid")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _running(path: str) -> int | None:
    """The pid of the server on ``path``, if one answers there."""
    try:
        pid = int(_pid_file(path).read_text().strip())
    except (OSError, ValueError):
        return None
    return pid if _alive(pid) and os.path.exists(path) else None


def _start_background(path: str, idle: float) -> int:
    """Fork a detached server and wait until it listens (its warm-up takes seconds)."""
    started = time.perf_counter()
    pid = os.fork()
    if pid == 0:  # the server: its own session, no terminal, its log beside the socket
        os.setsid()
        if os.fork():
            os._exit(0)
        # O_APPEND: the workers append their memory line to the same log (_memory_line)
        log = os.open(path + ".log", os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_APPEND, 0o600)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(log, 1)
        os.dup2(log, 2)
        status = 1
        try:
            status = serve(path, idle)
        finally:
            os._exit(status)
    os.waitpid(pid, 0)
    deadline = time.monotonic() + V.SERVER_START_TIMEOUT
    while time.monotonic() < deadline:
        running = _running(path)
        if running:
            spent = time.perf_counter() - started
            print(f"bezbeam: server ready (pid {running}, {path}, warm in {spent:.1f} s)", file=sys.stderr)
            return V.EXIT_OK
        time.sleep(0.05)
    raise RuntimeError(f"{path}: the server did not start in {V.SERVER_START_TIMEOUT:g} s (see {path}.log)")


def _preload() -> None:
    """Import and warm what commands use, so that a worker's fork has it loaded."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    import scipy.sparse.linalg  # noqa: F401

    from ..study import run as _run  # noqa: F401
    from ..study.warm import warm

    warm()
    from . import build_parser

    build_parser()
    try:
        from ..viz import plots

        plots.warm()
    except ImportError:  # pragma: no cover - matplotlib is a dependency
        pass
    import importlib

    for name in ("meshio", "ezdxf", "svgelements"):  # the VTK writer, the DXF and SVG readers
        try:
            importlib.import_module(name)
        except ImportError:  # pragma: no cover - dependencies
            pass


def _sources() -> dict[str, int]:
    """``mtime_ns`` of every source file of the package (a change stops the server)."""
    root = Path(__file__).resolve().parents[1]
    return {str(p): p.stat().st_mtime_ns for p in root.rglob("*.py")}


def serve(path: str, idle: float) -> int:
    """Listen on ``path`` until idle for ``idle`` seconds, stopped, or stale."""
    import signal
    import socket

    from .client import identity, receive_message, send_message

    folder = os.path.dirname(path) or "."
    os.makedirs(folder, mode=0o700, exist_ok=True)
    started = time.perf_counter()
    own = identity()  # before the imports: bezbeam sets NUMBA_CACHE_DIR when loading numba
    global _LOG
    _LOG = os.dup(2)  # the server's log, for the workers' memory lines (their fd 2 is the client's)
    _preload()
    sources = _sources()
    stopping = []
    signal.signal(signal.SIGTERM, lambda signum, frame: stopping.append(signum))
    signal.signal(signal.SIGINT, lambda signum, frame: stopping.append(signum))
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    temporary = f"{path}.{os.getpid()}.tmp"
    listener.bind(temporary)
    os.chmod(temporary, 0o600)
    listener.listen(16)
    os.replace(temporary, path)
    _pid_file(path).write_text(f"{os.getpid()}\n")
    print(
        f"bezbeam server {os.getpid()} on {path}, warm in {time.perf_counter() - started:.1f} s", flush=True
    )
    listener.settimeout(1.0)
    last = time.monotonic()
    workers: set[int] = set()
    try:
        while not stopping and time.monotonic() - last < idle:
            _reap(workers)
            try:
                conn, _ = listener.accept()
            except TimeoutError:
                continue
            except InterruptedError:  # pragma: no cover - PEP 475 retries
                continue
            last = time.monotonic()
            with conn:
                try:
                    conn.settimeout(5.0)
                    _, fds, _, _ = socket.recv_fds(conn, 1, 3)
                    request = receive_message(conn)
                except (OSError, ValueError):
                    continue
                if request is None or len(fds) != 3:
                    _close(fds)
                    continue
                stale = _sources() != sources
                if stale or request.get("identity") != own:
                    reason = "stale" if stale else "another environment"
                    print(f"bezbeam server: {reason}: {request.get('argv')}", flush=True)
                    send_message(conn, {"local": reason})
                    _close(fds)
                    if stale:
                        print("bezbeam server: a source file changed; exiting", flush=True)
                        break
                    continue
                pid = os.fork()
                if pid == 0:
                    listener.close()
                    _worker(conn, fds, request)  # never returns
                workers.add(pid)
                _close(fds)
                print(f"bezbeam server: worker {pid}: {request['argv']}", flush=True)
                _reap(workers)
    finally:
        listener.close()
        for p in (path, str(_pid_file(path))):
            try:
                if p == path and _pid_file(path).read_text().strip() != str(os.getpid()):
                    continue
                os.unlink(p)
            except OSError:
                pass
    return V.EXIT_OK


_LOG: int | None = None
"""A descriptor of the server's log, inherited by the workers."""


def _memory_line() -> str:
    """This process's memory now, from ``/proc/self/smaps_rollup`` (Linux): ``Rss``, ``Pss``
    (shared pages divided among the processes that map them) and the private pages
    (USS: what the worker alone holds, beside what it shares with the server)."""
    try:
        with open("/proc/self/smaps_rollup", encoding="ascii", errors="replace") as f:
            fields = dict(line.split(":", 1) for line in f.read().splitlines()[1:] if ":" in line)
    except OSError:
        return ""
    kb = {k: int(v.split()[0]) for k, v in fields.items() if v.split() and v.split()[0].isdigit()}
    uss = kb.get("Private_Clean", 0) + kb.get("Private_Dirty", 0)
    return (
        f"bezbeam server: worker {os.getpid()} at exit: RSS {kb.get('Rss', 0)} kB,"
        f" PSS {kb.get('Pss', 0)} kB, USS {uss} kB\n"
    )


def _reap(workers: set[int]) -> None:
    """Collect finished workers; the log says each one's exit and peak memory."""
    for pid in list(workers):
        try:
            done, status, usage = os.wait4(pid, os.WNOHANG)
        except ChildProcessError:
            workers.discard(pid)
            continue
        if done:
            workers.discard(pid)
            code = os.waitstatus_to_exitcode(status)
            print(f"bezbeam server: worker {pid} exit {code}, peak RSS {usage.ru_maxrss} kB", flush=True)


def _close(fds: list[int]) -> None:
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass


def _worker(conn: Any, fds: list[int], request: dict[str, Any]) -> None:
    """Run one command in this fork, as the client's process would, and report its status."""
    import io
    import resource
    import signal
    import threading

    from ..study import interrupts
    from . import flush_streams, main
    from .client import send_message

    status = 1
    try:
        interrupts.install()  # as the console command (cli.entry): held until main's work
        for s in (signal.SIGHUP, signal.SIGCHLD):
            signal.signal(s, signal.SIG_DFL)
        os.setsid()
        for target, fd in enumerate(fds):
            os.dup2(fd, target)
            os.close(fd)
        for name, (soft, hard) in request.get("limits", {}).items():
            try:
                resource.setrlimit(getattr(resource, name), (soft, hard))
            except (ValueError, OSError):
                pass
        os.umask(int(request.get("umask", 0o022)))
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        sys.argv = ["bezbeam", *request["argv"]]
        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), line_buffering=os.isatty(1))
        sys.stderr = io.TextIOWrapper(
            io.FileIO(2, "w", closefd=False), line_buffering=True, errors="backslashreplace"
        )
        conn.settimeout(None)
        send_message(conn, {"pid": os.getpid()})

        def watch() -> None:  # the client went away: stop as Ctrl-C would
            try:
                while conn.recv(1):
                    pass
            except OSError:
                pass
            os.kill(os.getpid(), signal.SIGINT)

        threading.Thread(target=watch, daemon=True).start()
        status = main(request["argv"])
        interrupts.ignore()
    except KeyboardInterrupt:  # before main's own handling took over
        print("bezbeam: interrupted", file=sys.stderr)
        status = V.EXIT_INTERRUPTED
    except BaseException:  # pragma: no cover - reported to the client like a crash
        import traceback

        traceback.print_exc()
        status = 1
    finally:
        flush_streams()
        try:
            send_message(conn, {"status": status})
        except OSError:
            pass
        if _LOG is not None:
            try:
                os.write(_LOG, _memory_line().encode())
            except OSError:
                pass
        os._exit(status)
