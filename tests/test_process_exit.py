"""``bezbeam.cli.leave``: how the console command's own process ends. Its work done, it
flushes the streams, runs the functions registered with atexit and leaves with
``os._exit`` instead of tearing the interpreter down; with a thread other than a daemon
still running, or streams it cannot flush, it shuts down as Python always does."""

from __future__ import annotations

import os
import subprocess
import sys

from command_process import ROOT, command_process

SAMPLE = ROOT / "samples" / "pendulum.toml"

# An object made once the command is done (the atexit report, after the collector froze
# the command's objects): its finaliser runs only if the interpreter is torn down (a
# normal shutdown clears sys), never after os._exit.
_MARK = """
import os
class _Mark:
    def __del__(self, write=os.write, fd=os.open({path!r}, os.O_WRONLY | os.O_CREAT)):
        write(fd, b"torn down")
"""
_MADE = "sys._teardown_mark = _Mark()"


def test_a_command_ends_without_tearing_the_interpreter_down_and_says_everything(tmp_path):
    marked = tmp_path / "teardown"
    report = _MADE + "\nprint('atexit ran')"
    done = command_process(
        ["info", str(SAMPLE)], tmp_path, before=_MARK.format(path=str(marked)), report=report
    )
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == f"{SAMPLE}: Flexible pendulum (Bezier element)"  # the whole output, in order
    assert lines[-1] == "atexit ran"  # the atexit functions ran, after the command
    assert marked.read_text() == ""  # and no teardown followed


def test_errors_and_help_keep_their_status_and_text(tmp_path):
    missing = tmp_path / "missing.toml"
    done = command_process(["run", str(missing)], tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == f"bezbeam: error: {missing}: No such file or directory"
    done = command_process(["--help"], tmp_path)
    assert done.returncode == 0 and done.stdout.rstrip().endswith("130 interrupted.")


def test_a_thread_still_running_gets_the_normal_shutdown(tmp_path):
    """A thread that is not a daemon (a user's plug-in, a pool left open) is waited for, as
    Python's shutdown does, and the interpreter is torn down after it."""
    marked, finished = tmp_path / "teardown", tmp_path / "finished"
    before = _MARK.format(path=str(marked)) + (
        "import threading, time\n"
        f"threading.Thread(target=lambda: (time.sleep(0.5), open({str(finished)!r}, 'w').write('done'))).start()\n"
    )
    done = command_process(["info", str(SAMPLE)], tmp_path, before=before, report=_MADE)
    assert done.returncode == 0, done.stderr
    assert finished.read_text() == "done"
    assert marked.read_text() == "torn down"


def test_a_closed_pipe_is_an_error_of_one_line(tmp_path):
    """stdout closed by its reader (``bezbeam info | head -0``): the command's own error,
    as before the process ended this way, and no hang."""
    program = f"import sys\nsys.argv = ['bezbeam', 'info', {str(SAMPLE)!r}]\nfrom bezbeam.cli import entry\nentry()\n"
    env = dict(os.environ, BEZBEAM_SERVER_SOCKET=str(tmp_path / "no-server.sock"))
    env.pop("BEZBEAM_SERVER", None)
    reader = subprocess.Popen(
        [sys.executable, "-c", program], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=env
    )
    assert reader.stdout is not None and reader.stderr is not None
    reader.stdout.close()  # nothing read: the command's first flush meets a closed pipe
    err = reader.stderr.read().decode()
    assert reader.wait(timeout=120) == 2
    assert err == "bezbeam: error: [Errno 32] Broken pipe\n"
