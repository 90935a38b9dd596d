"""The ahead-of-time kernels (:mod:`bezbeam.solver.dynamics.compiled.aot`): the types
checked in Python are numba's, a call of other types runs on the JIT, and a run on the
extensions, without numba, is the JIT's run bit for bit."""

import subprocess
import sys
from pathlib import Path

import numpy as np

from bezbeam.solver.dynamics.compiled import aot
from bezbeam.study import warm

SRC = Path(__file__).resolve().parents[1] / "src"


def test_describe_is_numbas_typeof_of_the_kernels_arguments(monkeypatch):
    """:func:`aot.describe` of every argument of ga_run, ga_run_bodies, ldl_band,
    ldl_solve and structural_forces in real runs equals :func:`aot.describe_type` of numba's typeof:
    the check in Python accepts exactly the calls of an exported signature."""
    import numba

    from bezbeam.solver.dynamics.compiled import kernels
    from bezbeam.study.simulate import prepare

    # Compiled first, without the spies: the step kernel calls ldl_band and ldl_solve, and
    # numba's JIT would read the spies from the module's globals (and keep the failed
    # compile for the rest of the process; on a warm cache nothing is compiled here).
    for mechanism in (False, True):
        setup = prepare(warm.scenario("bezier", mechanism))
        list(
            __import__("bezbeam.solver.dynamics", fromlist=["x"]).generalized_alpha(
                setup.problem, 2e-3, 1e-3, engine=setup.stepper
            )
        )
        setup.stepper.compiled.energy(setup.problem.q0)
    seen = []
    for name in ("ga_run", "ga_run_bodies", "ldl_band", "ldl_solve"):
        real = getattr(kernels, name)

        def spy(*args, real=real, name=name):
            seen.append((name, args))
            return real(*args)

        monkeypatch.setattr(kernels, name, spy)
    for mechanism in (False, True):
        setup = prepare(warm.scenario("bezier", mechanism))
        steps = __import__("bezbeam.solver.dynamics", fromlist=["x"]).generalized_alpha(
            setup.problem, 2e-3, 1e-3, engine=setup.stepper
        )
        list(steps)
        model = setup.stepper.compiled
        w = model.work
        q = setup.problem.q0
        seen.append(("structural_forces", (q[model.dofs], w.evd, model.model, False, 1.0, w.fe, w.Ke)))
    # ldl_band and ldl_solve: the beam's initial acceleration (CompiledEngine.solve_mass)
    assert {name for name, _ in seen} == {n for names in aot.PARTS.values() for n in names}
    for _, args in seen:
        for a in args:
            assert aot.describe(a) == aot.describe_type(numba.typeof(a)), type(a)
    # what would not fit: another layout, dtype, writability, a list
    x = np.zeros((3, 4))
    for other in (x.T, x[:, ::2], x.astype(np.int64), [1.0]):
        assert aot.describe(other) != aot.describe(x)
        if not isinstance(other, list):
            assert aot.describe(other) == aot.describe_type(numba.typeof(other))
    frozen = x.copy()
    frozen.flags.writeable = False
    assert aot.describe(frozen) == aot.describe_type(numba.typeof(frozen)) != aot.describe(x)


def _add_one(x):
    return x + 1.0


def test_a_call_of_other_types_runs_on_the_jit():
    """A Deferred kernel calls its exported function only for the exported types; other
    calls compile the module's kernels with numba (the namespace then holds dispatchers)."""
    namespace = {"add_one": aot.deferred_njit(cache=False)(_add_one)}
    exported = {"add_one": [(lambda x: "extension", (aot.describe(np.zeros(3)),))]}
    aot.bind(namespace, exported)
    deferred = namespace["add_one"]
    assert isinstance(deferred, aot.Deferred) and deferred.name == "add_one"
    assert deferred(np.zeros(5)) == "extension"
    # looked up once for calls of these types (aot.resolve): the same choice
    assert aot.resolve(deferred, np.zeros(2))(np.zeros(2)) == "extension"
    frozen = np.zeros(3)
    frozen.flags.writeable = False
    dispatcher = aot.resolve(deferred, frozen)  # another writability: the JIT
    assert not isinstance(dispatcher, aot.Deferred) and dispatcher.py_func is _add_one
    out = deferred(np.zeros(3, dtype=np.int64))  # another dtype: the JIT
    assert out.dtype == np.float64 and np.all(out == 1.0)
    assert not isinstance(namespace["add_one"], aot.Deferred)
    assert namespace["add_one"].py_func is _add_one
    assert aot.resolve(namespace["add_one"], np.zeros(3)) is namespace["add_one"]


def test_numba_release_is_the_installed_numbas_version_file():
    """The key reads numba's release from its version file, without importing numba."""
    import importlib.metadata

    assert importlib.metadata.version("numba").encode() in aot._numba_release()


