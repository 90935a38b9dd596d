"""Every shipped sample runs to status ok (dynamic ones shortened)."""

import json
from pathlib import Path

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.dofs import read_dofs

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
SCENARIOS = sorted(p.name for p in SAMPLES.glob("*.toml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_sample_scenario_runs(tmp_path, name):
    out = tmp_path / "out"
    # Dynamic samples: the first 50 steps (the full runs are `make demo`).
    assert main(["run", str(SAMPLES / name), "-o", str(out), "-q", "--t-end", "0.05"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert (out / ("modes.csv" if summary["analysis"] == "modes" else "sensors.png")).exists()


def test_sample_dof_files_round_trip(tmp_path):
    for path in sorted(SAMPLES.glob("*.json")):
        out = tmp_path / f"{path.stem}_ancf.json"
        assert main(["convert", str(path), str(out), "--to", "ancf"]) == 0
        back = tmp_path / f"{path.stem}_back.json"
        assert main(["convert", str(out), str(back), "--to", "bezier"]) == 0
        a, b = read_dofs(path).dofs, read_dofs(back).dofs
        assert np.abs(a - b).max() <= 1e-13 * np.abs(a).max()
