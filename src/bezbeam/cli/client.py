"""Hand a ``bezbeam`` command to a running warm server (``bezbeam serve``), if there is one.

A command run in a fresh process spends most of a short run starting up: the imports of
numpy and SciPy and the load of the compiled kernels (ahead of time, or
numba's from its cache; README, performance). ``bezbeam serve`` keeps one process with all of that
loaded; :func:`delegate` sends it the command line, the working folder, the
environment, the resource limits and the terminal's file descriptors (``SCM_RIGHTS``),
and the server forks a worker that runs the command exactly as this process would, on
this process's stdin, stdout and stderr (:mod:`bezbeam.cli.serve`). Ctrl-C and SIGTERM
here are passed on to the worker; if this process dies, the worker sees its socket
close and interrupts itself, so the run stops with its files consistent.

Nothing changes without a server: the command runs here. The server is not used when
``BEZBEAM_SERVER=0``, for ``bezbeam serve`` itself, and when it would not run the
command as this process would: another Python, another ``sys.path`` (another
checkout), environment variables read at import time that differ (``NUMBA_*``,
``PYTHON*``, ``MPL*``, ``VTK_*``, ``BEZBEAM_*``, ...), or a source file of bezbeam
changed since it started (it then exits). Standard library only: this runs before
anything else is imported.
"""

from __future__ import annotations

import json
import os
import signal
import struct
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # socket is imported once a server's socket file is there
    import socket

SERVER_ENV = "BEZBEAM_SERVER"
"""``0``: never hand commands to a server."""
SOCKET_ENV = "BEZBEAM_SERVER_SOCKET"
"""The server's socket (default :func:`socket_path`)."""
IMPORT_TIME_ENV = ("NUMBA_", "PYTHON", "MPL", "VTK_", "BEZBEAM_", "OMP_", "OPENBLAS_", "MKL_", "LD_")
"""Prefixes of the environment variables that modules read when they are imported: a
server started with other values would not run the command as this process would."""
CONNECT_TIMEOUT = 2.0
"""Seconds to wait for the server's answer before running the command here."""


def socket_path() -> str:
    """``$BEZBEAM_SERVER_SOCKET``, else ``server-UID.sock`` in bezbeam's cache folder."""
    given = os.environ.get(SOCKET_ENV)
    if given:
        return given
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "bezbeam", f"server-{os.getuid()}.sock")


def identity() -> dict[str, Any]:
    """What must be equal for a server's worker to run a command as this process would."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k.startswith(IMPORT_TIME_ENV) and not k.startswith((SERVER_ENV, SOCKET_ENV))
    }
    return {
        "executable": os.path.realpath(sys.executable),
        "version": list(sys.version_info[:3]),
        "path": [os.path.realpath(p) if p else p for p in sys.path],
        "env": env,
    }


def send_message(sock: socket.socket, payload: dict[str, Any]) -> None:
    data = json.dumps(payload).encode()
    sock.sendall(struct.pack("!I", len(data)) + data)


def receive_message(sock: socket.socket, limit: int = 1 << 24) -> dict[str, Any] | None:
    """One length-prefixed JSON message; ``None`` if the peer closed first."""
    head = _receive_exactly(sock, 4)
    if head is None:
        return None
    (size,) = struct.unpack("!I", head)
    if size > limit:
        raise ValueError(f"message of {size} bytes (limit {limit})")
    body = _receive_exactly(sock, size)
    return None if body is None else json.loads(body)


def _receive_exactly(sock: socket.socket, size: int) -> bytes | None:
    chunks, got = [], 0
    while got < size:
        chunk = sock.recv(size - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _limits() -> dict[str, list[int]]:
    import resource

    out = {}
    for name in ("RLIMIT_FSIZE", "RLIMIT_AS", "RLIMIT_DATA", "RLIMIT_NOFILE", "RLIMIT_CPU"):
        if hasattr(resource, name):
            out[name] = list(resource.getrlimit(getattr(resource, name)))
    return out


def delegate(argv: list[str]) -> int | None:
    """Run ``argv`` on the warm server and return its exit status, or ``None`` when the
    command is to run in this process (no server, or it would not run it alike)."""
    if os.environ.get(SERVER_ENV) == "0" or (argv[:1] == ["serve"]):
        return None
    path = socket_path()
    if not os.path.exists(path):
        return None
    import socket

    if not hasattr(socket, "send_fds"):
        return None
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.settimeout(CONNECT_TIMEOUT)
        sock.connect(path)
        socket.send_fds(sock, [b"F"], [0, 1, 2])
        send_message(
            sock,
            {
                "identity": identity(),
                "argv": list(argv),
                "cwd": os.getcwd(),
                "env": dict(os.environ),
                "limits": _limits(),
                "umask": _umask(),
            },
        )
        answer = receive_message(sock)
    except (OSError, ValueError):
        sock.close()
        return None
    if not answer or "pid" not in answer:
        sock.close()
        return None
    return _wait(sock, int(answer["pid"]))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _wait(sock: socket.socket, pid: int) -> int:
    """Pass SIGINT, SIGTERM and SIGHUP on to the worker ``pid`` until it reports its exit
    status (the worker stops itself if this process goes away)."""

    def forward(signum: int, frame: object) -> None:
        try:
            os.kill(pid, signum)
        except ProcessLookupError:
            pass

    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, forward)
    from ..study.interrupts import take_pending

    held = take_pending()  # came while the command was handed over
    if held:
        forward(held, None)
    sock.settimeout(None)
    try:
        final = receive_message(sock)
    except (OSError, ValueError):
        final = None
    finally:
        sock.close()
    if final is None or "status" not in final:
        print("bezbeam: error: the server's worker ended without an exit status", file=sys.stderr)
        return 1
    return int(final["status"])
