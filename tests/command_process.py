"""A ``bezbeam`` command in a fresh process of its own, started as the console script
starts it (:func:`bezbeam.cli.entry`): for the tests of what the command's own process
does (its start, its imports, its collector) that ``main()`` called in the test's
process does not."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_PROGRAM = """
import atexit, sys
{before}
def _report():
{report}
atexit.register(_report)  # after the command's exit (entry() ends in sys.exit)
sys.argv = ["bezbeam", *{argv!r}]
from bezbeam.cli import entry
entry()
"""


def command_process(
    argv: Sequence[str],
    tmp_path: Path,
    *,
    before: str = "",
    report: str = "pass",
    env: dict[str, str] | None = None,
    timeout: float = 300,
) -> subprocess.CompletedProcess:
    """``bezbeam ARGV`` through ``entry()`` in a fresh Python: ``before`` runs first (an
    import hook), ``report`` (the body of a function, printing what the test reads) once
    the command has exited. No warm server takes the command: the server's socket is a
    path in ``tmp_path`` where none listens. ``env`` replaces the environment (default:
    this process's)."""
    program = _PROGRAM.format(
        before=textwrap.dedent(before),
        report=textwrap.indent(textwrap.dedent(report), "    "),
        argv=list(argv),
    )
    environment = dict(os.environ if env is None else env)
    environment.pop("BEZBEAM_SERVER", None)
    environment["BEZBEAM_SERVER_SOCKET"] = str(tmp_path / "no-server.sock")
    return subprocess.run(
        [sys.executable, "-c", program],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=environment,
        timeout=timeout,
        check=False,
    )


_WHO = """
import importlib.abc
_seen = {{}}
class _Who(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name in {modules!r} and name not in _seen:
            f = sys._getframe(1)
            while f and any(part in f.f_code.co_filename for part in {skip!r}):
                f = f.f_back
            _seen[name] = f.f_code.co_filename if f else "?"
        return None
sys.meta_path.insert(0, _Who())
"""


def first_importers(
    argv: Sequence[str],
    tmp_path: Path,
    modules: Sequence[str],
    skip: Sequence[str] = ("importlib", "<frozen"),
) -> tuple[subprocess.CompletedProcess, dict[str, str]]:
    """The command's process (:func:`command_process`) and, for each of ``modules`` it
    imported, the file that imported it first: the innermost frame of the import whose
    file names none of ``skip`` (importlib's own frames, and e.g. a library's whose
    imports on the command's behalf count as the command's)."""
    done = command_process(
        argv,
        tmp_path,
        before=_WHO.format(modules=tuple(modules), skip=tuple(skip)),
        report="for name, who in sorted(_seen.items()):\n    print('imported', name, who)",
    )
    seen = {}
    for line in done.stdout.splitlines():
        if line.startswith("imported "):
            _, name, who = line.split(" ", 2)
            seen[name] = who
    return done, seen
