"""Static solutions against analytic and literature values.

Reference values are those of DESIGN.md ("References for the tests"). Run with
``-s`` to see the measured numbers.
"""

from functools import cache

import numpy as np
import pytest

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.loads import PointLoad
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.section import Material, Section
from bezbeam.solver.static import solve_static
from conftest import quarter_circle_chain

E, NU, RHO = 2.1e11, 0.3, 7800.0
MATERIAL = Material(E, NU, RHO)
L = 1.0


def cantilever(elements, section, loads, element="bezier", model="structural", options=None):
    ref = mesh_chain(chain_from_line([0.0, 0.0], [L, 0.0]), elements=elements)
    return Problem(ref, element, section, model, options or {}, [Support(0, "clamp")], loads)


def tip(pr, q):
    return pr.positions(q, [pr.sensor("end", "end")])[0]


def solve(pr, steps):
    states = list(solve_static(pr, steps=steps))
    assert states[-1].factor == pytest.approx(1.0)
    return states[-1].q


# --- Bézier and ANCF: one space, one solution ---------------------------------------


@pytest.mark.parametrize("model", ["structural", "continuum"])
def test_bezier_and_ancf_give_the_same_static_solution(model):
    section = Section.rectangle(0.05, 0.02, MATERIAL)
    EI = section.EI
    n = 6
    out = {}
    for element in ("bezier", "ancf"):
        ref = mesh_chain(quarter_circle_chain(1.0, 2), elements=n)
        pr = Problem(
            ref,
            element,
            section,
            model,
            {},
            [Support(0, "clamp")],
            [PointLoad(n, (-2.0 * EI, -1.0 * EI))],
        )
        q = solve(pr, 4)
        out[element] = (tip(pr, q), pr.mesh.nets(q), pr.mesh.nets(pr.q0))
    (tb, nb, n0), (ta, na, _) = out["bezier"], out["ancf"]
    displacement = np.abs(nb - n0).max()
    print(
        f"\n{model}: tip {tb}, max net displacement {displacement:.3f}, "
        f"tip diff {np.linalg.norm(tb - ta):.2e}, net diff {np.abs(nb - na).max():.2e}"
    )
    assert displacement > 0.3  # properly nonlinear
    assert np.linalg.norm(tb - ta) < 1e-9 * np.linalg.norm(tb - n0[-1, 5])
    assert np.abs(nb - na).max() < 1e-9 * displacement


# --- Mattiasson (1981): cantilever under a dead tip load --------------------------------

MATTIASSON = {1: (0.05643, 0.30172), 2: (0.16064, 0.49346), 5: (0.38763, 0.71379), 10: (0.55500, 0.81061)}
MATTIASSON_SECTION = Section.rectangle(0.01, 0.01, MATERIAL)  # L/h = 100


@cache
def mattiasson(lam, elements):
    """``(u/L, w/L)`` of the tip under ``P = lam EI/L^2`` normal to the axis."""
    EI = MATTIASSON_SECTION.EI
    pr = cantilever(elements, MATTIASSON_SECTION, [PointLoad(elements, (0.0, -lam * EI / L**2))])
    r = tip(pr, solve(pr, 2 * lam))
    return (L - r[0]) / L, -r[1] / L


def mattiasson_error(lam, elements):
    u, w = mattiasson(lam, elements)
    return max(abs(u - MATTIASSON[lam][0]), abs(w - MATTIASSON[lam][1]))


@pytest.mark.parametrize("lam", [1, 2, 5, 10])
def test_mattiasson_tip_displacements(lam):
    u, w = mattiasson(lam, 16)
    print(
        f"\nMattiasson lambda={lam}, 16 elements: u/L {u:.5f} (table {MATTIASSON[lam][0]}), "
        f"w/L {w:.5f} (table {MATTIASSON[lam][1]}), max error {mattiasson_error(lam, 16):.2e}"
    )
    assert abs(u - MATTIASSON[lam][0]) < 2e-3
    assert abs(w - MATTIASSON[lam][1]) < 2e-3


