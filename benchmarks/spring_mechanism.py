"""Per-step time of a spring mechanism on the compiled engine and on the NumPy engine.

    PYTHONPATH=src .venv/bin/python benchmarks/spring_mechanism.py [--elements 8 32] [--t-end 0.5]
                                                                   [--dt 1e-3] [--repeat 3]

The double pendulum of issue 15 (rigid upper link of 0.5 m on a pivot, flexible steel
lower link of 1 m, 10 x 10 mm, Bézier element, gravity) with a rotational spring-damper
at the elbow (20 N m/rad, 0.5 N m s/rad) and a translational spring-damper from ground
(1.5, -0.5) m to the tip (500 N/m, 2 N s/m), generalized-alpha with rho_inf = 0.8.
Printed per N: ms per step of each engine (best of ``--repeat`` runs; the compiled
engine's compile is paid before the timing), Newton iterations per step, their ratio,
and the largest distance between the two engines' states.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.bodies import Attachment, BodyJoint, RigidBody, Spring
from bezbeam.solver.dynamics import generalized_alpha
from bezbeam.solver.loads import Gravity
from bezbeam.solver.problem import Problem
from bezbeam.solver.section import Material, Section


def mechanism(elements: int) -> Problem:
    upper = RigidBody("upper", 1.0, 0.5**2 / 12, (0.25, 0.0))
    ref = mesh_chain(chain_from_line([0.5, 0.0], [1.5, 0.0]), elements=elements)
    joints = [
        BodyJoint(
            "pivot", "revolute", Attachment("ground", (0.0, 0.0)), Attachment("body", (0.0, 0.0), body=0)
        ),
        BodyJoint(
            "elbow",
            "revolute",
            Attachment("body", (0.5, 0.0), body=0),
            Attachment("node", (0.5, 0.0), node=0),
            stiffness=20.0,
            damping=0.5,
        ),
    ]
    spring = Spring(
        "tip", Attachment("ground", (1.5, -0.5)), Attachment("node", (1.5, 0.0), node=elements), 500.0, 2.0
    )
    section = Section.rectangle(0.01, 0.01, Material(2.1e11, 0.3, 7800.0))
    return Problem(
        ref,
        "bezier",
        section,
        "structural",
        {},
        [],
        [Gravity((0.0, -9.81))],
        bodies=[upper],
        body_joints=joints,
        springs=[spring],
    )


def timed(
    problem: Problem, engine: str, t_end: float, dt: float, repeat: int
) -> tuple[float, float, np.ndarray]:
    best, states = np.inf, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        states = list(generalized_alpha(problem, t_end, dt, 0.8, engine=engine))
        best = min(best, time.perf_counter() - t0)
    steps = len(states) - 1
    its = sum(s.iterations for s in states[1:]) / steps
    return best / steps, its, np.array([s.q for s in states])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, nargs="+", default=[8, 32])
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    list(generalized_alpha(mechanism(2), 2 * args.dt, args.dt, 0.8, engine="compiled"))  # the compile
    print(f"spring mechanism, dt = {args.dt} s, t_end = {args.t_end} s")
    print("   N  compiled ms/step   its  numpy ms/step   its  ratio  max |q_c - q_n| (m)")
    for n in args.elements:
        p = mechanism(n)
        tc, ic, qc = timed(p, "compiled", args.t_end, args.dt, args.repeat)
        tn, i_n, qn = timed(p, "numpy", args.t_end, args.dt, args.repeat)
        print(
            f"{n:4d}  {1e3 * tc:16.4f}  {ic:4.2f}  {1e3 * tn:13.4f}  {i_n:4.2f}  {tn / tc:5.1f}"
            f"  {np.abs(qc - qn).max():.1e}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
