"""``bezbeam sweep SWEEP.toml -o OUT``: a parameter study, each case a Dask task."""

from __future__ import annotations

import argparse

from .. import vocabulary as V

HELP = "run a parameter study (grid, explicit cases or random samples) on Dask"

DESCRIPTION = """\
Run every case of the sweep file SWEEP.toml (a base scenario and what to vary in
it, see docs/user-guide.md#parameter-sweeps) as an independent Dask task: on an
embedded local cluster (one single-threaded worker process per core, or
--workers N), or with --scheduler on an existing dask.distributed cluster, whose
workers must see OUT at the same path. VTK output and rendering are off. Writes

  OUT/cases/<id>/    each case's results as from 'bezbeam run' (sensors.csv,
                     summary.json, ...) and case.json (its parameters)
  OUT/sweep.csv      case,<parameters>,<collected outputs>,status,message;
                     rewritten as cases finish
  OUT/sweep.json     the same with counts, scheduler and wall time

A failing case (solver failure, invalid parameters, any error) is recorded with
its message and the sweep goes on. A rerun into the same OUT skips the cases that
finished ok with the same parameters and runs only the missing or failed ones.

--convergence elements|dt: the sweep is a refinement series ([grid] on
mesh.elements or analysis.dt alone, at least 3 values); the finest case is the
reference, and OUT/convergence.csv (h, error), convergence.json and
convergence.png (log-log) give the error vs h (h = dt, or 1/elements) and the
fitted rate. The error is the largest distance over time between the first
sensor (or [collect] sensor) and the reference's.

Exit status: 0 every case ok, 2 bad sweep file or option (nothing run), 3 some
case failed (or the convergence study could not fit a rate), 130 interrupted."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "sweep", help=HELP, description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("sweep", metavar="SWEEP", help="sweep file (.toml)")
    p.add_argument(
        "-o", "--output", metavar="OUT", default=None, help="output folder (default: results/<sweep name>)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running dask.distributed scheduler, e.g. tcp://127.0.0.1:8786"
        " (default: an embedded local cluster)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the embedded cluster (default: the number of cores)",
    )
    p.add_argument(
        "--convergence",
        choices=("elements", "dt"),
        help="a convergence study in mesh.elements or analysis.dt (see above)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no estimate of a long sweep")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ..errors import InputError
    from ..study.sweep import ConvergenceError, check_convergence, convergence_study, read_sweep, run_sweep

    if args.scheduler is not None and args.workers is not None:
        raise InputError("", "--workers", "sets the size of the embedded cluster; drop it with --scheduler")
    if args.workers is not None and args.workers < 1:
        raise InputError("", "--workers", f"must be at least 1, got {args.workers}")
    sweep = read_sweep(args.sweep)
    if args.convergence:
        check_convergence(sweep, args.convergence)
    out = Path(args.output) if args.output else Path("results") / Path(args.sweep).stem
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "", "output path exists and is not a folder")
    report = run_sweep(sweep, out, scheduler=args.scheduler, workers=args.workers, quiet=args.quiet)
    failed = report.failed
    text = f"{len(report.records)} cases: {len(report.records) - len(failed)} ok"
    if report.skipped:
        text += f" ({len(report.skipped)} from an earlier run)"
    if failed:
        shown = ", ".join(failed[:8]) + (", ..." if len(failed) > 8 else "")
        text += f", {len(failed)} failed ({shown})"
    print(f"{text}; {report.wall_time_s:.1f} s; results in {out / 'sweep.csv'}")
    status = V.EXIT_SOLVER if failed else V.EXIT_OK
    if args.convergence:
        try:
            info = convergence_study(sweep, report, args.convergence)
        except ConvergenceError as exc:
            import sys

            print(f"bezbeam: failed: {exc}", file=sys.stderr)
            return V.EXIT_SOLVER
        for row in info["rows"]:
            print(
                f"  {info['key']} = {row[info['key']]!r:<10}  h = {row['h']:.4g}  error = {row['error']:.3e}"
            )
        ref = info["reference"]
        print(
            f"convergence in {args.convergence}: fitted rate {info['rate']:.2f}"
            f" (reference {ref['case']}, {info['key']} = {ref[info['key']]!r});"
            f" {out / 'convergence.csv'}, {out / 'convergence.png'}"
        )
    return status
