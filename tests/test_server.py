"""The warm server (``bezbeam serve``): a served command does what a local one does.

Each test starts its own server on a private socket (``BEZBEAM_SERVER_SOCKET``); the
suite's other commands run locally (``BEZBEAM_SERVER=0``, tests/conftest.py).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import HANG_LIMIT

ROOT = Path(__file__).resolve().parents[1]
BEZBEAM = [str(Path(sys.executable).with_name("bezbeam"))]
PENDULUM = ROOT / "samples" / "pendulum.toml"

pytestmark = pytest.mark.skipif(
    not Path(BEZBEAM[0]).exists() or not hasattr(os, "fork"),
    reason="needs the installed console command and fork (Linux, macOS)",
)


@pytest.fixture
def server(tmp_path):
    """A running server on a socket in ``tmp_path``; its environment for clients, its log."""
    env = {k: v for k, v in os.environ.items() if k != "BEZBEAM_SERVER"}
    env["BEZBEAM_SERVER_SOCKET"] = str(tmp_path / "s.sock")
    subprocess.run(BEZBEAM + ["serve", "--idle", "5"], env=env, check=True, timeout=HANG_LIMIT)
    log = tmp_path / "s.sock.log"
    yield env, log
    subprocess.run(BEZBEAM + ["serve", "--stop"], env=env, timeout=HANG_LIMIT)
    assert not (tmp_path / "s.sock").exists()


def served(log: Path) -> int:
    """How many commands the server's workers ran."""
    return sum(": ['" in line and "worker" in line for line in log.read_text().splitlines())


def run(args, env, **kw):
    return subprocess.run(BEZBEAM + args, env=env, capture_output=True, text=True, timeout=HANG_LIMIT, **kw)


def start_long_run(env, folder: Path, stderr) -> subprocess.Popen:
    """A served run of several seconds, returned once its first rows are written."""
    proc = subprocess.Popen(
        BEZBEAM + ["run", str(PENDULUM), "--t-end", "4", "--elements", "32", "--no-vtk", "-o", str(folder)],
        env=env,
        stderr=stderr,
        text=True,
    )
    deadline = time.monotonic() + HANG_LIMIT
    while not (folder / "sensors.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    return proc


def test_a_served_run_writes_the_files_of_a_local_run(server, tmp_path):
    env, log = server
    args = ["run", str(PENDULUM), "--t-end", "0.05", "--no-vtk", "--elements", "8"]
    a = run(args + ["-o", str(tmp_path / "served")], env)
    b = run(args + ["-o", str(tmp_path / "local")], {**env, "BEZBEAM_SERVER": "0"})
    assert a.returncode == b.returncode == 0, a.stderr + b.stderr
    assert served(log) == 1
    assert a.stdout == b.stdout
    deadline = time.monotonic() + HANG_LIMIT  # the worker's memory at its exit, in the log
    while " at exit: RSS " not in log.read_text() and time.monotonic() < deadline:
        time.sleep(0.05)
    memory = [line for line in log.read_text().splitlines() if " at exit: RSS " in line]
    assert len(memory) == 1, log.read_text()
    rss, pss, uss = (int(part.split()[1]) for part in memory[0].split("at exit: ", 1)[1].split(","))
    assert 0 < uss <= pss <= rss, memory[0]
    for name in ("sensors.csv",):
        assert (tmp_path / "served" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    sa, sb = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("served", "local"))
    for s in (sa, sb):
        s.pop("wall_time_s", None)
        s.pop("output", None)
    assert sa == sb


def test_bad_input_through_the_server_is_one_line_and_exit_2(server, tmp_path):
    env, log = server
    bad = tmp_path / "bad.toml"
    bad.write_text("title = 'x'\n[geometry\n")
    out = run(["run", str(bad), "-o", str(tmp_path / "out")], env)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and str(bad) in out.stderr and "Traceback" not in out.stderr
    assert served(log) == 1
    assert not (tmp_path / "out").exists()


def test_another_environment_runs_locally(server, tmp_path):
    env, log = server
    out = run(["info", str(ROOT / "samples" / "cad" / "hook.dxf")], {**env, "BEZBEAM_PROBE": "1"})
    assert out.returncode == 0, out.stderr
    assert served(log) == 0
    assert "another environment" in log.read_text()


def test_ctrl_c_reaches_the_worker_and_the_files_stay_consistent(server, tmp_path):
    env, log = server
    folder = tmp_path / "out"
    proc = start_long_run(env, folder, subprocess.PIPE)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=HANG_LIMIT)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    rows = (folder / "sensors.csv").read_text().splitlines()
    assert float(rows[-1].split(",")[0]) == pytest.approx(summary["t"])


def test_a_killed_client_stops_its_worker(server, tmp_path):
    env, log = server
    folder = tmp_path / "out"
    proc = start_long_run(env, folder, subprocess.DEVNULL)
    deadline = time.monotonic() + HANG_LIMIT
    proc.kill()
    proc.wait(timeout=HANG_LIMIT)
    while time.monotonic() < deadline:  # the worker sees the socket close and interrupts itself
        if (folder / "summary.json").exists():
            if json.loads((folder / "summary.json").read_text())["status"] == "interrupted":
                break
        time.sleep(0.1)
    assert json.loads((folder / "summary.json").read_text())["status"] == "interrupted"


def test_serve_status_and_stop(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "BEZBEAM_SERVER"}
    env["BEZBEAM_SERVER_SOCKET"] = str(tmp_path / "s.sock")
    assert run(["serve", "--status"], env).returncode == 1
    assert run(["serve", "--idle", "0"], env).returncode == 2
    assert run(["serve", "--stop"], env).returncode == 0
