"""``fr5-admittance replay``: turn a polish log into one self-contained HTML replay.

Rebuilds the robot and the workpiece from the settings stored in the log, draws the part, the
planned path and the executed path coloured by force error F - F_d [N] (red: pressing too
hard, blue: too little), and writes a page with a time slider that opens offline. The page
goes to ``--html OUT.html``, or to ``replay.html`` next to the log.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._output import check_file, path_argument
from ..config import flatten
from ..errors import ConfigError, Fr5AdmittanceError

__all__ = ["check_channels", "register", "replay_log"]


def check_channels(channels: Mapping[str, np.ndarray], joints: int, name: str) -> None:
    """Raise if the log's channels are not one row a tick of the shapes a replay reads."""
    shapes = {"t": (), "q": (joints,), "p_tip": (3,), "p_tip_planned": (3,), "force_world": (3,)}
    shapes.update(force_measured=(), force_desired=())
    missing = [k for k in shapes if k not in channels]
    if missing:
        raise Fr5AdmittanceError(f"log file {name!r} has no channel {', '.join(missing)}")
    rows = channels["t"].shape[0] if channels["t"].ndim else -1
    if rows < 1:
        raise Fr5AdmittanceError(f"log file {name!r} holds no tick")
    for key, shape in shapes.items():
        if channels[key].shape != (rows, *shape):
            raise Fr5AdmittanceError(
                f"log file {name!r}: channel {key!r} has shape {channels[key].shape}, expected "
                f"{(rows, *shape)} (a damaged log, or one of another robot)"
            )


def replay_log(log_path: str | Path, html_path: str | Path | None = None) -> Path:
    """Rebuild the robot and workpiece from a polish log's settings; write its HTML replay.

    Args:
        log_path: a ``log.npz`` written by ``fr5-admittance polish``.
        html_path: the HTML file; default ``replay.html`` next to the log.

    Returns:
        The path written.

    Raises:
        Fr5AdmittanceError: the log is missing, unreadable, damaged or has no settings, or
            the HTML file cannot be written; the message names the path as given.
    """
    # imported here: the scenario builder pulls in the whole simulator
    from ..robot import load_robot
    from ..sim.arm_settings import POLISH_SCHEMA
    from ..sim.log import load_log
    from ..sim.scenario import workpiece_from
    from ..viz.run import replay_arrays, replay_to_html

    name = str(log_path)
    log_path = Path(log_path)
    out = Path(html_path) if html_path is not None else log_path.with_name("replay.html")
    check_file(out, "--html" if html_path is not None else "replay file")
    channels, meta = load_log(log_path)
    settings = meta.get("settings")
    if not isinstance(settings, Mapping):
        raise Fr5AdmittanceError(
            f"log file {name!r} has no scenario settings (not written by polish?)"
        )
    try:
        config = POLISH_SCHEMA.load(values=flatten(settings))
    except ConfigError as error:
        raise Fr5AdmittanceError(
            f"log file {name!r} holds settings this version cannot read: {error}"
        ) from None
    robot = load_robot(
        config["robot.name"],
        tool=True,
        tool_offset=config["robot.tool_offset"],
        tool_mass=config["robot.tool_mass"],
        tool_parent=config["robot.tool_parent"] or None,
        home=config["robot.home"] or None,
    )
    check_channels(channels, robot.nq, name)
    surface = workpiece_from(config).actual
    return replay_to_html(replay_arrays(channels), robot, surface, out)


def _main(args: argparse.Namespace) -> int:
    written = replay_log(args.log, args.html)
    print(f"replay: wrote {written}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> Any:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser(
        "replay",
        help="write a polish log as a self-contained HTML 3-D replay",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("log", metavar="LOG", help="a log.npz written by `fr5-admittance polish`")
    parser.add_argument(
        "--html",
        metavar="OUT.html",
        type=path_argument,
        help="where to write (default: replay.html next to LOG)",
    )
    parser.set_defaults(func=_main)
    return parser
