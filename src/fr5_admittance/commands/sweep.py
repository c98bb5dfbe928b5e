"""``fr5-admittance sweep``: robustness maps, a spec's runs on Dask distributed into Parquet.

    fr5-admittance sweep SPEC.toml [--workers N | --scheduler ADDRESS] [--out DIR] [--resume]
    fr5-admittance sweep --plot DIR [--x KEY --y KEY] [--metric M] [--agg max] [--figure PNG]

SPEC names a base (a shipped arm scenario, a TOML file, or "paper" for the paper's 1-D
loop), the controllers, a design (grid, random, lhs) and its axes, each a --set key of the
base (see fr5_admittance.sweep.spec, and the shipped specs in scenarios/sweeps:
aac-stability, arm-robustness). The whole spec is checked first (one error line, exit 2),
then the number of runs and a time estimate are printed, then the runs go to a local
cluster of N worker processes (default: the cores) or to the cluster at --scheduler
tcp://HOST:PORT. Every run becomes one row of DIR/results.parquet (default
results/sweep/SPEC): a column per axis, controller, seed, status, error, wall_s and every
key of `polish --json`, written as runs finish, so Ctrl-C loses no finished run and
--resume does only the runs the table lacks (by a hash of their settings). A run that fails
is a row with its status (rejected, unstable, diverged, failed, or a polish status) and its
error; the sweep goes on. For two or more axes, DIR/maps/*.png show the status, overshoot,
band and RMS over the first two; --plot draws more from a finished table.

Exit codes: 0 the sweep is complete (whatever its runs' statuses), 2 bad input, 130
interrupted (what was saved is said on stderr).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .._output import check_file, path_argument
from ..errors import ConfigError, Fr5AdmittanceError

__all__ = ["DEFAULT_OUT", "register"]

#: Sweeps go in ``results/sweep/SPEC`` unless ``--out`` is given.
DEFAULT_OUT = Path("results") / "sweep"


def _plot(args: argparse.Namespace) -> int:
    from ..sweep.maps import MAP_METRICS, plot_map, write_maps
    from ..sweep.table import read_results

    folder = Path(args.plot)
    if (args.x is None) != (args.y is None):
        raise ConfigError("--x and --y go together: give both, or neither for the first two axes")
    read_results(folder)  # a missing folder or a damaged table, named before anything else
    if args.figure is not None:
        if args.metric is None:
            raise ConfigError("--figure draws one map: give its --metric")
        figure = Path(args.figure)
        if figure.suffix.lower() != ".png":
            raise ConfigError(f"--figure {str(figure)!r}: expected a .png file")
        check_file(figure, "--figure", ".png")
        x, y = args.x, args.y
        if x is None:
            from ..sweep.maps import default_axes

            x, y = default_axes(folder)
        written = [plot_map(folder, x, y, args.metric, agg=args.agg, out=figure)]
    elif args.metric is None:
        written = write_maps(folder, args.x, args.y, MAP_METRICS, args.agg)
        if not written:
            raise ConfigError(
                f"{str(folder)!r} holds a sweep of fewer than two axes: give --x and --y"
            )
    else:
        if args.x is None:
            written = write_maps(folder, None, None, (args.metric,), args.agg)
            if not written:
                raise ConfigError(
                    f"{str(folder)!r} holds a sweep of fewer than two axes: give --x and --y"
                )
        else:
            written = [plot_map(folder, args.x, args.y, args.metric, agg=args.agg)]
    if args.json:
        print(json.dumps({"maps": [str(p) for p in written]}))
    else:
        for path in written:
            print(path)
    return 0


def _main(args: argparse.Namespace) -> int:
    if args.plot is not None:
        if args.spec is not None:
            raise ConfigError("give a SPEC to run, or --plot DIR to draw, not both")
        return _plot(args)
    if args.spec is None:
        raise ConfigError("expected a sweep spec (SPEC.toml), or --plot DIR")
    for option in ("x", "y", "metric", "figure"):
        if getattr(args, option) is not None:
            raise ConfigError(
                f"--{option} is only used with --plot DIR (it draws a map of a finished "
                "sweep): drop it, or draw with --plot after the sweep"
            )
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: expected an integer >= 1")
    if args.workers is not None and args.scheduler is not None:
        raise ConfigError("--workers starts a local cluster; --scheduler uses an existing one")
    from ..sweep.spec import load_spec

    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else DEFAULT_OUT / Path(args.spec).stem
    if args.resume:
        from ..sweep.table import has_results

        if not has_results(out):
            raise ConfigError(
                f"--resume: {str(out)!r} holds no sweep to resume; expected the --out folder of "
                "an earlier run of this spec, or leave out --resume"
            )
    if args.dry_run:
        import os

        from ..sweep.plan import estimate_sweep, plan_runs

        runs = plan_runs(spec)
        estimate = estimate_sweep(spec, runs, args.workers or os.cpu_count() or 1, args.engine)
        info = {"runs": len(runs), "points": spec.points(), "estimate_s": estimate.seconds}
        if args.json:
            print(json.dumps(info))
        else:
            print(f"{spec.origin}: {estimate.describe()}; nothing run (--dry-run)")
        return 0
    from ..sweep.runner import run_sweep

    try:
        report = run_sweep(
            spec,
            out,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            engine=args.engine,
            progress=not args.quiet,
        )
    except KeyboardInterrupt as interrupt:
        print(f"error: {interrupt or 'interrupted'}", file=sys.stderr)
        return 130
    maps: list[str] = []
    if not args.no_maps:
        from ..sweep.maps import write_maps

        try:
            maps = [str(p) for p in write_maps(out)]
        except Fr5AdmittanceError as error:  # the sweep is done: its maps are extra
            print(f"warning: no maps: {error}", file=sys.stderr)
    if args.json:
        print(json.dumps({**report.as_dict(), "maps": maps}))
    else:
        print(
            f"sweep {spec.origin}: {report.done} runs done, {report.skipped} already there, "
            f"in {report.seconds:.1f} s on {report.workers or 0} "
            f"worker{'' if report.workers == 1 else 's'}"
        )
        for status, count in sorted(report.statuses.items()):
            print(f"  {status:<22} {count}")
        print(f"results: {report.results}")
        for path in maps:
            print(f"map: {path}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command."""
    parser = subparsers.add_parser(
        "sweep",
        help="robustness maps: a spec's runs on Dask distributed, into Parquet",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("spec", nargs="?", metavar="SPEC.toml", help="the sweep spec")
    parser.add_argument("--workers", type=int, help="local worker processes (default: the cores)")
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on an existing cluster, e.g. tcp://host:8786"
    )
    parser.add_argument(
        "--out", type=path_argument, help="the sweep's folder (default results/sweep/SPEC)"
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue the sweep in --out: skip runs done"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--engine",
        choices=("batch", "scalar"),
        default="batch",
        help="1-D runs: all of a chunk at once on arrays (default), or one by one",
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="check the spec, print runs and estimate, stop"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument("--no-maps", action="store_true", help="do not draw DIR/maps/*.png")
    parser.add_argument(
        "--plot", metavar="DIR", type=path_argument, help="draw maps from the sweep in DIR"
    )
    parser.add_argument("--x", help="--plot: the column along x (default: the first axis)")
    parser.add_argument("--y", help="--plot: the column along y (default: the second axis)")
    parser.add_argument(
        "--metric", help="--plot: status or a number column (default: status, overshoot, band, RMS)"
    )
    parser.add_argument(
        "--figure",
        metavar="PNG",
        type=path_argument,
        help="--plot: write the one map (--metric) to this file",
    )
    parser.add_argument(
        "--agg",
        default="max",
        choices=("max", "median", "mean", "min"),
        help="--plot: how the runs of one cell combine (default max: the worst case)",
    )
    parser.set_defaults(func=_main)
