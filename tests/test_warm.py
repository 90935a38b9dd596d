"""`python -m bezbeam.study.warm` (what `make install` runs): the kernels of a run in the cache."""

import subprocess
import sys
from pathlib import Path

from bezbeam.study import warm

SRC = Path(__file__).resolve().parents[1] / "src"

# A dynamic run in a fresh process; prints the compiles (cache misses) of the kernels it called.
RUN = """
import bezbeam
from bezbeam.solver.dynamics.compiled import kernels
for mechanism in (False, True):
    scenario = bezbeam.study.warm.scenario("bezier", mechanism).with_overrides(elements=5, t_end=3e-3)
    solution = bezbeam.simulate(scenario)
    assert solution.ok and solution.engine == "compiled", solution.message
kinds = (kernels.ga_run, kernels.ga_run_bodies, kernels._structural_forces)
misses = {k.__name__: dict(k.stats.cache_misses) for k in kinds}
print(sum(len(m) for m in misses.values()), misses)
"""


def test_warm_runs_both_elements_on_the_compiled_engine(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for element in warm.ELEMENTS:
        solution = bezbeam_simulate(warm.scenario(element))
        assert solution.ok and solution.engine == "compiled" and solution.steps == 2
        assert set(solution.energies) == {"kinetic", "gravitational", "strain", "total"}
    mechanism = bezbeam_simulate(warm.scenario("bezier", mechanism=True))
    assert mechanism.ok and mechanism.engine == "compiled" and mechanism.steps == 2
    assert set(warm.warm()) == {*warm.ELEMENTS, warm.MECHANISM}
    assert not list(tmp_path.iterdir())  # nothing written but the cache


def bezbeam_simulate(scenario):
    from bezbeam.study.simulate import simulate

    return simulate(scenario)


def test_warm_cache_serves_a_run(cold_warm_up):
    """After the warm-up into an empty cache, a run of another size compiles nothing
    (on the JIT: the suite runs with ``BEZBEAM_AOT=0``)."""
    from bezbeam.solver.dynamics.compiled import aot

    env, stderr = cold_warm_up
    assert "numba kernels cached in" in stderr and env["NUMBA_CACHE_DIR"] in stderr
    code = "import bezbeam.study.warm\n" + RUN
    out = subprocess.run(
        [sys.executable, "-c", code],
        env={**env, aot.AOT_ENV: "0"},
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.split()[0] == "0", out.stdout
