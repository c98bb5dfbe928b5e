"""``fr5-admittance paper``: reproduce the paper's simulation (Fig. 5, Figs. 7-9) in one go.

Runs the tracking differentiator of Fig. 5, then AC, AAC and TD+AAC on the plane, slope and
sine surfaces with the 1-D loop of :mod:`fr5_admittance.paper`, plus the same nine runs at a
slower control rate (same integral gain K_I = sigma/dt, and same sigma) to show what the
paper's unstated control period changes. Writes the figures, prints the paper's numbers beside
ours, and can rewrite the README's generated block.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap
import time
from pathlib import Path

from .._output import check_file, check_folder, path_argument
from .._readme import add_update_readme_argument, check_readme, update_line
from ..errors import ConfigError
from ..paper.settings import PAPER_SCHEMA, load_settings
from ..sim.resources import check_estimate

__all__ = ["DEFAULT_OUT", "register"]

#: Where figures go unless ``--out`` is given (relative to the working directory).
DEFAULT_OUT = Path("results") / "paper"
#: Where ``--update-readme`` writes the README's Fig. 9 unless ``--figure`` is given.
DEFAULT_FIGURE = Path("docs") / "paper-fig9.png"
#: What ``--json`` prints, for ``--help``.
JSON_KEYS = (
    "--json prints one object: td[r0, reach_time_s, expected_reach_time_s, overshoot (fraction "
    "of the step)], runs and variants[surface, controller, dt_s, sigma, peak_N, overshoot_N, "
    "steady_state_band_N, rms_N (both over the final window), settling_time_s (2 percent band; "
    "null = never), rise_time_s, diverged_at_s], agreement[variant: largest peak / band "
    "deviation]."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``paper`` sub-command."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the paper's simulation (Figs. 5, 7-9) and its table",
        description=textwrap.fill(
            "Reproduce the paper's simulation: Fig. 5 (TD), then AC, AAC and TD+AAC on the "
            "plane, slope and sine surfaces (Figs. 7-9), plus the same runs at variants.dt with "
            "the same K_I and with the same sigma. " + JSON_KEYS
        ),
        epilog="settings (defaults from the shipped paper.toml; change with --set KEY=VALUE):\n"
        + PAPER_SCHEMA.describe(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--out", type=path_argument, default=DEFAULT_OUT, help="folder for the PNGs"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--config", type=path_argument, help="settings TOML (default: shipped paper.toml)"
    )
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one setting, e.g. --set controller.sigma=0.001 (repeatable)",
    )
    parser.add_argument(
        "--allow-unstable", action="store_true", help="run unstable settings to show divergence"
    )
    add_update_readme_argument(parser, "paper")
    parser.add_argument(
        "--force",
        action="store_true",
        help="run a reproduction estimated longer than an hour (memory must still fit)",
    )
    parser.add_argument(
        "--figure",
        type=path_argument,
        help="with --update-readme: where to write the README's Fig. 9 PNG "
        f"(default {DEFAULT_FIGURE})",
    )
    parser.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    args.figure_given = args.figure is not None
    args.figure = DEFAULT_FIGURE if args.figure is None else args.figure
    return _reproduce(args)


def _reproduce(args: argparse.Namespace) -> int:
    from ..paper.report import (
        FIGURE_TITLES,
        claims_table,
        readme_block,
        runs_table,
        to_json,
        update_readme,
        write_figures,
    )
    from ..paper.runs import estimate_run, reproduce

    started = time.perf_counter()
    if args.figure_given and args.update_readme is None:
        raise ConfigError("--figure is only used with --update-readme: give both, or neither")
    settings = load_settings(args.config, tuple(args.overrides))
    check_estimate(estimate_run(settings), args.force)
    check_folder(args.out)
    if args.update_readme is not None:
        from ..paper.report import README_BLOCK

        check_readme(args.update_readme, README_BLOCK)
        check_file(args.figure, "--figure", ".png")

    def progress(line: str) -> None:
        print(line, file=sys.stderr)

    rep = reproduce(settings, allow_unstable=args.allow_unstable, progress=progress)
    for path in write_figures(rep, args.out).values():
        progress(f"paper: wrote {path}")
    if args.update_readme is not None:
        from ..analysis.paper_plots import plot_force_tracking

        sine = plot_force_tracking(
            FIGURE_TITLES["sine"],
            {r.controller: (r.result.t, r.result.force) for r in rep.runs if r.surface == "sine"},
            settings["setpoint.force"],
            args.figure,
        )
        relative = Path(os.path.relpath(sine.resolve(), args.update_readme.resolve().parent))
        changed = update_readme(args.update_readme, readme_block(rep, relative.as_posix()))
        progress(update_line("paper", args.update_readme, changed))
    progress(f"paper: done in {time.perf_counter() - started:.1f} s")
    if args.json:
        print(json.dumps(to_json(rep), allow_nan=False))
    else:
        print(claims_table(rep))
        print()
        print(runs_table(rep))
    return 0
