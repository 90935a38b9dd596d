"""The solve loop's work on blocks of states (an engine run's steps at once): sensor
positions, energies and strain energies of a matrix of states are those of one state at
a time bit for bit (each computed here by the per-state formula), the blocks are the
integrator's states, and ``sensors.csv``'s held rows are the rows written one by one."""

from pathlib import Path

import numpy as np
import pytest

from bezbeam.io.results import SensorLog
from bezbeam.io.scenario import read_scenario
from bezbeam.solver.dynamics import generalized_alpha, generalized_alpha_blocks
from bezbeam.study.simulate import prepare

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def _setup(name: str, **overrides):
    scenario = read_scenario(SAMPLES / name).with_overrides(vtk=False, plot=False, **overrides)
    return prepare(scenario)


def _run(setup, t_end: float):
    sc = setup.scenario
    return list(
        generalized_alpha_blocks(setup.problem, t_end, sc.dt, sc.rho_inf, v0=setup.v0, engine=setup.stepper)
    )


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("pendulum.toml", {"elements": 8}),
        ("pendulum.toml", {"elements": 8, "engine": "numpy"}),
        ("pendulum_ancf.toml", {}),
        ("four_bar.toml", {}),
        ("spinup.toml", {}),
    ],
)
def test_a_blocks_positions_and_energies_are_each_states_bit_for_bit(name, overrides):
    setup = _setup(name, **overrides)
    problem, engine = setup.problem, setup.stepper
    blocks = _run(setup, 40 * setup.scenario.dt)
    assert max(len(b) for b in blocks) > 1 or engine.name == "numpy"
    M, g, q0 = problem.M, problem.gravity_force, problem.q0
    ndof = problem.mesh.ndof
    operator = problem._operators_of.get(tuple((s.element, s.xi) for s in problem.sensors))
    for block in blocks:
        qs, vs = block.q, block.v
        positions = problem.positions_of(qs, problem.sensors)
        energies = problem.energies_of(qs, vs, engine.strain_energies)
        strains = engine.strain_energies(qs)
        if operator is None:
            operator = problem._operators_of[tuple((s.element, s.xi) for s in problem.sensors)]
        for j, state in enumerate(block):
            assert state.q is qs[j] or np.array_equal(state.q, qs[j])
            assert np.array_equal(state.v, vs[j])
            one = (operator @ state.q[:ndof]).reshape(-1, 2)
            assert positions[j].tobytes() == one.tobytes()
            assert positions[j].tobytes() == problem.positions(state.q, problem.sensors).tobytes()
            strain = engine.strain_energy(state.q)
            kinetic = 0.5 * float(state.v @ (M @ state.v))
            gravity = -float(g @ (state.q - q0))
            assert strains[j] == strain
            expected = {
                "kinetic": kinetic,
                "gravitational": gravity,
                "strain": strain,
                "total": kinetic + gravity + strain,
            }
            assert energies[j] == expected
            assert problem.energies(state.q, state.v, engine.strain_energy) == expected
    # without the engine: the problem's own strain energy
    block = blocks[-1]
    energies = problem.energies_of(block.q, block.v)
    for j, state in enumerate(block):
        assert energies[j]["strain"] == float(problem.internal(state.q, tangent=False)[0])


def test_the_blocks_are_the_integrators_states():
    setup = _setup("pendulum.toml", elements=4)
    sc, problem = setup.scenario, setup.problem
    blocks = _run(setup, 0.2)
    assert len(blocks[0]) == 1 and blocks[0].states[0].step == 0
    assert len(blocks) > 2 and max(len(b) for b in blocks) == setup.stepper.run_steps
    flat = [s for b in blocks for s in b]
    states = list(generalized_alpha(problem, 0.2, sc.dt, sc.rho_inf, engine=setup.stepper))
    assert [s.step for s in flat] == [s.step for s in states] == list(range(201))
    for a, b in zip(flat, states):
        assert a.t == b.t and a.iterations == b.iterations
        assert a.q.tobytes() == b.q.tobytes() and a.v.tobytes() == b.v.tobytes()


