"""The compiled engine (numba) against the NumPy engine, finite differences and dense
linear algebra.

The kernels reimplement the structural model point by point, so every check here is
against the independent NumPy implementation (element forces, tangents, whole
trajectories), against central differences of the kernel's own force (its tangent), or
against dense ``numpy.linalg`` (the banded factorisation).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from bezbeam.io.scenario import read_scenario
from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.constraints import LinearConstraint
from bezbeam.solver.dynamics import AlphaParameters, generalized_alpha, make_engine
from bezbeam.solver.dynamics.compiled import cache_dir, kernels, layout
from bezbeam.solver.dynamics.compiled.model import CompiledModel
from bezbeam.solver.loads import Gravity, PointLoad, Ramp
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.section import Material, Section
from bezbeam.study.build import build_problem
from conftest import quarter_circle_chain

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"
SECTION = Section.rectangle(0.02, 0.05, Material(2.0e9, 0.3, 1200.0))


def arch(element="bezier", continuity="C1", options=None, supports=None, loads=None, elements=6):
    ref = mesh_chain(quarter_circle_chain(1.0, 2), elements=elements, continuity=continuity)
    return Problem(
        ref,
        element,
        SECTION,
        "structural",
        options or {},
        supports if supports is not None else [Support(0, "clamp")],
        loads or [],
    )


def perturbed(problem, rng, size=0.05):
    return problem.q0 + size * rng.standard_normal(problem.ndof)


def to_vectors(problem, f_np, K_np):
    """NumPy element force/tangent (control-point basis) in the element vectors."""
    _, G = layout.element_vectors(problem.mesh)
    T = np.einsum("ekj,cd->ekcjd", G, np.eye(2)).reshape(-1, 12, 12)  # d points / d vectors
    f = np.einsum("eki,ek->ei", T, f_np)
    K = np.einsum("eki,ekl,elj->eij", T, K_np, T)
    return f, K


CASES = [
    ("bezier", "C1", {}),
    ("ancf", "C1", {}),
    ("bezier", "C0", {}),
    ("bezier", "C1", {"membrane_correction": False}),
    ("ancf", "C1", {"penalty": 10.0}),
    ("bezier", "C1", {"axial_strain": "gauss"}),
    ("ancf", "C1", {"hourglass": 1e-3, "membrane_correction": False}),
]


@pytest.mark.parametrize(("element", "continuity", "options"), CASES)
def test_element_forces_equal_numpy_model(element, continuity, options, rng):
    pr = arch(element, continuity, options)
    fast = CompiledModel(pr.mesh, pr.model)
    for q in (pr.q0, perturbed(pr, rng), perturbed(pr, rng, 0.3)):
        ref = pr.model.element_forces(pr.mesh.element_dofs(q))
        f_ref, K_ref = to_vectors(pr, ref.force, ref.tangent)
        energy, f, K = fast.forces(q)
        scale_f, scale_K = np.abs(f_ref).max(), np.abs(K_ref).max()
        floor = 1e-14 * scale_K * np.abs(q).max()  # round-off of a force (e.g. at rest)
        assert energy == pytest.approx(ref.energy, rel=1e-12, abs=floor * np.abs(q).max())
        assert np.abs(f - f_ref).max() <= 1e-11 * scale_f + floor
        assert np.abs(K - K_ref).max() <= 1e-11 * scale_K
        assert np.array_equal(K, np.swapaxes(K, 1, 2))


def test_tangent_is_derivative_of_force(rng):
    pr = arch("ancf")
    fast = CompiledModel(pr.mesh, pr.model)
    q = perturbed(pr, rng, 0.2)
    _, _, K = fast.forces(q)
    dofs = fast.dofs.reshape(-1, 12)
    worst = 0.0
    for e in (0, 3, 5):
        for j in range(12):
            h = 1e-6
            qp, qm = q.copy(), q.copy()
            qp[dofs[e, j]] += h
            qm[dofs[e, j]] -= h
            fd = (fast.forces(qp, False)[1][e] - fast.forces(qm, False)[1][e]) / (2 * h)
            worst = max(worst, np.abs(fd - K[e, :, j]).max() / np.abs(K[e]).max())
    print(f"\ncompiled tangent vs central differences: {worst:.1e}")
    assert worst < 1e-6


def test_banded_ldl_matches_dense(rng):
    k = kernels
    n, b = 40, 5
    A = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - b), i + 1):
            A[i, j] = A[j, i] = rng.standard_normal()
    A += np.diag(np.abs(A).sum(axis=1) + 1.0)
    A[3, 3] -= 2 * A[3, 3]  # indefinite: LDL^T without pivoting still works
    band = np.zeros((n, b + 1))
    for j in range(n):
        for d in range(min(b + 1, n - j)):
            band[j, d] = A[j + d, j]
    assert k.ldl_band(band)
    r = rng.standard_normal(n)
    x = np.empty(n)
    k.ldl_solve(band, r, x)
    np.testing.assert_allclose(x, np.linalg.solve(A, r), rtol=1e-12, atol=1e-12)
    singular = np.zeros((4, 2))
    assert not k.ldl_band(singular)


def pendulum(element="bezier", elements=8):
    return build_problem(read_scenario(PENDULUM).with_overrides(element=element, elements=elements))


def run(problem, engine, t_end=0.2, dt=1e-3, **kw):
    return list(generalized_alpha(problem, t_end, dt, rho_inf=0.8, engine=engine, **kw))


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_pendulum_trajectory_equals_numpy_engine(element):
    pr = pendulum(element)
    a, b = run(pr, "compiled"), run(pr, "numpy")
    assert [s.iterations for s in a] == [s.iterations for s in b]
    dq = max(np.abs(x.q - y.q).max() for x, y in zip(a, b))
    dv = max(np.abs(x.v - y.v).max() for x, y in zip(a, b))
    print(f"\n{element}: compiled vs NumPy over {len(a) - 1} steps: |dq| {dq:.1e} m, |dv| {dv:.1e} m/s")
    assert dq < 1e-10 and dv < 1e-8


def test_curved_clamped_arch_with_ramped_force_equals_numpy_engine():
    """C0 Bézier arch, clamped, gravity and a ramped point force: a prescribed support
    value, a time function and a curved reference all go through the compiled step."""
    loads = [Gravity((0.0, -9.81)), PointLoad(-1, (-50.0, -20.0), 0.0, Ramp(0.05))]
    pr = arch("bezier", "C0", loads=loads, supports=[Support(0, "clamp"), Support(-1, "pin")])
    pr_free = arch("bezier", "C0", loads=loads, supports=[Support(0, "clamp")])
    for p in (pr, pr_free):
        assert make_engine(p).name == "compiled"
        a, b = run(p, "compiled", 0.05, 5e-4), run(p, "numpy", 0.05, 5e-4)
        assert [s.iterations for s in a] == [s.iterations for s in b]
        moved = np.abs(a[-1].q - p.q0).max()
        assert moved > 1e-4
        assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-10 * max(moved, 1.0)


def end_moment_cantilever(element="bezier", continuity="C1", elements=8):
    """A clamped cantilever rolled up by an end moment ramped to 2 pi EI/L (a circle)."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=elements, continuity=continuity)
    EI = SECTION.EI
    load = [PointLoad(-1, (0.0, 0.0), 2 * np.pi * EI, Ramp(0.05)), Gravity((0.0, -9.81))]
    return Problem(ref, element, SECTION, "structural", {}, [Support(0, "clamp")], load)


