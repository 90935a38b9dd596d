"""A rigid pendulum's pivot force from joint_reactions against its analytic value, at
several dt and rho_inf, and the cost of a call.

    PYTHONPATH=src python benchmarks/reactions.py

The pendulum (m = 1.3 kg, J = 0.02 kg m^2, centre 0.4 m from the pivot) is released
horizontally; the analytic pivot force at the state's own angle is ``m a_c - m g`` with
``omega^2`` from the energy and ``alpha`` from ``J_O alpha = -m g d cos theta``. With
``rho_inf = 1`` the index-3 generalized-alpha method leaves the accelerations and the
multipliers undamped (the positions and the energy stay fine): the reaction's error grows
as dt falls. With ``rho_inf < 1`` it falls as dt^2.
"""

from __future__ import annotations

import time

import numpy as np

from bezbeam.isogeo import chain_from_line, mesh_chain
from bezbeam.solver.bodies import Attachment, BodyJoint, RigidBody
from bezbeam.solver.dynamics import generalized_alpha
from bezbeam.solver.loads import Gravity
from bezbeam.solver.problem import Problem, Support
from bezbeam.solver.reactions import joint_reactions
from bezbeam.solver.section import Section

G = 9.81
M, J, D = 1.3, 0.02, 0.4


def pendulum() -> Problem:
    ref = mesh_chain(chain_from_line([0.0, -5.0], [0.2, -5.0]), elements=1)  # held: no free coordinate
    section = Section(EA=1e8, kGA=4e7, EI=1e5, rhoA=1.0, rhoI=1e-4)
    body = RigidBody("bob", M, J, (D, 0.0))
    joint = BodyJoint(
        "pivot", "revolute", Attachment("ground", (0.0, 0.0)), Attachment("body", (0.0, 0.0), body=0)
    )
    return Problem(
        ref,
        "bezier",
        section,
        "structural",
        {},
        [Support(0, "fixed"), Support(1, "fixed")],
        [Gravity((0.0, -G))],
        bodies=[body],
        body_joints=[joint],
    )


def main() -> None:
    pr = pendulum()
    nb = pr.mesh.ndof
    JO = J + M * D * D
    print("rho_inf   dt        max |F - F_exact| / m g   energy drift (J)   us per call")
    for rho in (1.0, 0.8):
        for dt in (1e-3, 5e-4, 2.5e-4):
            states = list(generalized_alpha(pr, 0.8, dt, rho, v0=pr.v0, tol=1e-12))
            worst, energy = 0.0, []
            start = time.perf_counter()
            for s in states:
                c, sn = s.q[nb + 2 : nb + 4]
                th = np.arctan2(sn, c)
                w2 = 2 * M * G * D * (-np.sin(th)) / JO
                alpha = -M * G * D * np.cos(th) / JO
                a_c = D * np.array(
                    [-np.sin(th) * alpha - np.cos(th) * w2, np.cos(th) * alpha - np.sin(th) * w2]
                )
                got = joint_reactions(pr, s.q, s.v, s.qdd, s.multipliers, s.t)["pivot"]
                worst = max(worst, float(np.abs(got - (M * a_c + [0.0, M * G])).max()) / (M * G))
                v = s.v[nb:]
                energy.append(
                    0.5 * M * (v[0] ** 2 + v[1] ** 2)
                    + 0.5 * J * (v[2] ** 2 + v[3] ** 2)
                    + M * G * s.q[nb + 1]
                )
            per_call = (time.perf_counter() - start) / len(states) * 1e6
            print(f"{rho:7.2f}   {dt:<8.2e}  {worst:24.2e}   {np.ptp(energy):16.2e}   {per_call:11.0f}")


if __name__ == "__main__":
    main()