def test_mattiasson_converges_under_refinement():
    lam, counts = 10, np.array([4, 8, 16])
    errors = np.array([mattiasson_error(lam, n) for n in counts])
    rate = np.polyfit(np.log(1.0 / counts), np.log(errors), 1)[0]
    print(f"\nMattiasson lambda=10 errors {errors} at {counts} elements, fitted rate {rate:.2f}")
    assert np.all(np.diff(errors) < 0)
    assert rate >= 1.8


# --- End moment: the cantilever rolls into an arc of radius EI/M -------------------------

# Without the arc-strain correction the strongly curved slender elements lock (16 elements
# leave the circle open by 2.2e-3 L at L/h = 100 and 0.13 L at L/h = 1000); the default
# (membrane_correction) and the selective axial integration both cure it.
MOMENT_CASES = {
    "L/h=100-default-16": (100, 16, {}),
    "L/h=1000-default-16": (1000, 16, {}),
    "L/h=100-uncorrected-32": (100, 32, {"membrane_correction": False}),
    "L/h=1000-selective-16": (
        1000,
        16,
        {"membrane_correction": False, "axial_strain": "gauss", "axial_stabilization": 0.01},
    ),
}


def end_moment(case, moment_factor, steps):
    slenderness, elements, options = MOMENT_CASES[case]
    section = Section.rectangle(L / slenderness, 0.01, MATERIAL)
    EI = section.EI
    M = moment_factor * EI / L
    pr = cantilever(elements, section, [PointLoad(elements, moment=M)], options=options)
    q = solve(pr, steps)
    nodes = np.array(
        [pr.positions(q, [pr.sensor("n", "start")])[0]]
        + [pr.mesh.point_operator(e, 1.0) @ q for e in range(elements)]
    )
    return EI / M, nodes


@pytest.mark.parametrize("case", sorted(MOMENT_CASES))
def test_end_moment_rolls_a_quarter_arc(case):
    R, nodes = end_moment(case, np.pi / 2, steps=5)
    exact_tip = np.array([R * np.sin(L / R), R * (1 - np.cos(L / R))])
    tip_error = np.linalg.norm(nodes[-1] - exact_tip) / L
    radius_error = np.abs(np.linalg.norm(nodes - np.array([0.0, R]), axis=1) - R).max() / L
    print(
        f"\nend moment pi EI/(2L), {case}: tip {nodes[-1]}, "
        f"arc {exact_tip}, tip error {tip_error:.2e} L, max node off-circle {radius_error:.2e} L"
    )
    assert tip_error < 1e-4
    assert radius_error < 1e-4


@pytest.mark.parametrize("case", sorted(MOMENT_CASES))
def test_end_moment_closes_a_circle(case):
    R, nodes = end_moment(case, 2 * np.pi, steps=20)
    tip_error = np.linalg.norm(nodes[-1]) / L
    radius_error = np.abs(np.linalg.norm(nodes - np.array([0.0, R]), axis=1) - R).max() / L
    print(
        f"\nend moment 2 pi EI/L, {case}: tip {nodes[-1]}, "
        f"distance from root {tip_error:.2e} L, max node off-circle {radius_error:.2e} L"
    )
    assert tip_error < 1e-3


# --- Timoshenko: linear tip deflection with shear ------------------------------------------


@pytest.mark.parametrize("deflection", [1e-3, 1e-6], ids=["w=1e-3L", "w=1e-6L"])
@pytest.mark.parametrize("slenderness", [5, 100], ids=["L/h=5", "L/h=100"])
def test_timoshenko_tip_deflection(slenderness, deflection):
    section = Section.rectangle(L / slenderness, 0.01, MATERIAL)
    EI, GA = E * section.width * section.height**3 / 12, MATERIAL.G * section.width * section.height
    k = 10 * (1 + NU) / (12 + 11 * NU)
    P = deflection * 3 * EI / L**3  # bending part of the tip deflection = deflection
    n = 16
    pr = cantilever(n, section, [PointLoad(n, (0.0, -P))])
    w = -tip(pr, solve(pr, 1))[1]
    exact = P * L**3 / (3 * EI) + P * L / (k * GA)
    print(
        f"\nTimoshenko L/h={slenderness}, load for {deflection:g} L: w {w:.6e}, exact {exact:.6e}, "
        f"relative error {w / exact - 1:+.2e}"
    )
    assert w == pytest.approx(exact, rel=5e-3)