@pytest.mark.parametrize(("element", "continuity"), [("bezier", "C1"), ("ancf", "C1"), ("bezier", "C0")])
def test_end_moment_roll_up_equals_numpy_engine(element, continuity):
    """A point moment (configuration-dependent force and load stiffness in the Newton
    iteration) on the compiled engine: the same states and Newton iterations."""
    pr = end_moment_cantilever(element, continuity)
    assert make_engine(pr).name == "compiled"
    a, b = run(pr, "compiled", 0.05, 1e-3), run(pr, "numpy", 0.05, 1e-3)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    moved = np.abs(a[-1].q - pr.q0).max()
    dq = max(np.abs(x.q - y.q).max() for x, y in zip(a, b))
    print(f"\nend moment, {element} {continuity}: moved {moved:.2f} m, compiled vs NumPy |dq| {dq:.1e} m")
    assert moved > 0.1
    assert dq < 1e-10 * max(moved, 1.0)


SPAGHETTI = Path(__file__).resolve().parents[1] / "samples" / "spaghetti.toml"


def test_flying_spaghetti_equals_numpy_engine():
    """samples/spaghetti.toml shortened: a free beam pushed and turned at one end (force
    and torque, a table time function), modified Newton with its refactorisations."""
    pr = build_problem(read_scenario(SPAGHETTI).with_overrides(elements=8))
    assert make_engine(pr).name == "compiled"
    a, b = run(pr, "compiled", 0.3, 0.01), run(pr, "numpy", 0.3, 0.01)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    moved = np.abs(a[-1].q - pr.q0).max()
    dq = max(np.abs(x.q - y.q).max() for x, y in zip(a, b))
    print(f"\nspaghetti: moved {moved:.2f} m, compiled vs NumPy |dq| {dq:.1e} m")
    assert moved > 1e-2
    assert dq < 1e-10 * max(moved, 1.0)


