import os

import numpy as np
import pytest

# A warm server the developer started (`bezbeam serve`) must not run the suite's commands:
# tests/test_server.py starts its own on a private socket.
os.environ["BEZBEAM_SERVER"] = "0"
# numba's JIT everywhere (the tests read its dispatchers' statistics); tests/test_aot.py
# builds and runs the ahead-of-time kernels in processes of its own.
os.environ["BEZBEAM_AOT"] = "0"

from bezbeam.isogeo import as_chain, mesh_chain


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


def quarter_circle_chain(radius: float = 1.0, segments: int = 2) -> np.ndarray:
    """A quarter circle as ``segments`` standard cubic arcs (G1 and C1 in arc length)."""
    angles = np.linspace(0.0, np.pi / 2, segments + 1)
    k = 4.0 / 3.0 * np.tan((angles[1] - angles[0]) / 4.0)
    pts = []
    for a, b in zip(angles[:-1], angles[1:]):
        p0 = radius * np.array([np.cos(a), np.sin(a)])
        p3 = radius * np.array([np.cos(b), np.sin(b)])
        t0 = np.array([-np.sin(a), np.cos(a)])
        t3 = np.array([-np.sin(b), np.cos(b)])
        seg = [p0, p0 + k * radius * t0, p3 - k * radius * t3, p3]
        pts += seg if not pts else seg[1:]
    return as_chain(np.array(pts))


@pytest.fixture
def quarter_circle():
    return quarter_circle_chain


def random_lengths(rng, n, ratio=7.0):
    """Element lengths spread over 1 : ratio (both extremes present)."""
    l = rng.uniform(1.0, ratio, n)
    l[0], l[-1] = 1.0, ratio
    return rng.permutation(l) * 0.1


@pytest.fixture
def lengths_factory():
    return random_lengths


@pytest.fixture
def curved_mesh():
    return mesh_chain(quarter_circle_chain(1.0, 2), elements=6)


# The slow tests, by name, and why each is slow. `make test-fast` (pytest -m "not slow")
# leaves them out for a quick inner loop; `make test` and CI run everything.
# A liveness bound, not a speed target: a call that takes longer than this is taken to hang.
# Speed targets live in benchmarks/ (printed figures), never in the test suite.
HANG_LIMIT = 60.0

SLOW = {
    "test_fuzz": "2,000 fuzzed files per format",
    "test_fuzz_brep": "fuzzed BREP files through gmsh worker processes",
    "test_fuzz_geo": "fuzzed .geo files through gmsh worker processes",
    "test_fuzz_step": "fuzzed STEP files",
    "test_fuzz_iges": "fuzzed IGES files",
    "test_generalized_alpha_agrees_with_radau": "the Radau cross-check (a stiff implicit solve)",
    "test_l_frame_from_svg_dynamic_run": "a dynamic run of an imported frame on the NumPy engine",
    "test_local_cluster_of_2_workers_gives_the_serial_results": "starts a Dask cluster of two processes",
    "test_sample_sweep_runs_shortened": "the sample sweep on a Dask cluster",
    "test_huge_repetition_count_is_cheap": "a deliberately huge SVG path",
    "test_cold_compile": "compiles the numba kernels into an empty cache",
    "test_spin_up_generalized_alpha_agrees_with_radau": "the Radau cross-check of a drive (a stiff implicit solve)",
    "test_scenario_fuzz": "3,000 mutated scenarios, each set up",
    "test_interrupt_at_random_moments_keeps_files_consistent": "20 runs signalled at random moments",
    "test_interrupts_aimed_at_the_set_up": "20 runs signalled in their first 1.5 s",
    "test_two_runs_into_one_folder_at_once": "two runs of the pendulum in subprocesses",
    "test_a_full_tmpfs_is_an_output_error_naming_the_file": "a run into a 64 kB tmpfs (subprocess)",
    "test_file_size_limit_is_an_output_error": "a run under ulimit -f (subprocess)",
    "test_the_pendulum_failure_says_which_element_bends_beyond_the_fitted_range": "1.62 s of the pendulum",
    "test_warm_cache_serves_a_run": "compiles the numba kernels into an empty cache",
    "test_bezbeam_mechanism_converges_to_exudyns": "a mechanism at 8, 16 and 32 elements over its whole run (0.5-2 min)",
    "test_double_pendulum_energy_is_conserved_with_rho_inf_1": "the double pendulum over 1 s at two steps (about 30 s)",
    "test_ahead_of_time_runs_are_the_jit_runs": "compiles the JIT and the ahead-of-time kernels into an empty cache",
    "test_the_ahead_of_time_kernel_releases_the_gil": "the ahead-of-time kernels built into an empty cache (shared)",
    "test_a_compiled_run_with_the_ahead_of_time_kernels_executes_no_unused_numpy": "the ahead-of-time kernels built into an empty cache",
}


@pytest.fixture(scope="session")
def cold_warm_up(tmp_path_factory):
    """``python -m bezbeam.study.warm`` (what ``make install`` runs) once into an empty
    numba cache, the ahead-of-time extensions built too: ``(environment with that
    cache, the warm-up's stderr)``, shared by the tests of the cold start (one
    compile of every kernel, about a minute, instead of one a test)."""
    import subprocess
    import sys
    from pathlib import Path

    from bezbeam.solver.dynamics.compiled import aot

    cache = tmp_path_factory.mktemp("cold") / "cache"
    env = dict(
        os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src")
    )
    env.pop(aot.AOT_ENV, None)
    done = subprocess.run(
        [sys.executable, "-m", "bezbeam.study.warm"], env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return env, done.stderr


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: left out of `make test-fast` (see SLOW in tests/conftest.py)")


def pytest_collection_modifyitems(config, items):
    for item in items:
        name = item.originalname if hasattr(item, "originalname") else item.name
        if name in SLOW:
            item.add_marker(pytest.mark.slow)
