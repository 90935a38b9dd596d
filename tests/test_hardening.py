"""Hardening (issue 18): every probe case refused at once with one line naming the file,
the key and the limit; special files named for what they are; output faults (full disk,
file-size limit, read-only, a folder in use) with their own exit status and every file
whole; an earlier run's outputs cleaned; interrupted runs whose files agree."""

from __future__ import annotations

import copy
import errno
import json
import os
import re
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from bezbeam import vocabulary as V
from bezbeam.cli import main
from bezbeam.errors import InputError
from bezbeam.io.files import FolderLock, read_bounded
from bezbeam.io.results import read_sensors
from bezbeam.io.scenario import parse_scenario, read_document, read_scenario
from bezbeam.io.vtk import read_pvd
from bezbeam.study.run import clean_outputs, run
from conftest import HANG_LIMIT

ROOT = Path(__file__).resolve().parents[1]
PENDULUM = ROOT / "samples" / "pendulum.toml"
SRC = str(ROOT / "src")


def pendulum(**changes) -> dict:
    """The pendulum sample's document with ``changes`` (``"table.key": value``; value
    ``None`` deletes the key)."""
    doc = tomllib.loads(PENDULUM.read_text())
    for path, value in changes.items():
        *tables, key = path.split(".")
        node = doc
        for t in tables:
            node = node.setdefault(t, {})
        if value is None:
            node.pop(key, None)
        else:
            node[key] = value
    return doc


def refused(doc: dict, file: str = str(PENDULUM)) -> InputError:
    from bezbeam.study.simulate import prepare

    with pytest.raises(InputError) as info:
        prepare(parse_scenario(file, doc))
    message = str(info.value)
    assert "\n" not in message and message.startswith(file)
    return info.value


# -- the probe cases: up-front limits and ranges -------------------------------------


PROBES = [
    ({"geometry.line": None, "geometry.bezier": [[0.0, 0.0]] * 4}, "geometry", "size"),
    ({"geometry.line": {"start": [0.0, 0.0], "end": [1e300, 0.0]}}, "geometry.line.end[0]", "limit of 1e+30"),
    ({"geometry.line": {"start": [0.0, 0.0], "end": [1e-300, 0.0]}}, "geometry.line.end", "coincide"),
    ({"geometry.line": {"start": [0.0, 0.0], "end": [1e9, 0.0]}}, "geometry", "outside [1e-06, 1e+06]"),
    ({"geometry.scale": 1e-300}, "geometry", "outside [1e-06, 1e+06]"),
    ({"mesh.elements": 10**7}, "mesh.elements", "limit of 10,000"),
    ({"mesh.elements": 10**9}, "mesh.elements", "limit of 10,000"),
    ({"mesh.elements": None, "mesh.max_length": 1e-6}, "mesh.max_length", "limit of 10,000"),
    ({"analysis.dt": 1e-12, "analysis.t_end": 10.0}, "analysis.dt", "limit of 10,000,000"),
    ({"analysis.dt": 5e-324}, "analysis.dt", "limit of 1e-12 s"),
    ({"section.height": 1e300}, "section.height", "limit of 1e+30"),
    ({"section.height": 1e-300}, "section.height", "[1e-09, 1e+06]"),
    ({"material.rho": 1e-300}, "material.rho", "[1e-06, 1e+06]"),
    ({"material.E": 1e29}, "material.E", "[0.001, 1e+15]"),
    ({"model.penalty": 1e300}, "model.penalty", "limit of 1e+30"),
    ({"model.penalty": 1e20}, "model.penalty", "[1e-06, 1e+06]"),
    ({"output.sensors": ["end"] * 100_000}, "output.sensors", "limit of 1,000"),
    ({"title": "x" * 10_000_000}, "title", "limit of 1,000"),
    ({"title": "a\nb"}, "title", "one line"),
    ({"analysis.type": "modes", "analysis.count": 10**9}, "analysis.count", "limit of 1,000"),
    ({"analysis.type": "modes", "analysis.count": 200}, "analysis.count", "at most 99"),
    ({"analysis.type": "static", "analysis.steps": 10**9}, "analysis.steps", "limit of 100,000"),
]


@pytest.mark.parametrize(("changes", "key", "text"), PROBES, ids=[p[1] + ":" + p[2] for p in PROBES])
def test_probe_case_is_refused_at_once_naming_key_and_limit(changes, key, text):
    doc = pendulum(**{k: v for k, v in changes.items() if k != "analysis.type"})
    if "analysis.type" in changes:
        doc["analysis"] = {"type": changes["analysis.type"]} | {
            k.split(".")[1]: v
            for k, v in changes.items()
            if k.startswith("analysis.") and k != "analysis.type"
        }
    started = time.perf_counter()
    error = refused(doc)
    assert error.where == key and text in error.what, str(error)
    assert time.perf_counter() - started < 30  # no hang (a loose bound: not a timing test)


def test_segments_beyond_the_limit_are_refused():
    n = V.MAX_SEGMENTS + 1
    points = np.column_stack([np.linspace(0.0, 1.0, 3 * n + 1), np.zeros(3 * n + 1)]).tolist()
    doc = pendulum(**{"geometry.line": None, "geometry.bezier": points, "mesh.elements": n})
    error = refused(doc)
    assert error.where == "geometry" and "10,001 curve segments" in error.what


