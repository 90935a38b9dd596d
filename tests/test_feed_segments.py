"""The solve loop's work a segment (or a block) at a time is the work of one state at a
time, bit for bit: sensors.csv's rows, the energies' dot products, the bend watch's
decision."""

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.results import SensorLog
from bezbeam.io.scenario import read_scenario

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"


def _values(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """Doubles of every size, signs and the special values a row may hold."""
    x = rng.normal(size=shape) * 10.0 ** rng.integers(-300, 300, size=shape)
    flat = x.reshape(-1)
    flat[:6] = [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324]
    return x


def test_rows_formatted_at_once_are_the_rows_added_one_by_one(tmp_path):
    rng = np.random.default_rng(11)
    names, extra = ["a", "b", "c"], ("kinetic", "gravitational", "strain", "total")
    reference = _values(rng, (3, 2))
    m = 40
    t = rng.uniform(0.0, 2.0, m)
    positions = _values(rng, (m, 3, 2))
    positions[1] = reference  # displacements of exactly zero
    energies = {k: _values(rng, (m,)) for k in extra}
    one = SensorLog(tmp_path / "one.csv", names, extra)
    for j in range(m):
        one.add(float(t[j]), positions[j], reference, {k: float(energies[k][j]) for k in extra})
    one.flush()
    block = SensorLog(tmp_path / "block.csv", names, extra)
    rows = block.format_rows(t.tolist(), positions, reference, {k: v.tolist() for k, v in energies.items()})
    block.hold(rows[:7])
    block.flush()
    block.hold(rows[7:9])
    block.discard()  # dropped, never written
    block.hold(rows[7:])
    block.flush()
    assert block.format_rows([], np.zeros((0, 3, 2)), reference) == []
    assert block.rows == one.rows == m
    one.close()
    block.close()
    assert (tmp_path / "block.csv").read_bytes() == (tmp_path / "one.csv").read_bytes()


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16, 31, 64, 101, 390, 1025, 3001])
def test_a_stack_of_row_times_column_products_is_the_dot_of_each_row(n):
    """``matmul`` of ``(m, 1, n) @ (m, n, 1)`` is the vector dot of each pair (NumPy's
    ``scalar_out`` case), the function ``v @ w`` runs: the same sums."""
    rng = np.random.default_rng(n)
    a, b = rng.normal(size=(9, n)), rng.normal(size=(9, n)) * 1e3
    stacked = np.matmul(a[:, None, :], b[:, :, None])[:, 0, 0].tolist()
    assert stacked == [float(x @ y) for x, y in zip(a, b)]
    g = rng.normal(size=n)
    assert np.matmul(g[None, None, :], b[:, :, None])[:, 0, 0].tolist() == [float(g @ y) for y in b]


@pytest.mark.parametrize("elements", [8, 64])
def test_the_energies_of_many_states_are_each_states_own(elements):
    from bezbeam.study.simulate import prepare

    setup = prepare(read_scenario(PENDULUM).with_overrides(elements=elements))
    problem, engine = setup.problem, setup.stepper
    rng = np.random.default_rng(elements)
    qs = problem.q0[None] + 1e-2 * rng.normal(size=(13, problem.ndof))
    vs = rng.normal(size=(13, problem.ndof))
    block = problem.energies_of(qs, vs, engine.strain_energies)
    M, g = problem.M, problem.gravity_force
    for q, v, e in zip(qs, vs, block):
        assert e["kinetic"] == 0.5 * float(v @ np.asarray(M @ v))
        assert e["gravitational"] == -float(g @ (q - problem.q0))
        assert e["strain"] == engine.strain_energy(q)  # the kernel of one state
        assert e["total"] == e["kinetic"] + e["gravitational"] + e["strain"]
    assert [e["kinetic"] for e in problem.energies_of(qs)] == [0.0] * 13


def test_the_director_shrink_of_many_states_is_each_states_to_round_off():
    from bezbeam.study.simulate import prepare

    problem = prepare(read_scenario(PENDULUM).with_overrides(elements=16)).problem
    qs = problem.q0[None] + 0.2 * np.random.default_rng(5).normal(size=(11, problem.ndof))
    many = problem.mesh.director_shrink(qs)
    assert many.shape == (11, 16)
    np.testing.assert_allclose(many, [problem.mesh.director_shrink(q) for q in qs], rtol=1e-14)


def test_the_bend_watch_screens_a_block_and_decides_on_the_state_itself(tmp_path, monkeypatch):
    """A limit right at the shrink of some state: the block's screening passes it on and
    the warning names the first output step whose own shrink is below the limit, as the
    watch of one state at a time does."""
    import bezbeam.solver.mesh as mesh
    from bezbeam.study.simulate import _BendWatch, prepare

    setup = prepare(read_scenario(PENDULUM).with_overrides(elements=16))
    problem = setup.problem
    qs = problem.q0[None] + 0.3 * np.random.default_rng(8).normal(size=(6, problem.ndof))
    least = [float(problem.mesh.director_shrink(q).min()) for q in qs]
    limit = sorted(least)[2]  # two states below it, the others at or above
    monkeypatch.setattr(mesh, "DIRECTOR_SHRINK_LIMIT", limit)

    one, many = SimpleNamespace(warnings=[]), SimpleNamespace(warnings=[])
    watch_one, watch_many = _BendWatch(problem, one, "t"), _BendWatch(problem, many, "t")  # type: ignore[arg-type]
    for j, q in enumerate(qs):
        watch_one(float(j), q)
    rows = list(range(len(qs)))
    flagged = watch_many.candidates(qs, rows)
    assert set(flagged) >= {j for j in rows if least[j] < limit}
    for j in flagged:
        watch_many(float(j), qs[j])
    assert len(one.warnings) == 1 and many.warnings == one.warnings


def test_a_run_with_and_without_a_direct_sink_writes_the_same_sensor_rows(tmp_path):
    """With the VTK series (a sink that takes the states one at a time) the recorder and
    the counts go state by state; without, a segment at a time: the same files."""
    for out, flags in (("a", ["--no-vtk"]), ("b", [])):
        main(["run", str(PENDULUM), "--t-end", "0.05", "-q", "--no-plot", *flags, "-o", str(tmp_path / out)])
    rows = (tmp_path / "a" / "sensors.csv").read_bytes()
    assert rows == (tmp_path / "b" / "sensors.csv").read_bytes()
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("a", "b"))
    for s in (a, b):
        s.pop("wall_time_s")
    assert a == b and a["steps"] == 50 and len(rows.splitlines()) == 52
