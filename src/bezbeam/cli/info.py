"""``bezbeam info FILE``: the table of a CAD file's curves, or of a scenario's curves,
rigid bodies, joints and springs."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    from .import_cmd import add_cad_arguments

    p = subparsers.add_parser(
        "info",
        help="list the curves of a CAD file (or a scenario's curves, bodies and joints)",
        description="Print the table `bezbeam import` prints (curve, entity, members, cubic segments,"
        " closed and kinks, exact or max deviation), the totals (curves, segments: the fewest"
        " elements, loops), the units and extent, and what was not imported, without writing a"
        " scenario. With --plot, also a PNG of the curves with their names. For a scenario"
        " (.toml): its beams (curves), rigid bodies (mass, inertia, centre, the curve a body is"
        " made of), joints and springs.",
    )
    add_cad_arguments(p)
    p.add_argument("--plot", metavar="PNG", help="write a picture of the curves, named, coloured by loop")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:

    from ..io.cad.chains import report
    from .import_cmd import load

    if Path(args.file).suffix.lower() == ".toml":
        from ..io.scenario import read_scenario

        print(scenario_report(read_scenario(args.file)))
        return 0
    result = load(args)
    print(report(result))
    if args.plot:
        from ..viz.plots import plot_curves

        plot_curves(
            [(c.name, c.points, c.loop) for c in result.curves], args.plot, title=Path(args.file).name
        )
        print(f"wrote {args.plot}")
    return 0


def scenario_report(sc) -> str:  # type: ignore[no-untyped-def]
    """The beams, bodies, joints and springs of a parsed scenario, one line each."""
    lines = [f"{sc.path}: {sc.title or '(no title)'}", f"beams: {len(sc.curves)}"]
    for name, points in zip(sc.curve_names, sc.curves):
        lines.append(f"  {name}: {(len(points) - 1) // 3} cubic segments")
    lines.append(f"bodies: {len(sc.bodies)}")
    for b in sc.bodies:
        made = (
            f", from curve {b.source!r}" + (f" ({b.joints} joints)" if b.joints else "") if b.source else ""
        )
        lines.append(
            f"  {b.name}: mass {b.mass:.6g} kg, inertia {b.inertia:.6g} kg m^2, centre"
            f" ({b.center[0]:.6g}, {b.center[1]:.6g}), angle {b.angle:.6g} rad{made}"
        )
    lines.append(f"joints: {len(sc.joints) + len(sc.body_joints)}")
    for j in sc.joints:
        lines.append(f"  {j.key}: {j.type} between curves at ({j.at[0]:.6g}, {j.at[1]:.6g})")
    for bj in sc.body_joints:
        extra = " driven" if bj.angle is not None else ""
        if bj.stiffness or bj.damping:
            extra += f", spring {bj.stiffness:.6g} N m/rad, damper {bj.damping:.6g} N m s/rad"
        if bj.direction is not None:
            extra += f" along ({bj.direction[0]:.6g}, {bj.direction[1]:.6g})"
        lines.append(
            f"  {bj.name}: {bj.type} {bj.connects[0]} - {bj.connects[1]} at ({bj.at[0]:.6g}, {bj.at[1]:.6g}){extra}"
        )
    lines.append(f"springs: {len(sc.springs)}")
    for sp in sc.springs:
        lines.append(
            f"  {sp.name}: {sp.connects[0]} - {sp.connects[1]}, {sp.stiffness:.6g} N/m, {sp.damping:.6g} N s/m"
        )
    return "\n".join(lines)