def test_nesting_beyond_the_limit_is_refused(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text(PENDULUM.read_text() + "\nx = " + "[" * 500 + "]" * 500 + "\n")
    with pytest.raises(InputError, match=f"nested deeper than the limit of {V.MAX_NESTING}") as info:
        read_document(path)
    assert info.value.file == str(path) and info.value.where.startswith("line ")
    path.write_text('title = "[[[[{{{{ # not nesting"\n' + PENDULUM.read_text().split("\n", 4)[-1])
    read_document(path)  # brackets in strings and comments do not count


@pytest.mark.parametrize("kind", ["directory", "fifo", "link to /dev/zero"])
@pytest.mark.parametrize("key", ["load.time.file", "geometry.file", "scenario"])
def test_special_files_are_named_for_what_they_are_and_never_read(tmp_path, kind, key):
    target = tmp_path / ("special.csv" if key == "load.time.file" else "special.dxf")
    if kind == "directory":
        target.mkdir()
        said = "is a directory"
    elif kind == "fifo":
        os.mkfifo(target)
        said = "is a FIFO"
    else:
        target.symlink_to("/dev/zero")
        said = "is a character device (a link to /dev/zero)"
    scenario = tmp_path / "s.toml"
    if key == "scenario":
        scenario = target
    else:
        doc = PENDULUM.read_text()
        if key == "load.time.file":
            doc = doc.replace(
                "g = [0.0, -9.81]\n",
                f'g = [0.0, -9.81]\ntime = {{ type = "table", file = "{target.name}" }}\n',
            )
        else:
            doc = doc.replace("line = { start = [0.0, 0.0], end = [1.2, 0.0] }", f'file = "{target.name}"')
        scenario.write_text(doc)
    with pytest.raises(InputError, match=re.escape(said)) as info:
        read_scenario(scenario)
    assert info.value.file == str(scenario)
    if key != "scenario":
        assert info.value.where == ("load[0].time.file" if key == "load.time.file" else "geometry.file")


def test_reads_stop_at_the_limit(tmp_path):
    path = tmp_path / "big.csv"
    with open(path, "wb") as f:
        f.truncate(V.MAX_TABLE_BYTES + 1)  # sparse: no disk used
    with pytest.raises(InputError, match="more than the limit of 67,108,864"):
        read_bounded(path, V.MAX_TABLE_BYTES, file="s.toml", where="load[0].time.file")
    (tmp_path / "small.csv").write_text("0,1\n")
    assert read_bounded(tmp_path / "small.csv", 10, file="s.toml", where="x") == b"0,1\n"


def test_time_table_rows_beyond_the_limit_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(V, "MAX_TABLE_ROWS", 5)
    (tmp_path / "f.csv").write_text("".join(f"{i},{i}\n" for i in range(7)))
    doc = PENDULUM.read_text().replace(
        "g = [0.0, -9.81]\n", 'g = [0.0, -9.81]\ntime = { type = "table", file = "f.csv" }\n'
    )
    (tmp_path / "s.toml").write_text(doc)
    with pytest.raises(InputError, match="line 6: more than the limit of 5 rows"):
        read_scenario(tmp_path / "s.toml")


def test_a_time_table_of_one_row_runs(tmp_path):
    (tmp_path / "f.csv").write_text("0,1\n")
    doc = PENDULUM.read_text().replace(
        "g = [0.0, -9.81]\n", 'g = [0.0, -9.81]\ntime = { type = "table", file = "f.csv" }\n'
    )
    (tmp_path / "s.toml").write_text(doc)
    from bezbeam.study.simulate import simulate

    solution = simulate(read_scenario(tmp_path / "s.toml").with_overrides(t_end=0.002))
    assert solution.ok and len(solution.t) == 3


def test_sweep_case_counts_are_bounded_before_cases_are_made(tmp_path):
    from bezbeam.study.sweep import read_sweep

    path = tmp_path / "sweep.toml"
    path.write_text(
        f'base = "{PENDULUM}"\n[random]\nsamples = 1000000000\n'
        '[random.params]\n"material.E" = { distribution = "uniform", low = 1e5, high = 1e6 }\n'
    )
    with pytest.raises(InputError, match="random.samples: 1,000,000,000 cases, more than the limit"):
        read_sweep(path)
    values = ", ".join(str(1e5 + i) for i in range(100))
    grid = "\n".join(f'"{k}" = [{values}]' for k in ("material.E", "material.rho", "section.width"))
    path.write_text(f'base = "{PENDULUM}"\n[grid]\n{grid}\n')
    with pytest.raises(InputError, match="grid: 1,000,000 cases, more than the limit of 100,000"):
        read_sweep(path)
    path.write_text('base = "/dev/zero"\n[grid]\n"material.E" = [1e5]\n')
    with pytest.raises(InputError, match="base: /dev/zero is a character device"):
        read_sweep(path)


def test_npz_header_claiming_more_than_the_file_holds_is_refused(tmp_path):
    import io
    import zipfile

    from bezbeam.io.dofs import read_dofs

    header = np.lib.format.header_data_from_array_1_0(np.zeros(1))
    header["shape"] = (10**10,)
    member = io.BytesIO()
    np.lib.format.write_array_header_1_0(member, header)
    member.write(np.zeros(4).tobytes())
    path = tmp_path / "claim.npz"
    with zipfile.ZipFile(path, "w") as z:
        for name, array in (("kind", np.array("ancf")), ("lengths", np.ones(1))):
            buffer = io.BytesIO()
            np.save(buffer, array)
            z.writestr(f"{name}.npy", buffer.getvalue())
        z.writestr("dofs.npy", member.getvalue())
    with pytest.raises(InputError, match=r"dofs: the header claims shape \(10000000000,\)"):
        read_dofs(path)


def test_the_meshing_work_grows_linearly():
    """4,000 elements set up with at most 4.5 times the speed evaluations of 1,000 (the old
    adaptive arc length per element made it 50 times the time): counted, not timed."""
    from bezbeam.isogeo import bezier, mesh_chain

    chain = bezier.chain_from_line(np.zeros(2), np.array([1.0, 0.0]))
    calls = {"n": 0}
    original = bezier._speed

    def counting(hodograph, t):
        calls["n"] += np.size(t)
        return original(hodograph, t)

    counts = []
    for n in (1000, 4000):
        calls["n"] = 0
        bezier._speed = counting
        try:
            mesh_chain(chain, elements=n)
        finally:
            bezier._speed = original
        counts.append(calls["n"])
    assert 0 < counts[1] <= 4.5 * counts[0]


def test_parameters_at_lengths_match_the_scalar_newton(rng):
    from bezbeam.isogeo import bezier

    for _ in range(100):
        segment = rng.normal(size=(4, 2)) * 10 ** rng.uniform(-3, 3) + rng.normal(size=2) * 10 ** rng.uniform(
            0, 4
        )
        total = bezier.arc_length(segment)
        s = total * np.arange(1, 20) / 20
        t = bezier.parameters_at_lengths(segment, s, total)
        assert np.all(np.diff(t) > 0)
        lengths = np.array([bezier.arc_length(segment, 0.0, x) for x in t])
        assert np.abs(lengths - s).max() <= 1e-12 * total


# -- output faults -------------------------------------------------------------------


def short_pendulum(tmp_path: Path, t_end: float = 0.02, **extra) -> Path:
    doc = PENDULUM.read_text().replace("t_end = 1.0", f"t_end = {t_end}").replace("every = 10", "every = 5")
    for key, value in extra.items():
        doc = doc.replace(key, value)
    path = tmp_path / "p.toml"
    path.write_text(doc)
    return path


def check_consistent(out: Path, status: str | None = None) -> dict:
    """The invariants of a run's folder: summary, sensors.csv and the .pvd agree on the
    last step; every listed .vtu exists and reads; nothing unlisted; no temporary file."""
    import meshio

    summary = json.loads((out / "summary.json").read_text())
    if status is not None:
        assert summary["status"] == status
    text = (out / "sensors.csv").read_bytes()
    assert not text or text.endswith(b"\r\n")  # no half row
    rows = read_sensors(out / "sensors.csv")
    if not len(rows["t"]):  # interrupted before the initial state was recorded
        assert summary["steps"] == 0 and "t" not in summary and summary["status"] != "ok"
        return summary
    assert len(rows["t"]) == summary["steps"] + 1  # the initial state and every step
    assert rows["t"][-1] == summary.get("t", summary.get("load_factor"))
    if (out / "beam.pvd").exists():
        for name in ("beam", "control"):
            entries = read_pvd(out / f"{name}.pvd")
            listed = {p.name for _, p in entries}
            assert listed == {p.name for p in (out / name).glob("*.vtu")}
            for _, path in entries:
                meshio.read(path)
            assert entries[-1][0] == rows["t"][-1]
    assert not [p for p in out.rglob(".*tmp*")]
    return summary


def test_disk_full_mid_run_is_an_output_error_and_the_files_stay_whole(tmp_path, monkeypatch, capsys):
    import bezbeam.io.files as files

    scenario = short_pendulum(tmp_path)
    calls = {"n": 0}
    write = os.write

    # sensors.csv: the header, then its rows in blocks, each written whole at an output
    # step (every = 5 here): row 0, rows 1-5, then rows 6-10 meet the full disk
    def full_after_three(fd, data):
        if not os.readlink(f"/proc/self/fd/{fd}").endswith("sensors.csv"):
            return write(fd, data)
        calls["n"] += 1
        if calls["n"] > 3:
            written = write(fd, data[: len(data) // 2])  # a short write, then the disk is full
            if written:
                raise OSError(errno.ENOSPC, "No space left on device")
        return write(fd, data)

    monkeypatch.setattr(files.os, "write", full_after_three)
    status = main(["run", str(scenario), "-o", str(tmp_path / "out"), "-q"])
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert status == V.EXIT_OUTPUT
    assert f"cannot write {tmp_path / 'out' / 'sensors.csv'}: No space left on device" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "write-failed"
    text = (tmp_path / "out" / "sensors.csv").read_bytes()
    assert text.endswith(b"\r\n") and 5 < text.count(b"\r\n") < 11  # header + whole rows
    assert len(read_sensors(tmp_path / "out" / "sensors.csv")["t"]) == summary["steps"] + 1


def test_read_only_folder_is_an_output_error(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    try:
        assert main(["run", str(short_pendulum(tmp_path)), "-o", str(out), "-q"]) == V.EXIT_OUTPUT
    finally:
        out.chmod(0o700)
    assert "Permission denied" in capsys.readouterr().err


def test_a_full_tmpfs_is_an_output_error_naming_the_file(tmp_path):
    mount = tmp_path / "small"
    mount.mkdir()
    try:
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], check=True, capture_output=True
        )
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("cannot mount a tmpfs here")
    try:
        scenario = short_pendulum(tmp_path, 0.2)
        done = subprocess.run(
            [sys.executable, "-m", "bezbeam", "run", str(scenario), "-o", str(mount / "out"), "-q"],
            capture_output=True,
            text=True,
            env=os.environ | {"PYTHONPATH": SRC},
            timeout=300,
        )
        assert done.returncode == V.EXIT_OUTPUT, done.stderr
        line = done.stderr.strip().splitlines()[-1]
        assert str(mount / "out") in line and "No space left on device" in line
        assert "Traceback" not in done.stderr
        text = (mount / "out" / "sensors.csv").read_bytes()
        assert text.endswith(b"\r\n")
        read_sensors(mount / "out" / "sensors.csv")
        for name in ("beam", "control"):
            if (mount / "out" / f"{name}.pvd").exists():
                assert all(p.exists() for _, p in read_pvd(mount / "out" / f"{name}.pvd"))
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_file_size_limit_is_an_output_error(tmp_path):
    import resource

    scenario = short_pendulum(tmp_path, 0.2)

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "bezbeam",
            "run",
            str(scenario),
            "-o",
            str(tmp_path / "out"),
            "-q",
            "--no-vtk",
        ],
        capture_output=True,
        text=True,
        env=os.environ | {"PYTHONPATH": SRC},
        preexec_fn=limit,
        timeout=300,
    )
    assert done.returncode == V.EXIT_OUTPUT, done.stderr
    assert "sensors.csv: File too large (the file-size limit, ulimit -f)" in done.stderr
    assert "Traceback" not in done.stderr
    text = (tmp_path / "out" / "sensors.csv").read_bytes()
    assert text.endswith(b"\r\n") and len(text) <= 20_000
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "write-failed"
    assert len(read_sensors(tmp_path / "out" / "sensors.csv")["t"]) == summary["steps"] + 1


