"""``bezbeam compare A.toml B.toml -o OUT``: two runs side by side (Guo et al., Figure 2)."""

from __future__ import annotations

import argparse

HELP = "run two scenarios and plot their first sensor's vertical displacement together"

DESCRIPTION = """\
Run scenarios A and B (e.g. samples/pendulum.toml and samples/pendulum_ancf.toml:
the paper's Figure 2, tip displacement of the falling pendulum with the Bézier
and the ANCF element) into OUT/A and OUT/B, then write

  OUT/compare.png    vertical displacement of each run's first sensor vs time
  OUT/compare.csv    t,<A>_uy,<B>_uy on the common time grid
  OUT/compare.json   both wall times, step counts, Newton iterations and the
                     largest difference between the two series

Both runs must succeed (exit 3 otherwise)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare", help=HELP, description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("a", metavar="A", help="first scenario (.toml)")
    p.add_argument("b", metavar="B", help="second scenario (.toml)")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="output folder")
    p.add_argument("--elements", type=int, metavar="N", help="override mesh.elements of both")
    p.add_argument("--dt", type=float, help="override analysis.dt of both")
    p.add_argument("--t-end", type=float, dest="t_end", help="override analysis.t_end of both")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from ..io.errors import InputError
    from ..io.plots import plot_compare
    from ..io.results import read_sensors, write_json
    from ..io.runner import execute
    from ..io.scenario import read_scenario

    scenarios = [
        read_scenario(f).with_overrides(elements=args.elements, dt=args.dt, t_end=args.t_end)
        for f in (args.a, args.b)
    ]
    names = [Path(f).stem for f in (args.a, args.b)]
    if names[0] == names[1]:
        names = [f"A_{names[0]}", f"B_{names[1]}"]
    for sc, f in zip(scenarios, (args.a, args.b)):
        if not sc.sensors:
            raise InputError(f, "output.sensors", "compare needs at least one sensor")
    for sc in scenarios:
        sc.problem()  # validate both before running either
    out = Path(args.output)
    results = []
    for sc, name in zip(scenarios, names):
        result = execute(sc, out / name, quiet=args.quiet)
        if result.status != "ok":
            return result.exit_status
        results.append(result)
    series = []
    for sc, name in zip(scenarios, names):
        columns = read_sensors(out / name / "sensors.csv")
        sensor = sc.sensors[0][0]
        series.append(
            (
                f"{name} ({sc.element}, {results[len(series)].summary['elements']} elements)",
                columns["t"],
                columns[f"{sensor}_uy"],
            )
        )
    t = series[0][1]
    other = np.interp(t, series[1][1], series[1][2])
    lines = [f"t,{names[0]}_uy,{names[1]}_uy"] + [
        f"{a!r},{b!r},{c!r}" for a, b, c in zip(t, series[0][2], other)
    ]
    (out / "compare.csv").write_text("\n".join(lines) + "\n")
    plot_compare(series, out / "compare.png", title="tip displacement: " + " vs ".join(names))
    info = {
        name: {
            k: r.summary.get(k) for k in ("element", "elements", "steps", "newton_iterations", "wall_time_s")
        }
        for name, r in zip(names, results)
    }
    info["max_abs_difference_m"] = float(np.abs(series[0][2] - other).max())
    write_json(out / "compare.json", info)
    for name in names:
        print(
            f"{name}: {info[name]['wall_time_s']:.3f} s wall, {info[name]['steps']} steps,"
            f" {info[name]['newton_iterations']} Newton iterations"
        )
    print(f"max |difference| of the tip displacement: {info['max_abs_difference_m']:.3g} m")
    return 0
