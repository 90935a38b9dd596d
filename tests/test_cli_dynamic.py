"""`bezbeam run` for dynamic analyses: results, solver failure (exit 3), interrupt (exit 130)."""

import json
from pathlib import Path

import numpy as np
import pytest

import bezbeam.study.run as runner
from bezbeam.cli import main
from bezbeam.io.results import read_sensors
from bezbeam.io.scenario import read_scenario
from bezbeam.solver.dynamics import generalized_alpha
from bezbeam.study.build import build_problem

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"
ENERGY_COLUMNS = ["kinetic", "gravitational", "strain", "total"]

# The Berzeri-Shabana pendulum with a point force at the tip that jumps from 0 to
# 1e12 N between t = 0.05 and 0.0505 s: no step across the jump can converge.
FAILING = """
title = "pendulum hit by an absurd force"
[geometry]
line = { start = [0.0, 0.0], end = [1.2, 0.0] }
[section]
height = 0.009
width = 0.2
[material]
E = 0.7e6
nu = 0.3
rho = 5540.0
[mesh]
elements = 4
[[support]]
at = "start"
type = "pin"
[[load]]
type = "gravity"
g = [0.0, -9.81]
[[load]]
type = "point"
at = "end"
force = [0.0, -1.0]
time = { type = "table", file = "f.csv" }
[analysis]
type = "dynamic"
t_end = 0.2
dt = 1e-3
rho_inf = 0.8
[output]
sensors = ["end"]
"""


def summary_of(out):
    return json.loads((out / "summary.json").read_text())


def test_dynamic_run_of_the_pendulum_sample(tmp_path):
    out = tmp_path / "out"
    code = main(["run", str(PENDULUM), "--t-end", "0.05", "--elements", "4", "-q", "-o", str(out)])
    assert code == 0
    data = read_sensors(out / "sensors.csv")
    assert list(data) == ["t", "end_x", "end_y", "end_ux", "end_uy"] + ENERGY_COLUMNS
    assert len(data["t"]) == 51
    np.testing.assert_allclose(data["t"], np.arange(51) * 1e-3, rtol=0, atol=1e-12)
    assert data["t"][-1] == pytest.approx(0.05)
    # Displacements relative to the reference tip (1.2, 0); the tip falls.
    np.testing.assert_allclose(data["end_x"] - data["end_ux"], 1.2, atol=1e-12)
    np.testing.assert_allclose(data["end_y"] - data["end_uy"], 0.0, atol=1e-12)
    assert data["end_uy"][0] == 0.0 and np.all(np.diff(data["end_uy"]) < 0)
    # Energies: zero at the release, gravity turned into motion, nearly conserved.
    for name in ENERGY_COLUMNS:
        assert data[name][0] == pytest.approx(0.0, abs=1e-12)
    assert data["kinetic"][-1] > 0 and data["gravitational"][-1] < 0
    assert np.abs(data["total"]).max() < 1e-2 * data["kinetic"].max()
    summary = summary_of(out)
    assert summary["status"] == "ok" and summary["message"] == ""
    assert summary["steps"] == 50
    assert summary["elements"] == 4
    assert summary["newton_iterations"] >= 50
    assert set(ENERGY_COLUMNS) <= set(summary["energies"])
    # The CLI writes what the engine computes with the scenario's settings.
    pr = build_problem(read_scenario(PENDULUM).with_overrides(elements=4))
    *_, st = generalized_alpha(pr, 0.05, 1e-3, 0.8)
    tip = pr.positions(st.q, pr.sensors)[0]
    assert data["end_x"][-1] == pytest.approx(tip[0], abs=1e-12)
    assert data["end_y"][-1] == pytest.approx(tip[1], abs=1e-12)


