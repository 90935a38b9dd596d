"""``bezbeam import FILE``: CAD curves to a runnable scenario."""

from __future__ import annotations

import argparse

from .. import vocabulary as V

DESCRIPTION = """\
Read the curves of a CAD file (.svg, .dxf, .igs/.iges, .stp/.step, .brep, .geo),
map them to their plane, turn every curve into the fewest cubic Bézier segments
that meet --tolerance (exact for polynomial curves of degree <= 3), snap end
points that meet, drop duplicates, chain the curves that touch (through corners
as kinks, continuity C0; with --continuity C1 the chains end at corners and are
joined rigidly), and write a runnable scenario whose [geometry] holds the explicit
control points ([[geometry.curve]] tables). Prints the table of the curves, the
totals, the units and extent, and what the file held that was not imported.

A place (WHERE) is NAME:start, NAME:end or NAME:mid of a curve or of one of the
file's entities (as `bezbeam info` lists them), or X,Y in metres.

A file whose import is estimated at 30 s or more (from its size) is announced in one
line on stderr before the import starts (not with -q)."""


def add_cad_arguments(p: argparse.ArgumentParser) -> None:
    """The options shared by ``import`` and ``info``."""
    p.add_argument("file", metavar="FILE", help="CAD file")
    p.add_argument(
        "--scale", type=float, help="metres per file unit (default: from the file's units, else 1)"
    )
    p.add_argument(
        "--tolerance",
        type=float,
        help="max deviation, file units (default 1e-5 of the drawing size: a circle in 8 segments)",
    )
    p.add_argument("--select", nargs="+", metavar="NAME", help="only these curves (names or layers)")
    p.add_argument("--plane", choices=("xy", "yz", "xz"), help="project non-planar curves onto this plane")
    p.add_argument(
        "--continuity",
        choices=V.CONTINUITIES,
        default="C0",
        help="C0 (default): chains run through corners (kinks); C1: they end there and are joined",
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "import",
        help="CAD curves to a runnable scenario",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_cad_arguments(p)
    p.add_argument(
        "-o", "--output", metavar="SCENARIO", help="scenario file to write (default: FILE with .toml)"
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--elements", type=int, metavar="N", help="elements over all curves")
    group.add_argument("--max-length", type=float, dest="max_length", metavar="L", help="longest element, m")
    p.add_argument("--clamp", action="append", metavar="WHERE", help="a clamp there (repeat for more)")
    p.add_argument("--pin", action="append", metavar="WHERE", help="a pin there (repeat for more)")
    p.add_argument(
        "--load", action="append", metavar="WHERE=FX,FY", help="a point force in N there, besides gravity"
    )
    p.add_argument(
        "--sensor", action="append", metavar="WHERE", help="a sensor there (default: the free tip)"
    )
    p.add_argument(
        "--loops",
        choices=("all", "outer", "clamp"),
        default="all",
        help="all (default; loops without support reported), outer (keep the largest), clamp (clamp each)",
    )
    p.add_argument("--analysis", choices=V.ANALYSES, default="static", help="analysis type (default: static)")
    p.add_argument(
        "--fit",
        type=int,
        metavar="N",
        help="re-fit the curves to N cubic segments in all (ends and kinks kept), the deviation reported",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no estimate of a long import")
    p.set_defaults(func=run)


def load(args: argparse.Namespace):
    """Read and convert the file named in ``args`` (shared with ``info``)."""
    from ..study.cad_import import read_chains

    return read_chains(
        args.file,
        tolerance=args.tolerance,
        scale=args.scale,
        select=args.select,
        plane=args.plane,
        continuity=args.continuity,
    )


def run(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from ..io.cad.chains import report
    from ..io.files import atomic_write
    from ..study.cad_import import import_cad

    out = Path(args.output) if args.output else Path(args.file).with_suffix(".toml")
    if not args.quiet:  # a large file: its estimate (study/estimate.py) before the work
        from ..study.estimate import import_announcement

        line = import_announcement(args.file)
        if line is not None:
            print(line, file=sys.stderr, flush=True)
    imported = import_cad(
        args.file,
        tolerance=args.tolerance,
        scale=args.scale,
        select=args.select,
        plane=args.plane,
        elements=args.elements,
        max_length=args.max_length,
        scenario_path=out,
        continuity=args.continuity,
        clamp=args.clamp,
        pin=args.pin,
        load=args.load,
        sensor=args.sensor,
        loops=args.loops,
        analysis=args.analysis,
        fit=args.fit,
    )
    atomic_write(out, imported.text.encode())
    print(report(imported.curves))
    for w in imported.warnings:
        print(f"bezbeam: warning: {w}", file=sys.stderr)
    print(f"wrote {out}")
    return 0
