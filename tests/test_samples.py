"""Every shipped sample runs to status ok (dynamic ones shortened)."""

import json
from pathlib import Path

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.dofs import read_dofs
from bezbeam.io.scenario import read_scenario

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
SCENARIOS = sorted(p.name for p in SAMPLES.glob("*.toml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_sample_scenario_runs(tmp_path, name):
    out = tmp_path / "out"
    # Dynamic samples: the first 50 steps (the full runs are `make demo`).
    short = ["--t-end", "0.05"] if read_scenario(SAMPLES / name).analysis == "dynamic" else []
    assert main(["run", str(SAMPLES / name), "-o", str(out), "-q", *short]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and "warnings" not in summary
    expected = {"modes": "modes.csv", "buckling": "buckling.csv"}.get(summary["analysis"], "sensors.png")
    assert (out / expected).exists()
    if summary["analysis"] == "static":
        assert (out / "load_path.png").exists()


def test_sample_dof_files_round_trip(tmp_path):
    for path in sorted(SAMPLES.glob("*.json")):
        out = tmp_path / f"{path.stem}_ancf.json"
        assert main(["convert", str(path), str(out), "--to", "ancf"]) == 0
        back = tmp_path / f"{path.stem}_back.json"
        assert main(["convert", str(out), str(back), "--to", "bezier"]) == 0
        a, b = read_dofs(path).dofs, read_dofs(back).dofs
        assert np.abs(a - b).max() <= 1e-13 * np.abs(a).max()


def test_sample_sweep_runs_shortened(tmp_path):
    # The sample sweep (samples/sweeps/pendulum_dt.toml) with its span cut to 5 ms and
    # its two finest steps dropped: every case valid and ok, through an embedded cluster.
    text = (SAMPLES / "sweeps" / "pendulum_dt.toml").read_text()
    text = text.replace('base = "../pendulum.toml"', f"base = {str(SAMPLES / 'pendulum.toml')!r}")
    text = text.replace('"analysis.t_end" = 0.5', '"analysis.t_end" = 0.005').replace(", 5e-4, 1.25e-4]", "]")
    text = text.replace("time = 0.5", "time = 0.005")
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(text)
    assert main(["sweep", str(sweep), "-o", str(tmp_path / "out"), "--workers", "1", "-q"]) == 0
    import csv

    with open(tmp_path / "out" / "sweep.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 3 and all(r["status"] == "ok" for r in rows)