def test_moment_kernel_tangent_is_derivative_of_its_force(rng):
    """The compiled moment force on the free coordinates and, in the band, its load
    stiffness: ``band -= c df/du`` against central differences of the force."""
    ref = mesh_chain(chain_from_line([0.0, 0.0], [1.0, 0.0]), elements=3, continuity="C0")
    loads = [
        PointLoad(-1, (1.0, 0.0), 2.0 * SECTION.EI, Ramp(2.0)),
        PointLoad(1, (0.0, 0.0), -0.7 * SECTION.EI),
    ]
    pr = Problem(ref, "bezier", SECTION, "structural", {}, [Support(0, "clamp")], loads)
    engine = make_engine(pr, "compiled")
    moments, n = engine.moments, engine.n_free
    values = engine.torques(1.0)
    u = rng.standard_normal(n) * 0.05
    up = np.empty(n)
    up[engine.expansion.pos] = pr.elimination.reduce(pr.q0) + u

    def force(x):
        g = np.zeros(n)
        kernels.moment_loads(x, moments, values, False, 1.0, g, np.zeros((n, engine.bandwidth + 1)))
        return g

    band = np.zeros((n, engine.bandwidth + 1))
    kernels.moment_loads(up, moments, values, True, 2.0, np.zeros(n), band)
    K = np.zeros((n, n))
    for j in range(n):
        for k in range(band.shape[1]):
            if j + k < n:
                K[j + k, j] = K[j, j + k] = -band[j, k] / 2.0
    eps = 1e-6
    fd = np.stack([(force(up + eps * e) - force(up - eps * e)) / (2 * eps) for e in np.eye(n)], axis=1)
    assert np.abs(fd).max() > 1e-3
    np.testing.assert_allclose(K, fd, atol=1e-6 * np.abs(fd).max())
    # and the force is the NumPy engine's: Z^T f(q) of the moments alone
    q = pr.elimination.expand(up[engine.expansion.pos])
    f, _ = pr.loads.force(q, 1.0)
    f_moments = f - sum((time(1.0) * vec for vec, time in pr.loads.applied), np.zeros(pr.ndof))
    np.testing.assert_allclose(force(up)[engine.expansion.pos], pr.elimination.Z.T @ f_moments, atol=1e-12)