def test_key_follows_the_sources(tmp_path, monkeypatch):
    """The extensions' name changes with any byte of their sources: a stale one is not loaded."""
    source = tmp_path / "kernels.py"
    source.write_text("x = 1\n")
    monkeypatch.setattr(aot, "SOURCES", (source,))
    first = aot.key()
    source.write_text("x = 2\n")
    assert aot.key() != first
    monkeypatch.setattr(aot, "_numba_release", lambda: b"another numba")
    assert aot.key() != first  # and with numba's release
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv(aot.AOT_ENV)
    assert aot.load() is None  # nothing built there
    monkeypatch.setenv(aot.AOT_ENV, "0")
    assert not aot.enabled()


RUN = """
import sys
import numpy as np
import bezbeam
from bezbeam.study import warm
out = {}
for name, scenario in (
    ("pendulum", warm.scenario("bezier").with_overrides(elements=6, t_end=0.05)),
    ("ancf", warm.scenario("ancf").with_overrides(elements=3, t_end=0.02)),
    ("mechanism", warm.scenario("bezier", True).with_overrides(elements=4, t_end=0.03)),
):
    if name == "mechanism":  # the beams' runs so far: no dense SciPy (the mechanism's SuperLU has it)
        dense = [m for m in ("scipy.linalg", "scipy.sparse.linalg", "scipy.sparse.csgraph") if m in sys.modules]
    s = bezbeam.simulate(scenario)
    assert s.ok and s.engine == "compiled", s.message
    out[name + "_q"] = s.q
    out[name + "_end"] = s.sensors["end"]
    for k, v in s.energies.items():
        out[f"{name}_{k}"] = v
loaded = ("numba" in sys.modules, "llvmlite" in sys.modules)
# a kernel the extensions do not export (the engine's diagnostics): the JIT takes over
from bezbeam.study.simulate import prepare
setup = prepare(warm.scenario("bezier").with_overrides(elements=4))
q = setup.problem.q0 * 1.001
before = setup.stepper.strain_energy(q)
energy, force = setup.stepper.internal(np.full(setup.stepper.n_free, 1e-3))
out["fallback_force"], out["fallback_energy"] = force, np.array([energy, before])
np.savez(sys.argv[1], **out)
print(*loaded, "numba" in sys.modules, setup.stepper.strain_energy(q) == before, dense == [])
"""


def test_ahead_of_time_runs_are_the_jit_runs(tmp_path, cold_warm_up):
    """``python -m bezbeam.study.warm`` into an empty cache builds the extensions; runs
    of both elements and of a mechanism on them import no numba and give the JIT's
    states, sensors and energies bit for bit; a kernel they do not export (the engine's
    ``internal``) runs on the JIT, which then also serves the exported ones, alike."""
    env, stderr = cold_warm_up
    assert "ahead-of-time kernels in" in stderr, stderr
    built = sorted(p.name for p in (Path(env["NUMBA_CACHE_DIR"]) / "aot").iterdir())
    assert len([n for n in built if n.endswith(".json")]) == len(aot.PARTS), built
    results = {}
    for mode, extra in (("aot", {}), ("jit", {aot.AOT_ENV: "0"})):
        run = subprocess.run(
            [sys.executable, "-c", RUN, str(tmp_path / f"{mode}.npz")],
            env={**env, **extra},
            capture_output=True,
            text=True,
            check=True,
        )
        results[mode] = run.stdout.split()
    # neither numba nor LLVM loaded, until a kernel not exported is called
    # and, on the extensions, the beams' runs import no scipy.linalg (numba itself does)
    assert results["aot"] == ["False", "False", "True", "True", "True"]
    assert results["jit"][:4] == ["True", "True", "True", "True"]
    a, j = np.load(tmp_path / "aot.npz"), np.load(tmp_path / "jit.npz")
    assert sorted(a.files) == sorted(j.files) and len(a.files) > 6
    for name in a.files:
        assert np.array_equal(a[name], j[name]), name


def test_a_failed_build_leaves_the_jit(monkeypatch, capsys):
    """Without a C compiler (or numba.pycc) the installation's warm-up still succeeds:
    the JIT's cache serves, and it says so."""

    def fail() -> dict:
        raise RuntimeError("beam: error: command 'gcc' failed: No such file or directory")

    monkeypatch.setenv(aot.AOT_ENV, "1")
    monkeypatch.setattr(warm, "warm", lambda: {"bezier": 0.1})
    monkeypatch.setattr(warm, "build_ahead", fail)
    assert warm.main([]) == 0
    err = capsys.readouterr().err
    assert "ahead-of-time kernels not built (beam: error: command 'gcc' failed" in err
    assert "numba's JIT runs" in err