def test_a_folder_in_use_is_refused_with_the_lock_holder(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with FolderLock(out):
        child = subprocess.run(
            [
                sys.executable,
                "-c",
                f"from bezbeam.io.files import FolderLock; FolderLock({str(out)!r}).acquire()",
            ],
            capture_output=True,
            text=True,
            env=os.environ | {"PYTHONPATH": SRC},
        )
        assert f"in use by another run (process {os.getpid()})" in child.stderr
    FolderLock(out).acquire()  # free again


def test_an_earlier_runs_outputs_are_cleaned_and_other_files_stay(tmp_path):
    out = tmp_path / "out"
    for name in (
        "frames/frame_0007.png",
        "beam/beam_000990.vtu",
        "animation.mp4",
        "notes.txt",
        "frames/mine.txt",
    ):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text("old")
    result = run(read_scenario(short_pendulum(tmp_path)), out)
    assert result.status == "ok"
    assert not (out / "animation.mp4").exists() and not (out / "frames" / "frame_0007.png").exists()
    assert (out / "notes.txt").exists() and (out / "frames" / "mine.txt").exists()
    check_consistent(out, "ok")
    assert clean_outputs(out)  # and a second cleaning finds the run's own files
    assert not (out / "beam").exists() and (out / "notes.txt").exists()


def test_nothing_is_written_on_an_input_error(tmp_path):
    doc = pendulum(**{"mesh.elements": 10**7})
    with pytest.raises(InputError):
        run(parse_scenario(str(PENDULUM), doc), tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_an_interrupt_while_the_pictures_are_made_is_the_runs_status(tmp_path, monkeypatch):
    import bezbeam.viz.plots as plots

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "plot_sensors", interrupted)
    result = run(read_scenario(short_pendulum(tmp_path)), tmp_path / "out")
    assert result.status == "interrupted" and result.exit_status == V.EXIT_INTERRUPTED
    check_consistent(tmp_path / "out", "interrupted")


def test_an_interrupt_held_during_a_state_is_raised_after_it(tmp_path):
    """A signal inside a critical section (a state being recorded) waits for it to end."""
    from bezbeam.study.interrupts import critical, interrupts

    seen = []
    with interrupts():
        with pytest.raises(KeyboardInterrupt):
            with critical():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
                seen.append("finished")
    assert seen == ["finished"]


# -- interruption and two runs at once (subprocesses) --------------------------------


READY = (
    "from bezbeam.cli import entry; from bezbeam.study.interrupts import install; install();"
    " print('ready', flush=True); entry()"
)
"""The ``bezbeam`` command, saying when its handler is installed (``entry`` installs it
again, as its first act). A signal before that is the interpreter's own: Python's start
and the import of ``bezbeam.cli`` (about 40 ms) print a KeyboardInterrupt traceback."""


_CALLBACK_SIGNAL = """
import os, signal, sys, time, weakref
from bezbeam.study import interrupts
interrupts.install()

class Thing:
    pass

def disposed(ref):  # a weakref callback, called from C: no finaliser's name in the frames
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(10_000):  # the handler runs here, inside the callback
        pass

try:
    with interrupts.interrupts():
        thing = Thing()
        ref = weakref.ref(thing, disposed)
        del thing
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            time.sleep(0.001)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted")
"""


def test_a_signal_inside_a_weakref_callback_is_held_and_raised_after_it():
    """A signal whose handler runs inside a weakref callback (as numba's disposal of a
    type, seen in the set-up trials below): Python would print "Exception ignored" and
    lose the interrupt; it is held and raised once the callback is done."""
    done = subprocess.run(
        [sys.executable, "-c", _CALLBACK_SIGNAL], capture_output=True, text=True, timeout=60, check=False
    )
    assert (done.stdout, done.stderr) == ("interrupted\n", "")


def start_run(scenario: Path, out: Path, *extra: str, ready: bool = False) -> subprocess.Popen:
    process = subprocess.Popen(
        [sys.executable, "-c", READY, "run", str(scenario), "-o", str(out), "-q", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"PYTHONPATH": SRC},
    )
    if ready:
        assert process.stdout is not None and process.stdout.readline().strip() == "ready"
    return process


def interrupt_trials(tmp_path: Path, trials: int, seed: int = 18) -> dict[str, int]:
    """Runs signalled (SIGINT, SIGTERM or SIGKILL) at random moments; every invariant
    checked. Returns how many ended in each way."""
    rng = np.random.default_rng(seed)
    scenario = short_pendulum(tmp_path, 1.0)
    folder, total = times_alone(scenario, tmp_path / "alone")
    outcomes: dict[str, int] = {}
    for trial in range(trials):
        out = tmp_path / f"out{trial}"
        sig = [signal.SIGINT, signal.SIGINT, signal.SIGTERM, signal.SIGKILL][trial % 4]
        process = start_run(scenario, out, ready=True)
        if trial % 2:  # somewhere in parsing, set-up, compiling
            time.sleep(float(rng.uniform(0.0, total)))  # the whole run, as a run left alone takes
        else:  # somewhere in stepping or the pictures
            deadline = time.monotonic() + 120
            while not (out / "sensors.csv").exists() and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(float(rng.uniform(0.0, max(total - folder, 0.05))))
        process.send_signal(sig)
        _, err = process.communicate(timeout=120)
        assert "Traceback" not in err, err
        status = process.returncode
        if sig == signal.SIGKILL:
            kind = "killed" if status == -signal.SIGKILL else "finished"
            if (out / "sensors.csv").exists():
                text = (out / "sensors.csv").read_bytes()
                assert not text or text.endswith(b"\r\n")  # whole rows only
                read_sensors(out / "sensors.csv")
            for name in ("beam", "control"):
                if (out / f"{name}.pvd").exists():
                    assert all(p.exists() for _, p in read_pvd(out / f"{name}.pvd"))
        elif not (out / "summary.json").exists():
            assert status == V.EXIT_INTERRUPTED  # stopped in its set-up: nothing written
            assert not out.exists()
            kind = "before the run"
        else:
            summary = check_consistent(out)
            assert V.STATUS_EXIT[summary["status"]] == status, (summary["status"], status)
            kind = summary["status"]
        outcomes[kind] = outcomes.get(kind, 0) + 1
    return outcomes


def test_interrupt_at_random_moments_keeps_files_consistent(tmp_path):
    outcomes = interrupt_trials(tmp_path, 20)
    assert sum(outcomes.values()) == 20 and outcomes.get("interrupted", 0) >= 3
    print("interruption outcomes:", outcomes)


def test_one_interrupt_keeps_files_consistent(tmp_path):
    interrupt_trials(tmp_path, 1, seed=3)


def times_alone(scenario: Path, out: Path) -> tuple[float, float]:
    """Seconds from the command's handler to its output folder, and to its exit, in one
    run left alone: the windows the signals of the trials below are drawn in."""
    process = start_run(scenario, out, ready=True)
    start, folder = time.perf_counter(), None
    while process.poll() is None and time.perf_counter() - start < HANG_LIMIT:
        if folder is None and out.exists():
            folder = time.perf_counter() - start
        time.sleep(0.005)
    total = time.perf_counter() - start
    process.communicate(timeout=120)
    assert process.returncode == 0
    return (total if folder is None else folder), total


def setup_interrupt_trials(tmp_path: Path, trials: int, seed: int = 1805) -> dict[str, int]:
    """Runs signalled (SIGINT or SIGTERM) a random time after the command's handler is
    installed, up to 1.5 times what a run left alone takes to create its folder (so that
    many land before it on any machine): in parsing, the first imports of scipy, numba
    and meshio, the set-up, the numba cache load, opening the files, the first steps.
    Every trial ends with exit 130 and one line on stderr, no traceback; either nothing
    is written (the folder does not exist) or the folder holds an interrupted run whose
    files agree."""
    rng = np.random.default_rng(seed)
    scenario = short_pendulum(tmp_path, 1.0)
    window = 1.5 * times_alone(scenario, tmp_path / "alone")[0]
    outcomes: dict[str, int] = {}
    for trial in range(trials):
        out = tmp_path / f"setup{trial}"
        process = start_run(scenario, out, ready=True)
        time.sleep(float(rng.uniform(0.0, window)))
        process.send_signal([signal.SIGINT, signal.SIGTERM][trial % 2])
        _, err = process.communicate(timeout=120)
        assert "Traceback" not in err and "Exception" not in err, err
        assert process.returncode == V.EXIT_INTERRUPTED, (process.returncode, err)
        if not out.exists():
            assert err == "bezbeam: interrupted\n", err
            kind = "nothing written"
        else:
            summary = check_consistent(out, "interrupted")
            assert err == "bezbeam: interrupted: interrupted by the user\n", err
            kind = "in the run" if summary["steps"] else "before its first step"
        outcomes[kind] = outcomes.get(kind, 0) + 1
    return outcomes


def test_an_interrupt_during_the_set_up_is_exit_130_and_one_line(tmp_path):
    outcomes = setup_interrupt_trials(tmp_path, 6)
    assert sum(outcomes.values()) == 6


def test_interrupts_aimed_at_the_set_up(tmp_path):
    outcomes = setup_interrupt_trials(tmp_path, 20, seed=7)
    # 40-50 % before the folder here: fewer than 2 of 20 has a chance under 1e-3
    assert sum(outcomes.values()) == 20 and outcomes.get("nothing written", 0) >= 2
    print("set-up interruption outcomes:", outcomes)


def test_two_runs_into_one_folder_at_once(tmp_path):
    scenario = short_pendulum(tmp_path, 5.0)  # still running when the second starts; interrupted below
    out = tmp_path / "out"
    first = start_run(scenario, out)
    lock = out / ".bezbeam.lock"
    deadline = time.monotonic() + 120
    while not (lock.exists() and lock.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.05)
    second = start_run(scenario, out)
    _, err2 = second.communicate(timeout=120)
    first.send_signal(signal.SIGINT)  # no need to wait for the end
    _, err1 = first.communicate(timeout=120)
    assert second.returncode == V.EXIT_OUTPUT
    assert f"{out}: in use by another run (process {first.pid})" in err2
    assert "Traceback" not in err1 + err2
    summary = check_consistent(out)
    assert V.STATUS_EXIT[summary["status"]] == first.returncode


# -- the scenario fuzzer -------------------------------------------------------------

SAMPLES = sorted((ROOT / "samples").glob("*.toml"))
POOL = [
    0,
    -1,
    1,
    3,
    2.5,
    -0.5,
    1e-300,
    1e300,
    5e-324,
    1e-9,
    1e9,
    123456789,
    2**63 - 1,
    True,
    "",
    "end",
    "start",
    "x" * 2000,
    "/dev/zero",
    ".",
    [],
    [0.0, 0.0],
    [1e300, -1e300],
    [[0.0, 0.0]] * 4,
    {},
    {"type": "table", "file": "/dev/zero"},
]


class Hang(Exception):
    pass


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and all(isinstance(v, (dict, list)) for v in node):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    if path:
        yield path


def _set(doc, path, value):
    node = doc
    for p in path[:-1]:
        node = node[p]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value


def _get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


_DELETE = object()


def mutate(doc: dict, rng: np.random.Generator) -> dict:
    """One to three random changes: a value from :data:`POOL`, a scaled number, a key
    deleted, an unknown key, a table repeated."""
    doc = copy.deepcopy(doc)
    for _ in range(int(rng.integers(1, 4))):
        paths = list(_leaves(doc))
        if not paths:
            break
        path = paths[int(rng.integers(len(paths)))]
        old = _get(doc, path)
        choice = rng.random()
        if choice < 0.45:
            _set(doc, path, copy.deepcopy(POOL[int(rng.integers(len(POOL)))]))
        elif choice < 0.65 and isinstance(old, (int, float)) and not isinstance(old, bool):
            _set(
                doc,
                path,
                type(old)(old * 10.0 ** float(rng.integers(-12, 13)))
                if isinstance(old, float)
                else old * int(rng.integers(-3, 1000)),
            )
        elif choice < 0.8:
            _set(doc, path, _DELETE)
        elif choice < 0.9 and isinstance(old, dict):
            old["unknown_key"] = 1
        elif isinstance(old, list) and old:
            old.extend(copy.deepcopy(old[: int(rng.integers(1, 50))]))
        else:
            _set(doc, path, [old])
    return doc


def shortened(scenario):
    """A scenario cut to a few steps: three time steps, two load steps."""
    if scenario.analysis == "dynamic":
        return scenario.with_overrides(t_end=min(scenario.t_end, 3 * scenario.dt))
    if scenario.analysis == "static":
        return scenario.with_overrides(steps=min(scenario.steps, 2))
    return scenario


def fuzz(cases: int, seed: int, tmp_path: Path) -> dict[str, int]:
    """Seeded mutations of every sample, each parsed, set up (problem and engine built)
    and, if valid and of at most 1,000 elements, solved for a few steps, in-process
    under a time bound of 30 s; returns the outcome counts."""
    from bezbeam.study.simulate import prepare, simulate

    rng = np.random.default_rng(seed)
    documents = [(path, tomllib.loads(path.read_text())) for path in SAMPLES]
    counts = {"refused": 0, "ok": 0, "traceback": 0, "hang": 0}
    failures = []

    def alarm(signum, frame):
        raise Hang

    previous = signal.signal(signal.SIGALRM, alarm)
    cwd = os.getcwd()
    os.chdir(tmp_path)  # anything written would land here
    try:
        for case in range(cases):
            path, base = documents[case % len(documents)]
            doc = mutate(base, rng)
            signal.setitimer(signal.ITIMER_REAL, 30.0)
            try:
                scenario = parse_scenario(str(path), doc)
                setup = prepare(scenario)
                counts["ok"] += 1
                # and a few steps of it (up to 1,000 elements, whose steps are quick): a
                # solver failure is a status, never a traceback
                if setup.problem.mesh.n_elements <= 1000:
                    status = simulate(shortened(scenario)).status
                    counts[f"solved: {status}"] = counts.get(f"solved: {status}", 0) + 1
            except InputError as exc:
                counts["refused"] += 1
                assert "\n" not in str(exc)
            except Hang:
                counts["hang"] += 1
                failures.append((case, path.name, "hang", doc))
            except Exception as exc:  # a traceback for the user
                counts["traceback"] += 1
                failures.append((case, path.name, repr(exc)[:300], doc))
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
    finally:
        signal.signal(signal.SIGALRM, previous)
        os.chdir(cwd)
    assert not list(tmp_path.iterdir()), "something was written"
    assert not failures, failures[:3]
    return counts


def test_scenario_fuzz_fast(tmp_path):
    counts = fuzz(300, 2026, tmp_path)
    print("scenario fuzz (300):", counts)
    assert counts["refused"] and counts["ok"]


def test_scenario_fuzz(tmp_path):
    counts = fuzz(3000, 18, tmp_path)
    print("scenario fuzz (3000):", counts)
    assert counts["refused"] and counts["ok"]


def test_toml_text_fuzz(tmp_path):
    """Byte mutations of every sample's text: read and parsed, one line or a scenario."""
    rng = np.random.default_rng(7)
    counts = {"refused": 0, "ok": 0}
    for case in range(300):
        source = SAMPLES[case % len(SAMPLES)]
        data = bytearray(source.read_bytes())
        for _ in range(int(rng.integers(1, 6))):
            i = int(rng.integers(len(data)))
            op = rng.random()
            if op < 0.4:
                data[i] = int(rng.integers(256))
            elif op < 0.7:
                data[i:i] = bytes(rng.choice(list(b'[]{}"=\n#,.0e-'), int(rng.integers(1, 40))))
            else:
                del data[i : i + int(rng.integers(1, 20))]
        path = tmp_path / source.name
        path.write_bytes(bytes(data))
        try:
            read_document(path)
            counts["ok"] += 1
        except InputError as exc:
            assert "\n" not in str(exc)
            counts["refused"] += 1
    print("TOML text fuzz (300):", counts)
    assert counts["refused"] and counts["ok"]


def test_the_pendulum_failure_says_which_element_bends_beyond_the_fitted_range():
    """The pendulum sample at 16 elements stops at t = 1.62 s: the tip element bends by
    more than 0.8 rad (the arc-strain series' range); the message says so."""
    from bezbeam.study.simulate import simulate

    solution = simulate(read_scenario(PENDULUM).with_overrides(t_end=1.7))
    assert solution.status == "failed"
    assert "Newton failed at t = 1.62" in solution.message
    assert "element 15 of 16 bends by" in solution.message
    assert "beyond the 0.8 rad the arc-strain correction is fitted for" in solution.message
    # the cause: the tip element's director, linear between its ends, all but vanishes
    assert "shrinks to 0.031 of their length mid-element" in solution.message


@pytest.mark.parametrize("bend", [0.0, 0.7, 2.0, 2.9])
def test_the_director_shrinks_as_the_cosine_of_half_the_bend(bend):
    """Two end directors of unit length bent apart by ``bend``: the director, linear
    between them, is ``cos(bend / 2)`` long mid-element (analytic)."""
    from bezbeam.study.simulate import prepare

    problem = prepare(read_scenario(PENDULUM).with_overrides(element="ancf", elements=4)).problem
    q = problem.q0.copy()
    director = problem.mesh.node_dofs(4, ("director",))
    q[director] = [-np.sin(bend), np.cos(bend)]  # the tip's director, turned by bend
    shrink = problem.mesh.director_shrink(q)
    np.testing.assert_allclose(shrink, [1.0, 1.0, 1.0, np.cos(bend / 2)], atol=1e-14)


def test_a_bend_near_the_elements_limit_is_warned_once_with_where_and_when(tmp_path, monkeypatch, capsys):
    """The pendulum's run to 1.7 s at 16 elements bends its tip element near pi by
    1.62 s (benchmarks/pendulum_long.py): the run warns once, at the first output step
    past the limit, in summary.json and on stderr, before the failure's line."""
    import bezbeam.solver.mesh as mesh

    code = main(
        ["run", str(PENDULUM), "--t-end", "1.7", "-q", "--no-vtk", "--no-plot", "-o", str(tmp_path / "a")]
    )
    err = capsys.readouterr().err.splitlines()
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert code == V.STATUS_EXIT["failed"] and len(summary["warnings"]) == 1
    assert summary["warnings"][0].startswith(
        "from t = 1.62 s element 15 of 16 is bent near its kinematic limit"
    )
    assert err[0] == "bezbeam: warning: " + summary["warnings"][0] and err[1].startswith("bezbeam: failed:")
    # a limit no bent state passes: a 0.05 s run warns at its first output step (10 ms)
    monkeypatch.setattr(mesh, "DIRECTOR_SHRINK_LIMIT", 1.0 - 1e-15)
    main(["run", str(PENDULUM), "--t-end", "0.05", "-q", "--no-vtk", "--no-plot", "-o", str(tmp_path / "b")])
    warnings = json.loads((tmp_path / "b" / "summary.json").read_text())["warnings"]
    assert len(warnings) == 1 and warnings[0].startswith("from t = 0.01 s element ")


def test_strain_diagnosis_of_the_reference_is_no_bending():
    from bezbeam.solver.dynamics.integrator import strain_diagnosis
    from bezbeam.study.simulate import prepare

    problem = prepare(read_scenario(PENDULUM)).problem
    text = strain_diagnosis(problem, problem.q0)
    assert "bends by 0 rad" in text and "fitted" not in text


@pytest.mark.parametrize("suffix", [".geo", ".dxf", ".svg"])
def test_a_sparse_gigabyte_cad_file_is_refused_before_it_is_read(tmp_path, suffix):
    from bezbeam.io.cad import read_drawing

    path = tmp_path / f"huge{suffix}"
    with open(path, "wb") as f:
        f.truncate(2**30)  # sparse: no disk used, nothing to read
    with pytest.raises(InputError, match=f"1,073,741,824 bytes, more than the limit of {V.MAX_CAD_BYTES:,}"):
        read_drawing(path)


def test_a_signal_inside_a_compilers_callback_is_held_to_the_next_whole_step(monkeypatch):
    # CI caught it: a SIGINT while numba compiled landed in llvmlite's ctypes callback,
    # where a KeyboardInterrupt cannot propagate (Python printed it as "Exception
    # ignored ... Traceback"). Such a signal stays pending, raised at a section's end.
    import types

    from bezbeam.study import interrupts as it

    def callback():  # a frame whose code is llvmlite's
        return sys._getframe()

    code = callback.__code__.replace(co_filename="/x/site-packages/llvmlite/binding/executionengine.py")
    frame = types.FunctionType(code, globals())()
    with it.interrupts():
        monkeypatch.setattr(it, "_watcher", [])  # not sent again: held to the section's end
        it._handler(signal.SIGINT, frame)  # no raise
        assert it.pending()
        with pytest.raises(KeyboardInterrupt), it.critical():
            pass
    assert not it.pending()


# -- long work announced (issue 18: "estimated and announced before long work") -------


def big(**overrides):
    return read_scenario(PENDULUM).with_overrides(**overrides)


def test_long_work_is_announced_with_its_estimate():
    from bezbeam.study.estimate import announcement, estimate

    line = announcement(big(elements=8000, t_end=10.0))
    assert line is not None and "\n" not in line
    assert line.startswith("bezbeam: 8,000 elements, 10,000 time steps: about ")
    assert re.search(r"about \d+(\.\d)? (s|min|h) of set-up and \d+(\.\d)? (s|min|h|days) of solving$", line)
    # linear in the elements and the steps (the cost model)
    e1, e2 = estimate(big(elements=2000, t_end=1.0)), estimate(big(elements=4000, t_end=2.0))
    assert 1.9 * e1.setup_s < e2.setup_s < 2 * e1.setup_s and 3.6 * e1.solve_s < e2.solve_s < 4 * e1.solve_s
    numpy = estimate(big(elements=2000, engine="numpy"))
    assert numpy.solve_s > 2 * e1.solve_s  # slower a step (3.4x with the files both write)
    static = announcement(big(elements=5000, analysis="static", steps=200))
    assert static is not None and "5,000 elements, 200 load steps" in static
    modes = announcement(big(elements=10000, analysis="modes", count=500))
    assert modes is not None and "500 modes" in modes


@pytest.mark.parametrize("sample", SAMPLES, ids=[s.name for s in SAMPLES])
def test_no_sample_is_announced(sample):
    from bezbeam.study.estimate import announcement

    assert announcement(read_scenario(sample)) is None


def test_the_sample_sweep_is_not_announced_and_a_big_one_is():
    from bezbeam.study.estimate import sweep_announcement
    from bezbeam.study.sweep.spec import read_sweep

    sweep = read_sweep(ROOT / "samples" / "sweeps" / "pendulum_dt.toml")
    assert sweep_announcement([c.scenario for c in sweep.cases], 2) is None
    line = sweep_announcement([big(elements=4000, t_end=5.0)] * 50, 2)
    assert line is not None and line.startswith("bezbeam: 50 cases on 2 workers: about ")
    assert "(the largest: 4,000 elements, 5,000 time steps" in line


def test_the_announcement_comes_before_the_set_up_and_quiet_suppresses_it(tmp_path, monkeypatch, capsys):
    import bezbeam.study.run as study_run

    def stop(scenario):  # the set-up: interrupted at once (nothing written)
        print("set-up starts", file=sys.stderr)
        raise KeyboardInterrupt

    monkeypatch.setattr(study_run, "prepare", stop)
    scenario = big(elements=8000, t_end=10.0)
    with pytest.raises(KeyboardInterrupt):
        run(scenario, tmp_path / "out", quiet=False)
    err = capsys.readouterr().err.splitlines()
    assert (
        err[0].startswith("bezbeam: 8,000 elements, 10,000 time steps: about ") and err[1] == "set-up starts"
    )
    with pytest.raises(KeyboardInterrupt):
        run(scenario, tmp_path / "out", quiet=True)
    assert capsys.readouterr().err == "set-up starts\n"
    assert not (tmp_path / "out").exists()


def test_the_command_announces_a_long_run_and_quiet_does_not(tmp_path):
    doc = (
        PENDULUM.read_text()
        .replace("elements = 16", "elements = 8000")
        .replace("t_end = 1.0", "t_end = 10.0")
    )
    scenario = tmp_path / "big.toml"
    scenario.write_text(doc)
    for quiet in (False, True):
        process = subprocess.Popen(
            [
                sys.executable,
                "-c",
                READY,
                "run",
                str(scenario),
                "-o",
                str(tmp_path / "out"),
                *(["-q"] * quiet),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=os.environ | {"PYTHONPATH": SRC},
        )
        assert process.stdout is not None and process.stdout.readline().strip() == "ready"
        if not quiet:
            assert process.stderr is not None
            line = process.stderr.readline()  # printed before the set-up starts
            assert line.startswith("bezbeam: 8,000 elements, 10,000 time steps: about "), line
        else:
            time.sleep(1.0)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=120)
        assert process.returncode == V.EXIT_INTERRUPTED
        assert err == "bezbeam: interrupted\n" and not (tmp_path / "out").exists()


def test_a_long_cad_import_is_announced_before_it_starts_and_quiet_does_not(tmp_path, monkeypatch, capsys):
    """``bezbeam import`` prints the estimate of :func:`~bezbeam.study.estimate.import_seconds`
    (the cost model in the file's size) before the import starts when it reaches
    ANNOUNCE_S: here the threshold is forced under the small sample's estimate (no timing)."""
    import bezbeam.study.cad_import as cad_import
    from bezbeam.study.estimate import import_announcement, import_seconds

    sample = ROOT / "samples" / "cad" / "hook.dxf"
    a, b = V.COST_IMPORT_S["dxf"]
    mb = sample.stat().st_size / 2**20
    assert import_seconds(sample) == pytest.approx(a + b * mb, rel=1e-12)
    assert import_announcement(sample) is None  # under 30 s: not announced
    for path in (tmp_path / "missing.dxf", tmp_path / "drawing.xyz", tmp_path):
        assert import_seconds(path) is None  # the import says what is wrong
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "fifo.dxf")
        assert import_seconds(tmp_path / "fifo.dxf") is None  # never opened
    monkeypatch.setattr(V, "ANNOUNCE_S", 0.5 * import_seconds(sample))
    real = cad_import.import_cad

    def import_cad(*args, **kwargs):
        print("import starts", file=sys.stderr)
        return real(*args, **kwargs)

    monkeypatch.setattr(cad_import, "import_cad", import_cad)
    for quiet in (False, True):
        out = tmp_path / f"hook_{quiet}.toml"
        assert main(["import", str(sample), "-o", str(out), *(["-q"] * quiet)]) == 0
        err = capsys.readouterr().err.splitlines()
        if quiet:
            assert err[0] == "import starts" and not any("of import" in line for line in err)
        else:
            assert re.fullmatch(rf"bezbeam: hook\.dxf, {mb:.2g} MB: about \d+(\.\d+)? s of import", err[0]), (
                err
            )
            assert err[1] == "import starts"
        assert out.exists()


