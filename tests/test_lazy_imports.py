"""What a run's process does not import: the modules a scenario does not use are imported
where they are used (issue 17, the time to a result). Each case is the ``bezbeam``
console command in a fresh process (:func:`bezbeam.cli.entry`, as ``bezbeam run`` runs),
with the list of modules it must leave alone; those modules are imported by the
scenarios, commands and messages that need them (tests/test_scenario_bodies.py,
tests/test_formula.py, tests/test_cli_run.py run those)."""

from __future__ import annotations

from pathlib import Path

import pytest

from command_process import command_process, first_importers

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"

# Not for a scenario of beams alone, without formulas: the formula package, the parser
# of [[body]] / connects-joints / [[spring]] and its plate areas, the bodies' study
# module and the solver's bodies (their dataclasses); the scenario's parts a beam of
# these does without (curve joints, masses, section resultants); the curve fits (a
# line or a Bézier net is fitted by none); not for a command line that parsed: difflib (did-you-mean hints), csv (read
# only for a tabulated time function); not without a server's socket file: socket; the
# other commands' modules.
BEAMS_ONLY = (
    "bezbeam.formula",
    "bezbeam.io.scenario.bodies",
    "bezbeam.isogeo.area",
    "bezbeam.study.mechanism",
    "bezbeam.solver.bodies",
    "bezbeam.io.scenario.parts",
    "bezbeam.isogeo.fit",
    "difflib",
    "csv",
    "socket",
    *(
        f"bezbeam.cli.{name}"
        for name in ("compare", "import_cmd", "info", "convert", "render", "sweep", "serve")
    ),
)
STATIC = ("bezbeam.solver.dynamics",)  # a static run steps no dynamics
COMPILED = ("bezbeam.solver.dynamics.numpy_step",)  # a run on the compiled engine: not the NumPy one

# numba, which the suite's JIT kernels import, imports csv and, with coverage installed,
# socket itself: only bezbeam's own imports count for the standard library's modules.


@pytest.mark.parametrize(
    ("sample", "unused"),
    [
        ("pendulum", BEAMS_ONLY + COMPILED),
        ("pendulum_ancf", BEAMS_ONLY + COMPILED),
        ("arch", BEAMS_ONLY + STATIC),
    ],
)
def test_a_run_imports_no_module_it_does_not_use(sample, unused, tmp_path):
    args = ["run", str(SAMPLES / f"{sample}.toml"), "-q", "--no-vtk", "-o", str(tmp_path / "out")]
    if sample != "arch":
        args += ["--elements", "8", "--t-end", "0.02"]
    done, seen = first_importers(args, tmp_path, unused)
    assert done.returncode == 0, done.stderr
    imported = sorted(m for m, who in seen.items() if m.startswith("bezbeam") or "bezbeam" in who)
    assert imported == [], f"{sample}: imported {imported}"


@pytest.mark.parametrize(
    "module", ["run", "compare", "import_cmd", "info", "convert", "render", "sweep", "serve"]
)
def test_one_commands_parser_reads_its_command_lines_as_the_whole_parser(module, capsys):
    """``build_parser(only)``: the help and a usage error of the command (the texts and
    the exit status) and a parse are those of the parser with every command."""
    from bezbeam.cli import COMMANDS, build_parser

    assert module in COMMANDS
    word = module.removesuffix("_cmd")
    seen = []
    for parser in (build_parser(), build_parser(module)):
        outcome = []
        for argv in ([word, "--help"], [word, "--no-such-option"]):
            with pytest.raises(SystemExit) as exc:
                parser.parse_args(argv)
            out, err = capsys.readouterr()
            outcome.append((exc.value.code, out, err))
        seen.append(outcome)
    assert seen[0] == seen[1]
    assert "usage: bezbeam " + word in seen[0][0][1]
    if module == "run":
        argv = ["run", "a.toml", "--elements", "8", "-q", "--no-vtk", "-o", "out"]
        assert vars(build_parser().parse_args(argv)) == vars(build_parser(module).parse_args(argv))


PARTS = """
title = "L-frame of resultants with a mass"
[geometry]
[[geometry.curve]]
name = "post"
bezier = [[0.0, 0.0], [0.0, 0.3333333333333333], [0.0, 0.6666666666666666], [0.0, 1.0]]
[[geometry.curve]]
name = "beam"
bezier = [[0.0, 1.0], [0.3333333333333333, 1.0], [0.6666666666666666, 1.0], [1.0, 1.0]]
[[joint]]
at = [0.0, 1.0]
type = "pin"
[section]
EA = 1.0e4
kGA = 1.0e4
EI = 500.0
rhoA = 1.0
rhoI = 10.0
[[mass]]
at = "end"
mass = 2.0
[[support]]
at = "start"
type = "clamp"
"""


def test_the_scenario_parts_are_the_frozen_dataclasses_of_the_package(tmp_path):
    """``JointSpec``, ``MassSpec``, ``Resultants`` (:mod:`bezbeam.io.scenario.parts`,
    imported by the scenarios that have them): the package exports them, a scenario that
    has them holds them, compares and prints them, and pickles (a sweep's workers)."""
    import dataclasses
    import pickle

    import bezbeam.io.scenario as package
    from bezbeam.io.scenario import JointSpec, Resultants, read_scenario
    from bezbeam.io.scenario.parts import MassSpec

    assert package.__all__.count("JointSpec") == package.__all__.count("Resultants") == 1
    with pytest.raises(AttributeError, match="no attribute 'MassSpec'"):
        _ = package.MassSpec  # exported by the module only, as before
    path = tmp_path / "frame.toml"
    path.write_text(PARTS)
    sc = read_scenario(path)
    assert sc.joints == (JointSpec((0.0, 1.0), "pin", key="joint[0]"),)
    assert sc.resultants == Resultants(1.0e4, 1.0e4, 500.0, 1.0, 10.0)
    assert sc.masses == (MassSpec("end", 2.0),)
    assert repr(sc.masses[0]) == "MassSpec(at='end', mass=2.0, inertia=0.0)"
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.resultants.EA = 1.0
    again = pickle.loads(pickle.dumps(sc))
    assert (again.joints, again.resultants, again.masses) == (sc.joints, sc.resultants, sc.masses)


