"""`bezbeam run` for static and modes analyses, and its handling of bad input."""

import json

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.results import read_sensors
from command_process import ROOT, command_process

SAMPLE = ROOT / "samples" / "pendulum.toml"

CANTILEVER = """
title = "cantilever"
[geometry]
line = {{ start = [0.0, 0.0], end = [1.0, 0.0] }}
[section]
height = 0.01
width = 0.01
[material]
E = 2.1e11
nu = 0.3
rho = 7800.0
[mesh]
element = "{element}"
elements = {elements}
[[support]]
at = "start"
type = "clamp"
[[load]]
type = "point"
at = "end"
force = [0.0, {force}]
[analysis]
type = "{analysis}"
steps = 4
count = 3
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def scenario(tmp_path, element="bezier", elements=8, force=-100.0, analysis="static", name="s.toml"):
    return write(
        tmp_path, CANTILEVER.format(element=element, elements=elements, force=force, analysis=analysis), name
    )


def test_static_run_writes_results(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(scenario(tmp_path)), "-o", str(out), "-q"]) == 0
    data = read_sensors(out / "sensors.csv")
    assert list(data) == ["t", "end_x", "end_y", "end_ux", "end_uy"]
    assert data["t"][0] == 0.0 and data["t"][-1] == 1.0
    assert np.all(np.diff(data["t"]) > 0)
    assert data["end_uy"][0] == 0.0 and data["end_uy"][-1] < 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["element"] == "bezier"
    assert summary["steps"] == 4 and summary["newton_iterations"] >= 4


def test_bezier_and_ancf_runs_agree(tmp_path):
    tips = {}
    for element in ("bezier", "ancf"):
        out = tmp_path / element
        assert main(["run", str(scenario(tmp_path, element=element)), "-o", str(out), "-q"]) == 0
        d = read_sensors(out / "sensors.csv")
        tips[element] = np.array([d["end_x"][-1], d["end_y"][-1]])
    assert np.abs(tips["bezier"] - tips["ancf"]).max() < 1e-9


def test_overrides_and_modes(tmp_path):
    out = tmp_path / "m"
    assert (
        main(
            [
                "run",
                str(scenario(tmp_path, analysis="modes")),
                "-o",
                str(out),
                "--elements",
                "16",
                "--element",
                "ancf",
                "-q",
            ]
        )
        == 0
    )
    lines = (out / "modes.csv").read_text().splitlines()
    assert lines[0] == "mode,frequency_hz" and len(lines) == 4
    f1 = float(lines[1].split(",")[1])
    EI, rhoA = 2.1e11 * 0.01**4 / 12, 7800 * 1e-4
    exact = 1.8751041**2 * np.sqrt(EI / rhoA) / (2 * np.pi)
    assert f1 == pytest.approx(exact, rel=2e-3)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["elements"] == 16 and summary["element"] == "ancf"


BAD = {
    "unknown-key": ("[material]\nE = 2.1e11\nrho = 7800.0\nnuu = 0.3\n", "material.nuu", "did you mean 'nu'"),
    "unknown-table": ("[materail]\nE = 1.0\n", "materail", "did you mean 'material'"),
    "missing-key": ("[material]\nE = 2.1e11\n", "material", "missing key 'rho'"),
    "wrong-type": ('[material]\nE = "steel"\nrho = 7800.0\n', "material.E", "must be a number"),
    "negative-E": ("[material]\nE = -1.0\nrho = 7800.0\n", "material.E", "must be positive"),
    "zero-E": ("[material]\nE = 0.0\nrho = 7800.0\n", "material.E", "must be positive"),
    "nu-too-big": ("[material]\nE = 1.0\nnu = 0.5\nrho = 1.0\n", "material.nu", "must lie in"),
    "nu-too-small": ("[material]\nE = 1.0\nnu = -1.0\nrho = 1.0\n", "material.nu", "must lie in"),
    "boolean-number": ("[material]\nE = true\nrho = 1.0\n", "material.E", "must be a number"),
}

BASE_GEOMETRY = """
[geometry]
line = { start = [0.0, 0.0], end = [1.0, 0.0] }
[section]
height = 0.01
width = 0.01
[[support]]
at = "start"
type = "clamp"
[analysis]
type = "static"
"""


def check_bad(tmp_path, capsys, path, *fragments, status=2):
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out)]) == status
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"bezbeam: error: {path}: ")
    for f in fragments:
        assert f in err[0]
    assert "Traceback" not in err[0]
    assert not out.exists()


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_material(tmp_path, capsys, case):
    material, where, what = BAD[case]
    check_bad(tmp_path, capsys, write(tmp_path, BASE_GEOMETRY + material), where, what)


@pytest.mark.parametrize(
    "text, fragments",
    [
        pytest.param("[geometry\n", ("TOML syntax",), id="toml-syntax"),
        pytest.param(
            BASE_GEOMETRY.replace("height = 0.01", "height = 0.0") + "[material]\nE=1.0\nrho=1.0\n",
            ("section.height", "positive"),
            id="zero-section",
        ),
        pytest.param(
            BASE_GEOMETRY.replace('type = "clamp"', 'type = "clmp"') + "[material]\nE=1.0\nrho=1.0\n",
            ("support[0].type", "did you mean 'clamp'"),
            id="bad-support",
        ),
        pytest.param(
            BASE_GEOMETRY.replace("[0.0, 0.0], end", "[0.0], end") + "[material]\nE=1.0\nrho=1.0\n",
            ("geometry.line.start", "pair"),
            id="bad-point",
        ),
        pytest.param(
            BASE_GEOMETRY.replace(
                "line = { start = [0.0, 0.0], end = [1.0, 0.0] }", "bezier = [[0, 0], [1, 0], [2, 0]]"
            )
            + "[material]\nE=1.0\nrho=1.0\n",
            ("geometry.bezier", "3n+1"),
            id="bezier-count",
        ),
        pytest.param(
            BASE_GEOMETRY.replace(
                "line = { start = [0.0, 0.0], end = [1.0, 0.0] }",
                "bezier = [[0, 0], [1, 0], [2, 0], [3, nan]]",
            )
            + "[material]\nE=1.0\nrho=1.0\n",
            ("geometry.bezier[3][1]", "finite"),
            id="bezier-nan",
        ),
        pytest.param(
            BASE_GEOMETRY + "[material]\nE=1.0\nrho=1.0\n[mesh]\nelement='ancf'\ncontinuity='C0'\n",
            ("mesh.continuity", "C0"),
            id="ancf-c0",
        ),
        pytest.param(
            BASE_GEOMETRY + "[material]\nE=1.0\nrho=1.0\n[mesh]\nelements=0\n",
            ("mesh.elements", "at least 1"),
            id="zero-elements",
        ),
        pytest.param(
            BASE_GEOMETRY + "[material]\nE=1.0\nrho=1.0\n[[load]]\ntype='point'\nat='end'\n",
            ("load[0]", "force"),
            id="empty-point-load",
        ),
    ],
)
def test_bad_scenarios(tmp_path, capsys, text, fragments):
    check_bad(tmp_path, capsys, write(tmp_path, text), *fragments)


RESULTANTS = "EA = 1.0e4\nkGA = 1.0e4\nEI = 500.0\nrhoA = 1.0\nrhoI = 10.0\n"
RESULTANT_BASE = """
[geometry]
line = { start = [0.0, 0.0], end = [10.0, 0.0] }
[[support]]
at = "start"
type = "clamp"
[analysis]
type = "static"
[section]
"""
MATERIAL = "[material]\nE = 2.1e11\nrho = 7800.0\n"

BAD_SECTION = {
    "with-width": ("height = 0.5\nwidth = 0.1\n", "section.width", "does not go with the section resultants"),
    "with-area": ("area = 0.1\n", "section.area", "does not go with the section resultants"),
    "with-inertia": ("inertia = 1e-3\n", "section.inertia", "does not go with the section resultants"),
    "with-shear-coefficient": (
        "shear_coefficient = 0.85\n",
        "section.shear_coefficient",
        "kGA includes the shear coefficient",
    ),
    "with-material": (MATERIAL, "material.E", "[material] holds only retardation then"),
    "continuum": (
        "[model]\nelastic = 'continuum'\n",
        "model.elastic",
        "the continuum model needs E and nu ([material])",
    ),
    "zero-rhoI": ("", "section.rhoI", "must be positive"),
}


@pytest.mark.parametrize("case", sorted(BAD_SECTION))
def test_bad_resultant_sections(tmp_path, capsys, case):
    extra, where, what = BAD_SECTION[case]
    resultants = RESULTANTS.replace("rhoI = 10.0", "rhoI = 0.0") if case == "zero-rhoI" else RESULTANTS
    if extra.startswith("["):  # a table after [section]
        text = RESULTANT_BASE + resultants + extra
    else:
        text = RESULTANT_BASE + extra + resultants
    check_bad(tmp_path, capsys, write(tmp_path, text), f"{where}: ", what)


def test_resultants_go_together(tmp_path, capsys):
    text = RESULTANT_BASE + RESULTANTS.replace("rhoI = 10.0\n", "")
    check_bad(tmp_path, capsys, write(tmp_path, text), "section: missing key 'rhoI'", "go together")
    # Without the resultants [material] is required, as before.
    text = RESULTANT_BASE + "height = 0.5\nwidth = 0.1\n"
    check_bad(tmp_path, capsys, write(tmp_path, text), "missing key 'material'")


def rectangle_resultants(height, width, E, nu, rho):
    """The resultants of a rectangle, written out (in another order than the solver's)."""
    G = E / (2 + 2 * nu)
    k = (10 + 10 * nu) / (12 + 11 * nu)
    return {
        "EA": E * width * height,
        "kGA": width * height * G * k,
        "EI": E * height**3 * width / 12,
        "rhoA": rho * width * height,
        "rhoI": height**3 * width * rho / 12,
    }


@pytest.mark.parametrize("analysis", ["static", "modes", "dynamic"])
def test_resultants_of_a_rectangle_give_the_rectangle_results(tmp_path, analysis):
    """The same section by its resultants: the same results to round-off."""
    h, b = 0.01, 0.02
    rectangle = CANTILEVER.format(element="bezier", elements=6, force=-100.0, analysis=analysis).replace(
        "width = 0.01", f"width = {b}"
    )
    rectangle += "t_end = 0.01\n[[load]]\ntype = 'gravity'\n"
    values = rectangle_resultants(h, b, 2.1e11, 0.3, 7800.0)
    section = "".join(f"{k} = {v!r}\n" for k, v in values.items())
    resultant = rectangle.replace(f"height = 0.01\nwidth = {b}\n", f"height = 0.01\n{section}")
    resultant = resultant.replace("[material]\nE = 2.1e11\nnu = 0.3\nrho = 7800.0\n", "")
    assert "rhoI" in resultant and "[material]" not in resultant
    results = {}
    for name, text in (("rectangle", rectangle), ("resultants", resultant)):
        out = tmp_path / name
        assert (
            main(["run", str(write(tmp_path, text, f"{name}.toml")), "-o", str(out), "-q", "--no-vtk"]) == 0
        )
        if analysis == "modes":
            rows = (out / "modes.csv").read_text().splitlines()[1:]
            results[name] = np.array([float(r.split(",")[1]) for r in rows])
        else:
            data = read_sensors(out / "sensors.csv")
            results[name] = np.array([data["end_ux"], data["end_uy"]])
    a, b_ = results["rectangle"], results["resultants"]
    scale = np.abs(a).max()
    assert scale > 0 and a.shape == b_.shape
    assert np.abs(a - b_).max() <= 1e-12 * scale


def test_missing_file(tmp_path, capsys):
    check_bad(tmp_path, capsys, tmp_path / "nope.toml", "No such file")


def test_mechanism_is_refused_before_any_step(tmp_path, capsys):
    # A cantilever pinned only turns about the pin: refused at once (it was a Newton
    # failure after a singular-matrix warning), one line, nothing written.
    text = CANTILEVER.format(element="bezier", elements=4, force=-1e3, analysis="static").replace(
        'type = "clamp"', 'type = "pin"'
    )
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "mechanism" in err[0] and "support" in err[0]
    assert not out.exists()


def test_diverging_static_case_keeps_converged_steps(tmp_path, capsys):
    # A load no beam carries: Newton fails at every cut of the load step.
    path = write(tmp_path, CANTILEVER.format(element="bezier", elements=4, force=-1e12, analysis="static"))
    out = tmp_path / "out"
    assert main(["run", str(path), "-o", str(out), "-q"]) == 3
    err = capsys.readouterr().err
    assert "failed" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["message"]
    data = read_sensors(out / "sensors.csv")
    assert data["t"][0] == 0.0  # the reference row: every converged step is kept


def test_compare_writes_figure_series_and_wall_times(tmp_path, capsys):
    from pathlib import Path

    samples = Path(__file__).resolve().parents[1] / "samples"
    out = tmp_path / "fig2"
    status = main(
        [
            "compare",
            str(samples / "pendulum.toml"),
            str(samples / "pendulum_ancf.toml"),
            "-o",
            str(out),
            "--elements",
            "4",
            "--t-end",
            "0.05",
            "-q",
        ]
    )
    assert status == 0
    info = json.loads((out / "compare.json").read_text())
    assert info["pendulum"]["element"] == "bezier" and info["pendulum_ancf"]["element"] == "ancf"
    assert info["pendulum"]["wall_time_s"] > 0 and info["pendulum_ancf"]["wall_time_s"] > 0
    # Bézier C1 and ANCF span the same space: the two series agree to the Newton tolerance.
    assert info["max_abs_difference_m"] < 1e-8
    lines = (out / "compare.csv").read_text().splitlines()
    assert lines[0] == "t,pendulum_uy,pendulum_ancf_uy" and len(lines) == 52
    assert (out / "compare.png").stat().st_size > 10_000
    assert "wall" in capsys.readouterr().out


def test_the_commands_own_process_freezes_the_imports_and_main_from_python_does_not(tmp_path):
    """``bezbeam.cli.settle``: the console command's process moves the objects of its
    imports into the collector's permanent generation (``gc.freeze``) before the run and
    again before it exits; :func:`main` called from Python leaves the collector alone."""
    import gc

    args = [str(SAMPLE), "-q", "--no-vtk", "--no-plot", "--t-end", "0.01", "--elements", "4"]
    report = "import gc\nprint('frozen', gc.get_freeze_count())"
    done = command_process(["run", *args, "-o", str(tmp_path / "own")], tmp_path, report=report)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout.split()[-1]) > 10_000  # numpy's, SciPy's and bezbeam's objects
    before = gc.get_freeze_count()
    assert main(["run", *args, "-o", str(tmp_path / "api")]) == 0
    assert gc.get_freeze_count() == before
    assert read_sensors(tmp_path / "own" / "sensors.csv")["t"].size == 11


