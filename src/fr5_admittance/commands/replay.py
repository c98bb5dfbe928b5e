"""``fr5-admittance replay``: turn a polish log into one self-contained HTML replay.

Rebuilds the robot and the workpiece from the settings stored in the log, draws the part, the
planned path and the executed path coloured by force error F - F_d [N] (red: pressing too
hard, blue: too little), and writes a page with a time slider that opens offline.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..viz.run import replay_log

__all__ = ["register"]


def _main(args: argparse.Namespace) -> int:
    written = replay_log(Path(args.log), Path(args.html) if args.html else None)
    print(f"replay: wrote {written}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser(
        "replay",
        help="write a polish log as a self-contained HTML 3-D replay",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("log", metavar="LOG", help="a log.npz written by `fr5-admittance polish`")
    parser.add_argument(
        "--html", metavar="OUT.html", help="where to write (default: replay.html next to LOG)"
    )
    parser.set_defaults(func=_main)