def test_solver_failure_keeps_converged_steps(tmp_path, capsys):
    (tmp_path / "f.csv").write_text("t,f\n0.0,0.0\n0.05,0.0\n0.0505,1e12\n")
    scenario = tmp_path / "fail.toml"
    scenario.write_text(FAILING)
    out = tmp_path / "out"
    code = main(["run", str(scenario), "-q", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 3, err
    assert "failed" in err and "Traceback" not in err
    summary = summary_of(out)
    assert summary["status"] == "failed"
    assert "Newton failed" in summary["message"]
    data = read_sensors(out / "sensors.csv")
    t = data["t"]
    print(
        f"\nCLI failure: exit {code}, {len(t)} rows kept, last t = {t[-1]:.4f} s, message: {summary['message']}"
    )
    # Every converged step is there: t = 0, dt, ..., up to the jump, nothing after it.
    assert t[0] == 0.0 and len(t) > 1
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(t, np.arange(len(t)) * 1e-3, rtol=0, atol=1e-12)
    assert 0.04 < t[-1] < 0.0505
    assert summary["steps"] == len(t) - 1
    assert np.all(np.isfinite(data["end_x"])) and np.all(np.isfinite(data["end_y"]))


def test_injected_newton_failure_mid_run(tmp_path, monkeypatch, capsys):
    """Every Newton solve from t >= 0.02 s fails: halving gives up, the run exits 3."""
    from bezbeam.solver.dynamics.compiled.stepper import CompiledEngine
    from bezbeam.solver.dynamics.numpy_step import NumpyEngine

    for cls in (NumpyEngine, CompiledEngine):  # whichever engine runs

        def step(self, state, *args, _original=cls.step):  # state: StepState (u, v, a, qdd, t)
            return None if state.t >= 0.02 - 1e-12 else _original(self, state, *args)

        monkeypatch.setattr(cls, "step", step)

    def run(self, state, hs, ts, *args, _original=CompiledEngine.run):  # the steps before t = 0.02
        starts = [state.t, *ts[:-1]]
        keep = sum(1 for t in starts if t < 0.02 - 1e-12)
        return _original(self, state, hs[:keep], ts[:keep], *args)

    monkeypatch.setattr(CompiledEngine, "run", run)
    out = tmp_path / "out"
    code = main(["run", str(PENDULUM), "--t-end", "0.05", "--elements", "4", "-q", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 3, err
    assert "failed" in err
    summary = summary_of(out)
    assert summary["status"] == "failed" and "Newton failed at t = 0.02" in summary["message"]
    data = read_sensors(out / "sensors.csv")
    # The converged steps t = 0 ... 0.02 are all kept, with their energies.
    np.testing.assert_allclose(data["t"], np.arange(21) * 1e-3, rtol=0, atol=1e-12)
    assert summary["steps"] == 20
    assert np.all(np.isfinite(data["total"])) and data["kinetic"][-1] > 0


def test_interrupt_keeps_rows_and_exits_130(tmp_path, monkeypatch, capsys):
    """The rows go to sensors.csv in blocks, written whole at each output step (every =
    10): an interrupt while the third block (rows 11-20) is written keeps rows 0-10, and
    the summary counts their steps."""
    original = runner.SensorLog.flush
    calls = {"n": 0}

    def flush(self, *args, **kwargs):
        if self._pending:
            calls["n"] += 1
            if calls["n"] == 3:
                raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(runner.SensorLog, "flush", flush)
    out = tmp_path / "out"
    code = main(["run", str(PENDULUM), "--t-end", "0.05", "--elements", "4", "-q", "-o", str(out)])
    assert code == 130
    assert "interrupted" in capsys.readouterr().err
    summary = summary_of(out)
    assert summary["status"] == "interrupted"
    data = read_sensors(out / "sensors.csv")
    assert len(data["t"]) == 11  # rows 0..10 written, the block of 11..20 interrupted
    np.testing.assert_allclose(data["t"], np.arange(11) * 1e-3, rtol=0, atol=1e-12)
    assert summary["steps"] == 10


def test_engine_is_reported_and_checked(tmp_path, capsys):
    """`auto` runs the compiled engine and says so; `--engine numpy` gives the same rows;
    a model the compiled engine does not cover is an input error when it is demanded."""
    a, b = tmp_path / "a", tmp_path / "b"
    common = ["--t-end", "0.02", "--elements", "4", "-q", "--no-vtk"]
    assert main(["run", str(PENDULUM), *common, "-o", str(a)]) == 0
    assert main(["run", str(PENDULUM), *common, "--engine", "numpy", "-o", str(b)]) == 0
    assert summary_of(a)["engine"] == "compiled" and summary_of(b)["engine"] == "numpy"
    rows_a, rows_b = read_sensors(a / "sensors.csv"), read_sensors(b / "sensors.csv")
    np.testing.assert_allclose(rows_a["end_y"], rows_b["end_y"], rtol=0, atol=1e-12)
    text = PENDULUM.read_text().replace('elastic = "structural"', 'elastic = "continuum"')
    text = text.replace("rho_inf = 0.8", 'rho_inf = 0.8\nengine = "compiled"')
    scenario = tmp_path / "continuum.toml"
    scenario.write_text(text)
    capsys.readouterr()
    assert main(["run", str(scenario), "-q", "-o", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "analysis.engine" in err and "continuum" in err, err
    assert not (tmp_path / "c").exists()
    auto = tmp_path / "auto.toml"
    auto.write_text(text.replace('engine = "compiled"', 'engine = "auto"'))
    assert main(["run", str(auto), "--t-end", "0.005", "-q", "--no-vtk", "-o", str(tmp_path / "d")]) == 0
    summary = summary_of(tmp_path / "d")
    assert summary["engine"] == "numpy" and "continuum" in summary["engine_note"]
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('engine = "compiled"', 'engine = "fortran"'))
    assert main(["run", str(bad), "-q", "-o", str(tmp_path / "e")]) == 2
    assert "analysis.engine" in capsys.readouterr().err


def test_no_plot_writes_the_same_files_but_the_picture(tmp_path, capsys):
    """`--no-plot` (and `output.plot = false`) leaves out sensors.png and nothing else: the
    same files, the same rows; a non-boolean plot key is an input error naming it."""
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    common = ["--t-end", "0.02", "--elements", "4", "-q", "--no-vtk"]
    assert main(["run", str(PENDULUM), *common, "-o", str(a)]) == 0
    assert main(["run", str(PENDULUM), *common, "--no-plot", "-o", str(b)]) == 0
    scenario = tmp_path / "quiet.toml"
    scenario.write_text(PENDULUM.read_text().replace("[output]", "[output]\nplot = false"))
    assert main(["run", str(scenario), *common, "-o", str(c)]) == 0
    assert (a / "sensors.png").stat().st_size > 0
    names = {p.name for p in a.iterdir()} - {"sensors.png"}
    for folder in (b, c):
        assert {p.name for p in folder.iterdir()} == names
        assert (folder / "sensors.csv").read_text() == (a / "sensors.csv").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(PENDULUM.read_text().replace("[output]", '[output]\nplot = "no"'))
    capsys.readouterr()
    assert main(["run", str(bad), "-q", "-o", str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "output.plot" in err, err
