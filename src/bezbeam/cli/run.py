"""``bezbeam run SCENARIO -o OUT``: solve a scenario and write its results."""

from __future__ import annotations

import argparse

from .. import vocabulary as V

HELP = "solve a scenario (static, modes, buckling or dynamic) and write its results"

DESCRIPTION = """\
Solve the scenario file (TOML, see docs/scenario.md) and write into OUT:

  sensors.csv    t,<name>_x,<name>_y,<name>_ux,<name>_uy per sensor
                 (static: t is the load factor; the last row is the full load,
                 unless an arc-length path used up its steps)
  modes.csv      mode,frequency_hz (modes analysis)
  buckling.csv   mode,load_factor (buckling analysis; buckling.pvd: the modes)
  summary.json   element, elements, dofs, steps, newton_iterations, wall_time_s,
                 status ok|failed|interrupted, message, energies; static:
                 limit_points, bifurcation_points
  sensors.png    sensor displacements (and energies) against time
  load_path.png  static: the load factor against the sensor displacements
                 (neither with --no-plot or [output] plot = false)
  beam.pvd       VTK time series (ParaView) of the beam body, every output.every
  beam/*.vtu     steps plus the first and last: displacement, velocity, strains
  control.pvd    the control polygon, with its displacement (control/*.vtu)
  beam.xdmf      with --xdmf: the same fields as XDMF + HDF5 (also control.xdmf)
  frames/, animation.mp4
                 with --render (or [output] render = true): PNG frames and MP4

Bad input writes nothing and exits 2; a solver failure keeps every converged
step and exits 3; an output file that cannot be written (disk full, file-size
limit, read-only) exits 4 naming it, with every file already written whole; a
folder in use by another run is refused (exit 4); an earlier run's outputs in
OUT are removed first (other files stay). Ctrl-C (or SIGTERM) stops between
steps: sensors.csv, beam.pvd and summary.json agree on the last step; exit 130.
During the set-up it exits 130 and writes nothing. A run estimated at 30 s or
more is announced in one line on stderr before it starts (not with -q)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run", help=HELP, description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario file (.toml)")
    p.add_argument(
        "-o", "--output", metavar="OUT", default=None, help="output folder (default: results/<scenario name>)"
    )
    p.add_argument("--analysis", choices=V.ANALYSES, help="override analysis.type")
    p.add_argument("--element", choices=V.ELEMENTS, help="override mesh.element")
    p.add_argument("--elements", type=int, metavar="N", help="override mesh.elements")
    p.add_argument("--dt", type=float, help="override analysis.dt (dynamic)")
    p.add_argument("--t-end", type=float, dest="t_end", help="override analysis.t_end (dynamic)")
    p.add_argument("--steps", type=int, help="override analysis.steps (static load steps)")
    p.add_argument(
        "--engine",
        choices=V.ENGINES,
        help="override analysis.engine (generalized-alpha: compiled numba step or NumPy/SciPy)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output, no estimate of a long run")
    p.add_argument(
        "--render",
        action="store_true",
        help="render frames/*.png and animation.mp4 after the run (as [output] render = true)",
    )
    p.add_argument(
        "--no-vtk", action="store_true", dest="no_vtk", help="write no VTK series (beam.pvd, control.pvd)"
    )
    p.add_argument(
        "--no-plot",
        action="store_true",
        dest="no_plot",
        help="write no pictures (sensors.png, load_path.png; as [output] plot = false)",
    )
    p.add_argument(
        "--samples",
        type=int,
        metavar="N",
        default=V.SAMPLES,
        help=f"stations per element in the VTK beam body (default: {V.SAMPLES})",
    )
    p.add_argument(
        "--xdmf", action="store_true", help="also write beam.xdmf / control.xdmf with HDF5 data (.h5)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..errors import InputError
    from ..io.scenario import read_scenario
    from ..study.run import run as run_scenario
    from . import settle

    settle()  # the imports' objects out of the run's collections

    scenario = read_scenario(args.scenario)
    if args.element == "ancf" and scenario.continuity == "C0":
        raise InputError(args.scenario, "--element", "ancf is C1 only, the scenario asks for C0")
    if args.samples < 1:
        raise InputError("", "--samples", f"must be at least 1, got {args.samples}")
    if args.render and args.no_vtk:
        raise InputError("", "--render", "rendering needs the VTK series; drop --no-vtk")
    scenario = scenario.with_overrides(
        analysis=args.analysis,
        steps=args.steps,
        element=args.element,
        elements=args.elements,
        dt=args.dt,
        t_end=args.t_end,
        engine=args.engine,
        vtk=False if args.no_vtk else None,
        plot=False if args.no_plot else None,
    )
    out = Path(args.output) if args.output else Path("results") / Path(args.scenario).stem
    result = run_scenario(
        scenario,
        out,
        quiet=args.quiet,
        render=True if args.render else None,
        samples=args.samples,
        xdmf=args.xdmf,
    )
    report_status(result)
    return result.exit_status


def report_status(result) -> None:
    """One line on stderr for each of the run's warnings (``bezbeam: warning: ...``) and
    one for a run that did not end ok (``bezbeam: failed: ...``)."""
    import sys

    for warning in result.summary.get("warnings", ()):
        print(f"bezbeam: warning: {warning}", file=sys.stderr)
    if result.status != "ok":
        print(f"bezbeam: {result.status}: {result.message}", file=sys.stderr)