def test_halving_on_the_compiled_engine():
    """Too few Newton iterations: steps are halved the same way on both engines."""
    pr = pendulum("bezier", 4)
    a, b = run(pr, "compiled", 0.1, 5e-3, max_iter=3), run(pr, "numpy", 0.1, 5e-3, max_iter=3)
    assert any(s.iterations > 3 for s in a)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-10


def runs_and_single_steps(pr, t_end, dt, run_steps=64, **kw):
    """The compiled engine's states with the integrator's runs of ``run_steps`` steps a
    call, and with one call a step (``run_steps = 1``: Newton's starting guess and the
    halving then come from the integrator itself)."""
    out = []
    for steps in (run_steps, 1):
        engine = make_engine(pr, "compiled", AlphaParameters.from_rho(0.8))
        engine.run_steps = steps
        out.append(list(generalized_alpha(pr, t_end, dt, rho_inf=0.8, engine=engine, **kw)))
    return out


@pytest.mark.parametrize("run_steps", [3, 64])
def test_runs_of_steps_equal_one_call_a_step(run_steps):
    """Several steps a kernel call give the states of one call a step, bit for bit: the
    spaghetti (its load switched off inside a run), and the pendulum with max_iter = 3,
    whose failed steps fall inside runs and are halved from the last converged state."""
    spaghetti = build_problem(read_scenario(SPAGHETTI).with_overrides(elements=8))
    cases = [(spaghetti, 3.0, 0.01, {}), (pendulum("bezier", 4), 0.1, 5e-3, {"max_iter": 3})]
    for pr, t_end, dt, kw in cases:
        a, b = runs_and_single_steps(pr, t_end, dt, run_steps, **kw)
        assert len(a) == len(b) == round(t_end / dt) + 1
        assert [(s.t, s.step, s.h, s.iterations) for s in a] == [(s.t, s.step, s.h, s.iterations) for s in b]
        for x, y in zip(a, b):
            assert np.array_equal(x.q, y.q) and np.array_equal(x.v, y.v) and np.array_equal(x.qdd, y.qdd)
    assert any(s.iterations > 3 for s in a)  # halved steps in the pendulum's


def test_states_of_a_run_stay_valid():
    """The states of one run are views of its arrays: the next run writes new ones."""
    pr = pendulum("bezier", 4)
    engine = make_engine(pr, "compiled", AlphaParameters.from_rho(0.8))
    engine.run_steps = 4
    kept = [(s.q, s.q.copy()) for s in generalized_alpha(pr, 0.05, 1e-3, rho_inf=0.8, engine=engine)]
    assert all(np.array_equal(q, copy) for q, copy in kept)
    assert len({id(q) for q, _ in kept}) == len(kept)


def test_reduced_force_and_energy_match_problem(rng):
    pr = pendulum("ancf")
    stepper = make_engine(pr, "compiled", AlphaParameters(0.1, 0.4, 0.8, 0.4))
    u = pr.elimination.reduce(perturbed(pr, rng, 0.01))
    energy, g = stepper.internal(u)
    e_ref, Q, _ = pr.internal(pr.elimination.expand(u), tangent=False)
    np.testing.assert_allclose(g, -(pr.elimination.Z.T @ Q), rtol=1e-11, atol=1e-11 * np.abs(Q).max())
    assert energy == pytest.approx(e_ref, rel=1e-12)
    strain = CompiledModel(pr.mesh, pr.model).energy
    q = pr.elimination.expand(u)
    assert pr.energies(q, strain=strain)["strain"] == pytest.approx(pr.energies(q)["strain"], rel=1e-12)


def unsupported_problems():
    base = read_scenario(PENDULUM).with_overrides(elements=4)
    pr = build_problem(base)
    return [
        (build_problem(base.with_overrides(elastic="continuum")), "continuum"),
        (arch(options={"curvature": "gauss"}), "gauss"),
        (arch(options={"axial_stabilization": 1.0, "axial_strain": "gauss"}), "axial_stabilization"),
    ], pr