def test_the_commands_own_process_collects_no_garbage_while_it_imports_and_does_in_its_work(tmp_path):
    """``bezbeam.cli.own_process`` and ``settle``: in the console command's process the
    cyclic collector is off from the command's start until its modules are imported
    (before, the imports of a run triggered some 70 collections), and on in the work:
    the run's (which settles itself once ``bezbeam.study.run`` is imported) and another
    command's (settled by ``main`` before its work)."""
    before = """
        import gc
        _seen = {"start": 0, "work": 0}
        def _count(phase, info):
            own = sys.modules.get("bezbeam.cli")
            if phase == "start" and own is not None and own._OWN_PROCESS["own"]:
                _seen["work" if gc.get_freeze_count() else "start"] += 1
        gc.callbacks.append(_count)
    """
    report = "print('collections', _seen['start'], _seen['work'], gc.isenabled())"
    run = [str(SAMPLE), "-q", "--no-vtk", "--no-plot", "--t-end", "0.2", "--elements", "16"]
    done = command_process(["run", *run, "-o", str(tmp_path / "run")], tmp_path, before=before, report=report)
    assert done.returncode == 0, done.stderr
    _, start, work, enabled = done.stdout.split()[-4:]
    assert (int(start), enabled) == (0, "True") and int(work) > 0
    ancf = tmp_path / "ancf.json"
    nodes = [[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]]
    ancf.write_text(json.dumps({"kind": "ancf", "lengths": [1.0], "dofs": nodes}))
    convert = ["convert", str(ancf), str(tmp_path / "net.json"), "--to", "bezier"]
    in_work = """
        import bezbeam.cli.convert as _convert
        _work = _convert.run
        def _run(args):  # the collector's state when the command's work starts
            _seen["on in work"] = gc.isenabled()
            return _work(args)
        _convert.run = _run
    """
    report = "print('collections', _seen['start'], _seen['on in work'])"
    done = command_process(convert, tmp_path, before=before + in_work, report=report)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-2:] == ["0", "True"]
    import gc

    assert gc.isenabled()  # main() from Python (this process) leaves the collector alone