# A module of bezbeam.cli.UNUSED_MODULES that ran is a plain module; one that did not is
# still the lazy module's own class (importlib.util.LazyLoader), which type() shows
# without executing it.
STILL_LAZY = """
import types
for name in {names!r}:
    print('executed', name, type(sys.modules.get(name, types)) is types.ModuleType)
"""
SMALL = ("numpy.char", "numpy.strings", "numpy.rec", "numpy.ctypeslib", "numpy.core")
NUMPY_UNUSED = ("numpy.ma", "numpy.polynomial", *SMALL)
MA_WORKS = """
import numpy, numpy.ma.core
x = numpy.ma.masked_array([1.0, 2.0, 4.0], mask=[0, 1, 0])
print('works', float(x.sum()), numpy.ma.MaskedArray is numpy.ma.core.MaskedArray)
"""


def _executed(sample, args, names, tmp_path, env=None):
    """The modules of ``names`` that ``bezbeam run SAMPLE ARGS`` executed; numpy.ma works
    afterwards, as one module (numpy.ma.core imported first included)."""
    from bezbeam.cli import UNUSED_MODULES

    assert set(names) <= set(UNUSED_MODULES)
    argv = ["run", str(SAMPLES / f"{sample}.toml"), "-q", "--no-vtk", "-o", str(tmp_path / "out"), *args]
    done = command_process(argv, tmp_path, report=STILL_LAZY.format(names=names) + MA_WORKS, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-3:] == ["works", "5.0", "True"]
    lines = done.stdout.splitlines()
    return [line.split()[1] for line in lines if line.startswith("executed") and line.endswith(" True")]


@pytest.mark.parametrize(
    ("sample", "args", "unexecuted"),
    [
        ("arch", [], NUMPY_UNUSED),  # static
        ("frame_svg", [], NUMPY_UNUSED),  # static, from an SVG drawing
        ("pendulum", ["--engine", "numpy", "--elements", "8", "--t-end", "0.02"], NUMPY_UNUSED),
        ("four_bar", ["--engine", "numpy", "--t-end", "0.003"], NUMPY_UNUSED),
        # numba's JIT (the suite runs without the ahead-of-time kernels): numba's import
        # executes numpy.polynomial, its first look at an array argument (typeof) numpy.ma
        ("pendulum", ["--elements", "8", "--t-end", "0.02"], SMALL),
        ("four_bar", ["--t-end", "0.005"], SMALL),
        ("arch_step", [], ("numpy.polynomial", *SMALL)),  # modes: scipy.linalg.eigh asks numpy.ma
    ],
)
def test_a_run_executes_none_of_numpys_unused_submodules(sample, args, unexecuted, tmp_path):
    """``bezbeam.cli.lean_imports``: numpy.ma, numpy.polynomial and numpy's string, record,
    ctypes and ``numpy.core`` modules stay lazy modules that a run does not execute
    (bezbeam's set operations are :mod:`bezbeam.isogeo.sets`, its Gauss rules
    :mod:`bezbeam.isogeo.gauss`); numpy.ma works when something uses it afterwards."""
    assert _executed(sample, args, unexecuted, tmp_path) == []


def test_a_run_draws_its_chart_without_pillows_image_module(tmp_path):
    """aggdraw, which draws the run's charts (:mod:`bezbeam.viz.chart`), imports
    ``PIL.ImageColor`` for colour names when it is imported; the charts give it numbers, so
    in the console command's process ImageColor stays a lazy module and ``PIL.Image`` (11
    ms with its EXIF enums) is never imported, while sensors.png is written; Pillow's
    ImageColor works afterwards."""
    out = tmp_path / "out"
    argv = ["run", str(SAMPLES / "pendulum.toml"), "-q", "--no-vtk", "--elements", "4", "--t-end", "0.01"]
    report = STILL_LAZY.format(names=("PIL.ImageColor",)) + (
        "print('image', 'PIL.Image' in sys.modules)\n"
        "from PIL import ImageColor\n"
        "print('colour', ImageColor.getrgb('white') == (255, 255, 255))\n"
    )
    done = command_process([*argv, "-o", str(out)], tmp_path, report=report)
    assert done.returncode == 0, done.stderr
    assert "executed PIL.ImageColor False" in done.stdout
    assert "image False" in done.stdout and "colour True" in done.stdout
    assert (out / "sensors.png").read_bytes().startswith(b"\x89PNG")


def test_a_compiled_run_with_the_ahead_of_time_kernels_executes_no_unused_numpy(tmp_path, cold_warm_up):
    """With the ahead-of-time kernels (an installed bezbeam: ``python -m bezbeam.study.warm``)
    no numba dispatcher looks at the arguments, and a compiled run of the pendulum or of the
    four-bar mechanism executes none of :data:`NUMPY_UNUSED`, numpy.ma included."""
    env, _ = cold_warm_up
    for sample, args in (
        ("pendulum", ["--elements", "8", "--t-end", "0.02"]),
        ("four_bar", ["--t-end", "0.005"]),
    ):
        assert _executed(sample, args, NUMPY_UNUSED, tmp_path / sample, env=env) == [], sample