def test_unsupported_problems_fall_back_with_a_reason():
    problems, pr = unsupported_problems()
    moment = Problem(
        pr.reference, "bezier", pr.section, "structural", {}, [], [PointLoad(-1, (0.0, 0.0), 1.0)]
    )
    assert layout.unsupported(moment) is None and make_engine(moment).name == "compiled"
    for pr, words in problems:
        chosen = make_engine(pr, "auto")
        engine, why = chosen.name, chosen.note
        assert engine == "numpy" and words in why
        with pytest.raises(ValueError, match="compiled engine cannot run"):
            make_engine(pr, "compiled")
    with pytest.raises(ValueError, match="unknown engine"):
        make_engine(pendulum(), "fortran")
    chosen = make_engine(pendulum(), "numpy")
    assert (chosen.name, chosen.note) == ("numpy", None)


def test_too_wide_a_band_falls_back(monkeypatch):
    monkeypatch.setattr(layout, "MAX_BANDWIDTH", 5)
    chosen = make_engine(pendulum(), "auto")
    engine, why = chosen.name, chosen.note
    assert engine == "numpy" and "half-bandwidth 11 (> 5)" in why


FRAME = Path(__file__).resolve().parents[1] / "samples" / "frame_svg.toml"


def test_l_frame_with_rigid_joint_equals_numpy_engine():
    """Two beams joined rigidly at a corner (the SVG sample): the elimination couples the
    beams' end coordinates and the free coordinates are renumbered for the band."""
    sc = read_scenario(FRAME).with_overrides(analysis="dynamic", elements=8)
    pr = build_problem(sc)
    stepper = make_engine(pr, "compiled", AlphaParameters(0.1, 0.4, 0.8, 0.4))
    print(f"\nL-frame: {pr.elimination.n_free} free coordinates, half-bandwidth {stepper.bandwidth}")
    assert stepper.bandwidth < 2 * 12  # at most two beams' bands side by side
    a, b = run(pr, "compiled", 0.01, 1e-3), run(pr, "numpy", 0.01, 1e-3)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    moved = np.abs(a[-1].q - pr.q0).max()
    assert moved > 1e-6
    assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-9 * moved


def test_l_frame_with_driven_supports_and_a_moment_equals_numpy_engine():
    """The L-frame with its supports driven (one turned and moved, the other a slider
    whose line moves), a point moment and gravity: the drives' h(t) in the element map,
    the expansion and the moments' directors, and the force -Z^T M h'', on the compiled
    engine as on the NumPy one."""
    from bezbeam.solver.drives import Motion

    @dataclass(frozen=True)
    class Sine:
        frequency: float
        amplitude: float

        def derivatives(self, t):
            w = 2 * np.pi * self.frequency
            a = self.amplitude
            return a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)

    sc = read_scenario(FRAME).with_overrides(analysis="dynamic", elements=8)
    base = build_problem(sc)
    first, second = base.supports[0].node, base.supports[-1].node
    motion = Motion(Sine(3.0, 0.01), None, Sine(2.0, 0.05))
    supports = [
        Support(first, "clamp", motion),
        Support(second, "slider", Motion(y=Sine(4.0, 0.005)), (1.0, 1.0)),
    ]
    loads = [Gravity((0.0, -9.81)), PointLoad(base.joints[0][0], (0.0, 0.0), 50.0, Ramp(0.01))]
    pr = Problem(
        base.reference, "bezier", base.section, "structural", {}, supports, loads, joints=base.joints
    )
    assert make_engine(pr).name == "compiled"
    a, b = run(pr, "compiled", 0.02, 1e-3), run(pr, "numpy", 0.02, 1e-3)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    moved = np.abs(a[-1].q - pr.q0).max()
    assert moved > 1e-4
    assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-10 * max(moved, 1.0)
    assert max(np.abs(x.v - y.v).max() for x, y in zip(a, b)) < 1e-7