def test_the_commands_own_process_loads_numpys_test_and_fortran_helpers_only_when_used(tmp_path):
    """``bezbeam.cli.lean_imports``: in the console command's process numpy.testing and
    numpy.f2py (with unittest) are lazy modules that a run never executes, and they work
    when something uses them; :func:`main` called from Python leaves them alone."""
    import sys

    import numpy.testing

    args = [str(SAMPLE), "-q", "--no-vtk", "--t-end", "0.01", "--elements", "4", "-o", str(tmp_path)]
    report = """
        print('loaded', 'unittest' in sys.modules, 'numpy.f2py.crackfortran' in sys.modules)
        import numpy
        numpy.testing.assert_allclose(1.0, 1.0)
        print('works', 'unittest' in sys.modules, callable(numpy.f2py.run_main))
    """
    done = command_process(["run", *args], tmp_path, report=report)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-6:] == ["loaded", "False", "False", "works", "True", "True"]
    module = sys.modules["numpy.testing"]
    assert main(["run", *args[:-1], str(tmp_path / "api")]) == 0
    assert sys.modules["numpy.testing"] is module is numpy.testing


def test_the_commands_own_process_starts_openblas_with_one_thread_unless_the_user_chose(tmp_path):
    """``bezbeam.cli.one_blas_thread``: the console command sets OPENBLAS_NUM_THREADS=1
    before numpy loads OpenBLAS (its process then has no BLAS worker thread), and leaves
    a user's own OPENBLAS_NUM_THREADS / OMP_NUM_THREADS alone."""
    import os
    import sys

    from bezbeam.cli import BLAS_THREADS

    report = """
        import os, numpy
        print(os.environ.get('OPENBLAS_NUM_THREADS'), len(os.listdir('/proc/self/task')))
    """
    base = {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}
    runs = {}
    for name, extra in (
        ("own", {}),
        ("omp", {"OMP_NUM_THREADS": "2"}),
        ("user", {"OPENBLAS_NUM_THREADS": "2"}),
    ):
        done = command_process(["--version"], tmp_path, report=report, env={**base, **extra}, timeout=120)
        assert done.returncode == 0, done.stderr
        value, threads = done.stdout.split()[-2:]
        runs[name] = (value, int(threads))
    assert runs["own"][0] == "1"
    assert runs["omp"][0] == "None" and runs["user"][0] == "2"
    if not sys.platform.startswith("linux") or (os.cpu_count() or 1) < 2:
        return  # one core: OpenBLAS starts no worker thread either way
    assert runs["own"][1] < runs["user"][1]  # OpenBLAS's worker thread is not started