def test_a_drawing_of_curves_all_under_ten_tolerances_is_refused_in_one_line(tmp_path, capsys):
    """Two short paths far apart: the default tolerance (1e-5 of the drawing's size) makes
    both slivers, which the import drops; that was a ValueError traceback (found with
    benchmarks/cost_model.py's drawings of 9,000 lines), now one line naming the
    tolerance; a smaller --tolerance imports both."""
    path = tmp_path / "far.svg"
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg" width="1000mm" height="100mm" viewBox="0 0 1000 100">\n'
        '<path d="M 0 0 L 0.001 0"/>\n<path d="M 999 0 L 999.001 0"/>\n</svg>\n'
    )
    out = tmp_path / "far.toml"
    assert main(["import", str(path), "-q", "-o", str(out)]) == V.EXIT_INPUT
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and not out.exists()
    assert f"{path}: tolerance: every curve is at most 0.0999 file units long" in err
    assert main(["import", str(path), "-q", "--tolerance", "1e-5", "-o", str(out)]) == 0 and out.exists()


def _raised_within(seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:  # the watcher sends the held signal again here
        time.sleep(0.005)
    pytest.fail(f"the held signal was not raised within {seconds} s")


def test_a_signal_inside_an_import_waits_for_it_and_is_raised_after_it(tmp_path, monkeypatch):
    # A KeyboardInterrupt inside an import leaves the module half-initialised (CI: an
    # ImportError from matplotlib, a crash at exit); it waits for the import to end.
    from bezbeam.study import interrupts as it

    (tmp_path / "slow_module_18.py").write_text(
        "import os, signal, time\nos.kill(os.getpid(), signal.SIGINT)\ntime.sleep(0.2)\nDONE = True\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    with it.interrupts(), pytest.raises(KeyboardInterrupt):
        import slow_module_18  # noqa: F401

        _raised_within(5.0)
    assert sys.modules["slow_module_18"].DONE and not it.pending()


def test_a_signal_inside_a_finaliser_is_not_lost_nor_printed(capsys):
    # Raised inside __del__, Python prints "Exception ignored ... Traceback" and drops it.
    from bezbeam.study import interrupts as it

    seen = []

    class Finalised:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            seen.append("finalised")

    with it.interrupts(), pytest.raises(KeyboardInterrupt):
        obj = Finalised()
        del obj
        _raised_within(5.0)
    assert seen == ["finalised"] and "Exception ignored" not in capsys.readouterr().err