def test_held_rows_are_the_rows_written_one_by_one(tmp_path):
    rng = np.random.default_rng(3)
    reference = rng.normal(size=(2, 2))
    names, extra = ["a", "b"], ("kinetic", "total")
    one, held = SensorLog(tmp_path / "one.csv", names, extra), SensorLog(tmp_path / "held.csv", names, extra)
    expected = ["t,a_x,a_y,a_ux,a_uy,b_x,b_y,b_ux,b_uy,kinetic,total"]
    for i in range(7):
        t, p = float(i) * 1e-3, rng.normal(size=(2, 2)) * 10.0 ** rng.integers(-20, 20, size=(2, 1))
        values = {"kinetic": float(rng.normal()), "total": float(rng.normal())}
        one.write(t, p, reference, values)
        held.add(t, p, reference, values)
        if i % 3 == 2:
            held.flush()
        # a row by the formula of one coordinate at a time (NumPy scalars)
        row = [repr(float(t))]
        for x, x0 in zip(p, reference):
            row += [repr(float(v)) for v in (x[0], x[1], x[0] - x0[0], x[1] - x0[1])]
        expected.append(",".join(row + [repr(values[k]) for k in extra]))
    held.flush()
    held.add(1.0, reference, reference, {"kinetic": 0.0, "total": 0.0})
    held.discard()  # dropped, never written
    held.flush()
    assert held.rows == one.rows == 7
    one.close()
    held.close()
    assert (tmp_path / "held.csv").read_bytes() == (tmp_path / "one.csv").read_bytes()
    assert (tmp_path / "one.csv").read_bytes() == ("\r\n".join(expected) + "\r\n").encode()


class _SingleSteps:
    """The engine without its runs: every step by ``step``, every state built one by one
    (``record``) as an eager block of its own."""

    def __init__(self, engine) -> None:
        self._engine = engine

    run = None

    def __getattr__(self, name):
        return getattr(self._engine, name)


def _fields(state):
    """A state's fields with their types (arrays: dtype, shape, contiguity)."""
    out = []
    for x in state:
        if isinstance(x, np.ndarray):
            out.append((np.ndarray, x.dtype, x.shape, x.flags.c_contiguous, x.tobytes()))
        else:
            out.append((type(x), x))
    return out


@pytest.mark.parametrize("name", ["pendulum.toml", "pendulum_ancf.toml"])
def test_a_blocks_lazy_states_are_the_eager_ones(name):
    """A block of an engine run (no rigid bodies) holds columns and makes its states when
    asked: the same values and types (Python floats and ints, array rows) as the states
    built one at a time by the integrator's single steps; its columns are the states'."""
    setup = _setup(name, elements=4)
    sc, problem = setup.scenario, setup.problem
    t_end = 30 * sc.dt
    lazy = _run(setup, t_end)
    runs = [b for b in lazy if len(b) > 1]
    assert runs and all(b._states is None for b in runs)  # nothing made yet
    eager = list(
        generalized_alpha_blocks(problem, t_end, sc.dt, sc.rho_inf, engine=_SingleSteps(setup.stepper))
    )
    assert all(len(b) == 1 and b._states is not None for b in eager)
    states = [s for b in lazy for s in b]
    assert len(states) == len(eager) == 31
    for state, block in zip(states, eager):
        assert _fields(state) == _fields(block.states[0])
    for block in lazy:
        assert block.t == [s.t for s in block] and block.step == [s.step for s in block]
        assert block.iterations == [s.iterations for s in block] and block.h == [s.h for s in block]
        assert block.constraint_error == [s.constraint_error for s in block]
        for j, state in enumerate(block):
            assert np.shares_memory(state.q, block.q[j]) or len(block) == 1
            for a, b in ((state.q, block.q[j]), (state.v, block.v[j]), (state.qdd, block.qdd[j])):
                assert a.tobytes() == b.tobytes()


def test_a_run_without_state_sinks_makes_no_states(monkeypatch, tmp_path):
    """``sensors.csv``, the VTK series and the arrays take a block's columns: only the
    single-step blocks (here the initial state's) hold state objects."""
    import bezbeam.solver.dynamics.integrator as integrator
    from bezbeam.study.run import run

    made = []

    class Counted(integrator.DynamicState):
        __slots__ = ()

        def __new__(cls, *args):
            made.append(args[5])
            return super().__new__(cls, *args)

    monkeypatch.setattr(integrator, "DynamicState", Counted)
    scenario = read_scenario(SAMPLES / "pendulum.toml").with_overrides(elements=4, t_end=0.2, plot=False)
    result = run(scenario, tmp_path / "out")
    assert result.status == "ok" and result.summary["steps"] == 200
    assert made == [0]
