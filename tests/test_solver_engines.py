"""The engine interface of the generalized-alpha integrator and the layout of its package.

An engine is built once per run (``make_engine``) and holds everything it computes for
its problem; these tests hold that an engine object runs like an engine name, that it
belongs to one problem and one set of parameters, that the package's modules import
downward only, and that numba's cache serves the compiled step in a fresh process.
"""

import ast
import hashlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bezbeam.io.scenario import read_scenario
from bezbeam.solver import dynamics
from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
from bezbeam.study.build import build_problem

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"
PACKAGE = Path(dynamics.__file__).parent

# Every module of bezbeam.solver.dynamics, each importing only modules listed before it.
LAYERS = [
    "alpha",
    "system",
    "numpy_step",
    "ivp",
    "compiled",
    "compiled.layout",
    "compiled.aot",
    "compiled.kernels",
    "compiled.model",
    "compiled.stepper",
    "engines",
    "integrator",
    "",  # the package itself
]


def pendulum(elements=4):
    return build_problem(read_scenario(PENDULUM).with_overrides(elements=elements))


def module_path(name):
    if name in ("", "compiled"):
        return PACKAGE / name / "__init__.py"
    return PACKAGE / (name.replace(".", "/") + ".py")


def imported(name):
    """The modules of the package that module ``name`` imports, at any level of its code
    (``from . import x`` imports module ``x``, not the package around it)."""
    prefix = "bezbeam.solver.dynamics"
    ours = {f"{prefix}.{m}" if m else prefix: m for m in LAYERS}
    here = ["bezbeam", "solver", "dynamics", *([p for p in name.split(".") if p])]
    package = here if module_path(name).name == "__init__.py" else here[:-1]
    found = set()
    for node in ast.walk(ast.parse(module_path(name).read_text())):
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            target = ".".join(base + ([node.module] if node.module else []))
            for a in node.names:
                found.add(f"{target}.{a.name}" if f"{target}.{a.name}" in ours else target)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
    return {ours[t] for t in found if t in ours and ours[t] != name}


def test_modules_import_downward_only():
    files = {str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")}
    assert files == {str(module_path(m).relative_to(PACKAGE)) for m in LAYERS}
    for i, name in enumerate(LAYERS):
        above = set(LAYERS[i + 1 :])
        assert not imported(name) & above, f"{name or 'dynamics'} imports {imported(name) & above}"
        text = module_path(name).read_text()
        assert "WeakKeyDictionary" not in text  # problem data lives in the engines
        if name != "compiled.kernels":
            assert text.count("\n") <= 700, name


def test_engine_object_runs_like_its_name_and_can_run_again():
    pr = pendulum()
    for name in ("compiled", "numpy"):
        engine = make_engine(pr, name, AlphaParameters.from_rho(0.8))
        assert engine.name == name and engine.note is None
        by_name = list(generalized_alpha(pr, 0.03, 1e-3, rho_inf=0.8, engine=name))
        for _ in range(2):  # a second run starts from fresh factors: the same path
            by_object = list(generalized_alpha(pr, 0.03, 1e-3, rho_inf=0.8, engine=engine))
            assert [s.iterations for s in by_object] == [s.iterations for s in by_name]
            assert all(np.array_equal(a.q, b.q) for a, b in zip(by_object, by_name))
        q = by_name[-1].q
        assert engine.strain_energy(q) == pytest.approx(pr.internal(q, tangent=False)[0], rel=1e-12)


def test_engine_belongs_to_its_problem_and_parameters():
    pr = pendulum()
    engine = make_engine(pr, "numpy", AlphaParameters.from_rho(0.5))
    with pytest.raises(ValueError, match="rho_inf = 0.8"):
        next(generalized_alpha(pr, 0.01, 1e-3, rho_inf=0.8, engine=engine))
    with pytest.raises(ValueError, match="another problem"):
        next(generalized_alpha(pendulum(), 0.01, 1e-3, rho_inf=0.5, engine=engine))
    assert make_engine(pr).alpha == AlphaParameters.from_rho(0.8)  # vocabulary.RHO_INF


def test_compiled_step_loads_from_numba_cache():
    """A second process finds ga_run in numba's cache; its key covers alpha.py and
    loads.py, whose formulas it compiles (numba's cache sees only the kernels' own
    file)."""
    from bezbeam.solver.dynamics.compiled import kernels

    solver = PENDULUM.parents[1] / "src" / "bezbeam" / "solver"
    source = (solver / "dynamics" / "alpha.py").read_bytes() + (solver / "loads.py").read_bytes()
    assert kernels.SOURCE_KEY == hashlib.sha256(source).hexdigest()
    code = (
        "from pathlib import Path; from bezbeam.io.scenario import read_scenario;"
        " from bezbeam.study.build import build_problem;"
        " from bezbeam.solver.dynamics import generalized_alpha;"
        " from bezbeam.solver.dynamics.compiled import kernels;"
        f" p = build_problem(read_scenario(Path({str(PENDULUM)!r})).with_overrides(elements=2));"
        " list(generalized_alpha(p, 2e-3, 1e-3, engine='compiled'));"
        " print(sum(kernels.ga_run.stats.cache_hits.values()), sum(kernels.ga_run.stats.cache_misses.values()))"
    )
    runs = [
        subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True) for _ in "ab"
    ]
    hits, misses = map(int, runs[1].stdout.split())
    assert (hits, misses) == (1, 0), runs[1].stdout
