"""``fr5-admittance experiment``: the paper's polishing experiment beside ours, error source named.

Runs AC, AAC and TD+AAC on ``fr5-experiment`` (no error source beyond sensor noise, servo lag
and friction), on ``fr5-experiment-tilted`` (the real part tilted 2° along the passes, a
registration error), on the tilted part at 15° (not plausible; the tilt at which AC's band
reaches the paper's 1.2 N) and on ``fr5-experiment`` with the admittance stiffness k at which
AC holds 1.2 N (a controller setting the paper does not state), and prints their steady
errors beside the paper's (AC 1.2 N, AAC 0.3 N, TD+AAC 0.2 N) with the mechanism's numbers.
``--plant mujoco`` runs them on the dynamic arm. ``--json`` prints ``{"paper", "cases":
[{assumption, scenario, overrides, plausible, ordered_like_paper, runs: {controller: {status,
peak_N, steady_state_band_N, rms_N, plant}}}], "mechanism"}``; ``--update-readme README.md``
rewrites the README's block (kinematic plant only), which a test keeps equal to what this
command generates.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from .._readme import add_update_readme_argument, check_readme, update_line
from ..errors import ConfigError
from ..plants.registry import PLANTS

__all__ = ["register"]


def _main(args: argparse.Namespace) -> int:
    from ..paper.experiment import cases, readme_block, run_cases, table, to_json, update_readme
    from ..runs import load_scenario

    if args.update_readme is not None:
        if args.plant not in (None, "kinematic"):
            raise ConfigError(
                f"--update-readme writes the kinematic plant's numbers: drop --plant {args.plant}"
            )
        from ..paper.experiment import README_BLOCK

        check_readme(args.update_readme, README_BLOCK)
    # every case's settings are checked before the first run
    for case in cases():
        load_scenario(case.scenario, None, case.overrides, args.plant)
    settings = load_scenario(cases()[1].scenario)
    started = time.perf_counter()
    results = run_cases(args.plant, lambda line: print(line, file=sys.stderr))
    if args.update_readme is not None:
        changed = update_readme(args.update_readme, readme_block(results, settings))
        print(
            update_line("experiment", args.update_readme, changed),
            file=sys.stderr,
        )
    print(f"experiment: done in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    if args.json:
        print(json.dumps(to_json(results, settings), allow_nan=False))
    else:
        print(table(results))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``experiment`` sub-command."""
    parser = subparsers.add_parser(
        "experiment",
        help="the paper's polishing experiment (V.B) with a named source of error",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--plant",
        metavar="KIND",
        help="plant to drive: " + ", ".join(PLANTS.names()) + " (default: the scenarios' own)",
    )
    add_update_readme_argument(parser, "experiment")
    parser.set_defaults(func=_main)