def finger_joint_loop(fingers: int, length: float = 0.3, depth: float = 0.003, cut: float = 5e-5) -> str:
    """A scenario: a closed steel outline with a laser-cut box's finger joints along one
    side, every corner cut by a chamfer ``cut`` long (elements 75 times shorter than the
    3.74 mm section, among elements as long as the section), clamped at its start, under
    gravity, in five static load steps: the shape of boxes_ClosedBox.svg of the CAD
    corpus (florianfesti/boxes), drawn here."""
    pitch = length / fingers
    corners = [(i * pitch + s, 0.0 if i % 2 == 0 else -depth) for i in range(fingers) for s in (0.0, pitch)]
    corners = np.array([*corners, (length, 0.02), (0.0, 0.02)])
    poly = []
    for k in range(len(corners)):
        a, b, c = corners[k - 1], corners[k], corners[(k + 1) % len(corners)]
        d_in, d_out = (b - a) / np.linalg.norm(b - a), (c - b) / np.linalg.norm(c - b)
        if abs(d_in[0] * d_out[1] - d_in[1] * d_out[0]) < 1e-12:
            poly.append(b)
        else:
            poly += [b - cut * d_in, b + cut * d_out]
    poly = [p for i, p in enumerate(poly) if i == 0 or np.linalg.norm(p - poly[i - 1]) > 1e-12] + [poly[0]]
    points = [poly[0]] + [
        x for p, q in zip(poly, poly[1:]) for x in (p + (q - p) / 3, p + 2 * (q - p) / 3, q)
    ]
    rows = ",\n".join(f"  [{float(x)!r}, {float(y)!r}]" for x, y in points)
    return f"""title = "finger joints"
[[geometry.curve]]
name = "loop"
bezier = [
{rows}
]
[section]
height = 0.00374
width = 0.00374
[material]
E = 2.1e11
rho = 7850.0
[mesh]
elements = {len(poly) - 1}
continuity = "C0"
[[support]]
at = [{float(poly[0][0])!r}, {float(poly[0][1])!r}]
type = "clamp"
[[load]]
type = "gravity"
[analysis]
type = "static"
steps = 5
"""


def test_a_tiny_load_step_converges_at_the_round_off_floor():
    """Elements far shorter than their section among long ones leave Newton corrections
    of about 1e-13 m that no iteration reduces (this drawing's load steps failed down to
    a step of 1e-4 before ``at_round_off`` took corrections below 1e-12 of the size).
    The result is an equilibrium at the round-off floor of the internal forces
    (``rest_residual``, the residual of the unloaded reference), where the linear
    solution of the reference's tangent leaves a residual of the geometric
    nonlinearity; and it is that linear solution to within the rotations' order (the
    outline moves 1.5e-4 m on 0.3 m)."""
    import tomllib

    import scipy.sparse.linalg as spla

    from bezbeam.io.scenario import parse_scenario
    from bezbeam.study.simulate import prepare

    problem = prepare(parse_scenario("fingers.toml", tomllib.loads(finger_joint_loop(100)))).problem
    *_, last = solve_static(problem, steps=5)
    assert last.factor == 1.0
    u0 = problem.elimination.reduce(problem.q0)
    r, K, _ = problem.static_residual(u0, 1.0, 0.0)
    linear = u0 + spla.spsolve(K, -r)
    u = problem.elimination.reduce(last.q)
    residual = np.linalg.norm(problem.static_residual(u, 1.0, 0.0, tangent=False)[0])
    residual_linear = np.linalg.norm(problem.static_residual(linear, 1.0, 0.0, tangent=False)[0])
    assert residual <= 10.0 * problem.rest_residual and residual_linear > 10.0 * residual
    moved = np.abs(u - u0).max()
    assert 1e-4 < moved < 2e-4
    assert np.abs(u - linear).max() <= 10.0 * moved / 0.3 * moved