def test_general_linear_constraint_equals_numpy_engine():
    """x = y at the free end of the pendulum (a constraint coupling two coordinates)."""
    base = pendulum("bezier", 4)
    tip = base.mesh.node_dofs(-1, ("position",))
    c = LinearConstraint((int(tip[0]), int(tip[1])), (1.0, -1.0), float(base.q0[tip[0]] - base.q0[tip[1]]))
    pr = Problem(
        base.reference,
        "bezier",
        base.section,
        "structural",
        {},
        [Support(0, "pin")],
        [Gravity((0.0, -9.81))],
        constraints=[c],
    )
    assert make_engine(pr).name == "compiled"
    a, b = run(pr, "compiled", 0.05), run(pr, "numpy", 0.05)
    assert [s.iterations for s in a] == [s.iterations for s in b]
    assert max(np.abs(x.q - y.q).max() for x, y in zip(a, b)) < 1e-10
    q = a[-1].q
    assert abs((q[tip[0]] - q[tip[1]]) - (base.q0[tip[0]] - base.q0[tip[1]])) < 1e-12


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("BEZBEAM_CACHE_DIR", str(tmp_path))
    assert cache_dir() == tmp_path / "numba"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "x"))
    assert cache_dir() == tmp_path / "x"


def test_static_run_does_not_load_numba(tmp_path):
    """The kernels are for the time integrator: a static run never imports numba."""
    import subprocess
    import sys

    arch_toml = Path(__file__).resolve().parents[1] / "samples" / "arch.toml"
    code = (
        "import sys; from bezbeam.cli import main;"
        f" status = main(['run', {str(arch_toml)!r}, '-q', '--no-vtk', '-o', {str(tmp_path / 'out')!r}]);"
        " assert status == 0 and 'numba' not in sys.modules, 'numba imported'"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)


def _bandwidth(problem: Problem, perm: np.ndarray) -> int:
    """Half-bandwidth of the iteration matrix's pattern in the numbering ``perm``, the
    pattern built afresh: element couplings, mass and the bodies' couplings."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    dofs = layout.element_dofs(layout.element_vectors(problem.mesh)[0]).reshape(problem.mesh.n_elements, 12)
    Z = problem.elimination.Z.tocsr()
    pattern = abs(problem.M_free).tocsr()
    for d in dofs:
        Ze = abs(Z[d])
        pattern = pattern + (Ze.T @ sp.csr_matrix(np.ones((12, 12))) @ Ze)
    for extra in layout.body_couplings(problem):
        pattern = pattern + abs(extra)
    if perm is None:
        perm = np.asarray(reverse_cuthill_mckee(pattern.tocsr(), symmetric_mode=True))
    c = pattern.tocsr()[perm][:, perm].tocoo()
    return int(np.abs(c.row - c.col).max(initial=0))


@pytest.mark.parametrize("sample", ["pendulum", "frame_svg", "slider_crank"])
def test_band_layout_takes_the_narrower_numbering(sample):
    """The numbering as it is, unless reversed Cuthill-McKee is narrower (skipped only at
    the bandwidth's lower bound, where it cannot be)."""
    problem = build_problem(read_scenario(Path(__file__).resolve().parents[1] / "samples" / f"{sample}.toml"))
    found = layout.band_layout(problem, layout.element_vectors(problem.mesh)[0])
    identity = np.arange(problem.elimination.n_free)
    widths = _bandwidth(problem, identity), _bandwidth(problem, None)
    assert found.width == min(widths)
    assert np.array_equal(found.perm, identity) == (widths[0] <= widths[1])


def test_positions_of_several_sensors_equal_each_operator_bit_for_bit(rng):
    problem = pendulum()
    sensors = [problem.sensor("a", "end"), problem.sensor("b", "start"), problem.sensor("c", (0.5, 0.0))]
    q = problem.q0 + 0.1 * rng.normal(size=problem.q0.size)
    each = np.array([problem.mesh.point_operator(s.element, s.xi) @ q[: problem.mesh.ndof] for s in sensors])
    assert np.array_equal(problem.positions(q, sensors), each)
    assert problem.positions(q, []).shape == (0, 2)
