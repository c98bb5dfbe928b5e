"""``fr5-admittance polish``: run one whole-arm polishing scenario, simulated or on the FR5.

Loads a shipped scenario (or a TOML file), applies ``--controller`` and ``--set``, checks
everything it can before the run (settings, paths, the output folder, the run's size), runs
the loop with a progress bar and writes into ``OUT/SCENARIO-ROBOT-PLANT-CONTROLLER/``:

    log.npz        every channel per tick (one tick in log.every), the settings and status
    log.csv        the same as CSV (unless log.csv = false)
    summary.json   the metrics and status (the keys of --json), the files written
    force.png      force against time (setpoints, force limit, where an abort happened)
    path.png       the tool path against the plan
    joints.png     each joint between its limits (these three unless log.plots = false)
    replay.html    the 3-D replay (with --viz html)

OUT is ``--out`` (default ``results/polish``). It prints a summary, or one JSON object with
``--json``. Every run ends with a status, in the log, the summary and the exit code: 0
completed; 3 aborted_force_limit, 4 sensor_fault, 5 solver_failure, 6 workspace_violation,
7 unreachable, 8 no_contact, 9 force_not_reached, 10 contact_lost (each says what happened in
``status_message`` and ``reason``); on a robot also 11 safety_stop, 12 robot_error,
13 connection_lost, 14 deadline_missed, 15 robot_not_ready; 1 failed (an unexpected error:
the ticks run so far are saved); 130 interrupted (Ctrl-C: what was saved, and where, is said
on stderr). Bad input is refused before the run: one line on stderr, exit code 2.

``--robot fr5://HOST[:PORT]`` drives the real FR5 (``plant.kind = "fr5"``) through its
controller's XML-RPC interface, paced in wall-clock time at ``sim.dt``; the workpiece
(``workpiece.*``) is then in the robot's base frame, and the summary's ``realtime`` key holds
the deadline statistics. ``--dry-run`` with it connects, reads the joints and the force,
checks the limits, the workspace and the arm at the first path pose, prints a report and
moves nothing (exit 0 if the robot is ready, else the status the run would end with).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._output import DeferredInterrupt, check_folder, path_argument, safe_name
from .._progress import ProgressBar
from ..config import scenario_names
from ..control.registry import controller_kinds
from ..errors import Fr5AdmittanceError
from ..plants.registry import PLANTS
from ..runs import SUMMARY_KEYS, load_scenario, summary_of
from ..sim.log import atomic_write
from ..sim.setup import validate
from ..status import ABORT_STATUSES, EXIT_CODES, PLANT_STATUSES, WATCHDOG_STATUSES, exit_code

__all__ = [
    "DEFAULT_OUT",
    "SUMMARY_KEYS",
    "register",
    "robot_overrides",
    "run_dry",
    "run_folder",
    "run_polish",
]

#: Where ``polish`` writes when ``--out`` is not given.
DEFAULT_OUT = Path("results/polish")
#: The plant every run here drives: the kinematic arm with the spring contact.
PLANT = "kinematic"
#: Rows of the log the plots draw at most (every s-th row of a longer log).
PLOT_ROWS = 200_000


def run_folder(out: Path, scenario: str, robot: str, plant: str, controller: str) -> Path:
    """Return the folder of one run: ``out/SCENARIO-ROBOT-PLANT-CONTROLLER``."""
    parts = (Path(scenario).stem, Path(robot).stem, plant, controller)
    return Path(out) / "-".join(safe_name(p) for p in parts)


def robot_overrides(robot: str, plant: str | None) -> list[str]:
    """Return the ``--set`` overrides of ``--robot fr5://HOST[:PORT]`` (plant, host, port).

    Raises:
        ConfigError: not such an address, or another ``--plant`` given with it.
    """
    from ..errors import ConfigError
    from ..plants.fr5_protocol import parse_robot_url

    try:
        host, port = parse_robot_url(robot)
    except ValueError as error:
        raise ConfigError(f"--robot {robot!r}: {error}") from None
    if plant not in (None, "fr5"):
        raise ConfigError(
            f"--robot {robot} drives the real FR5 (plant fr5): --plant {plant!r} cannot go with it"
        )
    return ['plant.kind="fr5"', f'fr5.host="{host}"', f"fr5.port={port}"]


def run_dry(
    scenario: str,
    overrides: tuple[str, ...] = (),
    controller: str | None = None,
    allow_unstable: bool = False,
) -> dict[str, Any]:
    """Dry run on the FR5 (``--dry-run``): check the run's settings, look at the robot.

    Builds the run as :func:`run_polish` does (every setting is checked first), then asks
    the robot what the run would need without moving it
    (:func:`~fr5_admittance.plants.fr5_dry_run.dry_run`); returns its report. Nothing is
    written.

    Raises:
        Fr5AdmittanceError: bad input, or a plant other than ``fr5``.
    """
    from ..errors import ConfigError

    config = load_scenario(scenario, controller, tuple(overrides))
    if config["plant.kind"] != "fr5":
        raise ConfigError(
            "--dry-run looks at a real robot: give it --robot fr5://HOST[:PORT] (plant.kind "
            f"is {config['plant.kind']!r})"
        )
    checked = validate(config, allow_unstable)
    from ..plants.fr5_dry_run import dry_run
    from ..sim.scenario import build

    return dry_run(build(config, allow_unstable, validated=checked))


def run_polish(
    scenario: str,
    overrides: tuple[str, ...] = (),
    out: Path | None = None,
    controller: str | None = None,
    quiet: bool = False,
    allow_unstable: bool = False,
    viz: str | None = None,
    force: bool = False,
    warn: Callable[[str], None] | None = None,
    plant: str | None = None,
) -> dict[str, Any]:
    """Run one scenario; write its files (see the module doc); return the JSON summary.

    Args:
        scenario: a shipped arm scenario's name or a TOML file.
        overrides: ``key=value`` settings.
        out: the folder the run's folder goes in (default :data:`DEFAULT_OUT`).
        controller: ``controller.kind`` to use.
        quiet: no progress bar.
        allow_unstable: run settings the stability check rejects.
        viz: ``"live"`` (meshcat while running) or ``"html"`` (a replay file).
        force: run a run far larger than usual (see ``sim.resources``).
        warn: called with each warning about the settings (default: stderr).
        plant: ``plant.kind`` to drive (the scenario's by default).

    The summary's ``status`` says how the run ended. On Ctrl-C ``KeyboardInterrupt`` is
    raised with a message saying what was saved and where (nothing, during set-up).

    Raises:
        Fr5AdmittanceError: bad input, found before the run.
        KeyboardInterrupt: Ctrl-C.
    """
    warn = warn or (lambda line: print(f"warning: {line}", file=sys.stderr))
    try:
        config = load_scenario(scenario, controller, tuple(overrides), plant)
        name = Path(scenario).stem
        kind = config["controller.kind"]
        folder = run_folder(
            out or DEFAULT_OUT, name, config["robot.name"], config["plant.kind"], kind
        )
        check_folder(folder, "--out")
        checked = validate(config, allow_unstable, force, folder)  # before the heavy imports
        from ..sim.scenario import build

        loop = build(config, allow_unstable, force, folder, validated=checked)
    except KeyboardInterrupt:
        raise KeyboardInterrupt(
            "interrupted during set-up, before the run started: nothing was saved"
        ) from None
    for line in loop.warnings:
        warn(line)
    loop.open_log(spool_dir=folder / ".spool", every=config["log.every"])
    live = None
    if viz == "live":
        from ..viz.run import live_view_for

        live = live_view_for(loop)
    bar = ProgressBar(f"polish {name} {kind}", enabled=not quiet)
    start = time.perf_counter()
    failure: Exception | None = None
    try:
        loop.run(progress=bar, on_tick=live)
    except KeyboardInterrupt:
        _ended(loop, "interrupted", "Ctrl-C")
    except Exception as error:  # keep the ticks run so far, then report it (below)
        failure = error
        _ended(loop, "failed", str(error))
    elapsed = time.perf_counter() - start
    loop.log.meta.update(
        scenario=name,
        robot=config["robot.name"],
        plant=config["plant.kind"],
        controller=kind,
        settings=config.as_nested(),
    )
    summary = summary_of(loop, name, config, elapsed)
    bar.close(summary["status"])
    saved = _write(loop, summary, folder, config, viz)
    if failure is not None:
        where = f"the ticks run so far are saved in {saved['log_npz']}"
        if isinstance(failure, Fr5AdmittanceError):
            raise Fr5AdmittanceError(f"{failure} (at tick {loop.log.ticks}; {where})") from failure
        raise RuntimeError(f"the run failed at tick {loop.log.ticks}; {where}") from failure
    if summary["status"] == "interrupted":
        raise KeyboardInterrupt(
            f"interrupted at tick {loop.log.ticks} of {loop.ticks}; the ticks run so far are "
            f"saved in {saved['log_npz']} (status interrupted; summary {saved['summary']})"
        )
    return summary


def _ended(loop: Any, status: str, reason: str) -> None:
    """Record a run that stopped at its current tick (the tick that did not finish)."""
    k = loop.log.ticks
    loop.log.meta.update(status=status, status_tick=k, status_time_s=k * loop.dt, reason=reason)


def _remove_previous_run(folder: Path) -> None:
    """Delete the files an earlier run of the same name listed in its ``summary.json``.

    A run replaces the whole earlier run, so no plot or replay of another run is left beside
    the new summary. Only files the earlier summary names, inside ``folder``, are removed.
    """
    try:
        files = json.loads((folder / "summary.json").read_text()).get("files", {})
    except (OSError, ValueError, AttributeError):
        return
    if not isinstance(files, dict):
        return
    for path in files.values():
        target = Path(str(path))
        if target.parent.resolve() == folder.resolve() and target.is_file():
            target.unlink(missing_ok=True)


def _write(loop: Any, summary: dict[str, Any], folder: Path, config, viz) -> dict[str, str]:
    """Write the run's files, log first; return ``{name: path}``; say what a Ctrl-C left."""
    saved: dict[str, str] = {}
    summary["files"] = saved
    log = loop.log
    title = f"{summary['scenario']}, {summary['controller']}, {summary['robot']}"
    event = None
    ended_early = (*ABORT_STATUSES, *PLANT_STATUSES, *WATCHDOG_STATUSES, "interrupted", "failed")
    if summary["status"] in ended_early:
        when = summary["status_time_s"]
        if when is None:
            when = max(0, log.ticks - 1) * loop.dt
        event = (when, f"{summary['status']} at {when:.3g} s")

    def write_summary() -> Path:
        text = json.dumps(summary, indent=2) + "\n"
        return atomic_write(folder / "summary.json", lambda f: f.write(text), text=True)

    def write_log() -> Path:
        return log.save_npz(folder / "log.npz")

    def write_csv() -> Path | None:
        return log.save_csv(folder / "log.csv") if config["log.csv"] else None

    def write_plots() -> dict[str, Path]:
        if not config["log.plots"]:
            return {}
        from ..analysis.arm_plots import write_run_plots

        data = log.sampled(PLOT_ROWS)
        limits = loop.robot.limits
        return write_run_plots(
            data, limits.lower, limits.upper, title, folder, summary["force_limit_N"], event
        )

    def write_html() -> Path:
        from ..viz.run import replay_loop

        return replay_loop(loop, folder / "replay.html")

    steps: list[tuple[str, Callable[[], Any]]] = [
        ("log_npz", write_log),
        ("summary", write_summary),
        ("log_csv", write_csv),
        ("plots", write_plots),
    ]
    if viz == "html":
        steps.append(("html", write_html))
    folder.mkdir(parents=True, exist_ok=True)
    _remove_previous_run(folder)
    left: list[str] = []
    with DeferredInterrupt() as interrupt:
        try:
            for key, step in steps:
                if interrupt.pending:
                    left.append(key)
                    continue
                written = step()
                if isinstance(written, dict):
                    saved.update({k: str(v) for k, v in written.items()})
                elif written is not None:
                    saved[key] = str(written)
            if "summary" in saved:  # again, listing every file written (all, unless stopped)
                write_summary()
        finally:
            log.close()
    if interrupt.pending:
        kept = ", ".join(saved.values()) or "nothing"
        rest = f"not written: {', '.join(left)}" if left else "every file was written"
        raise KeyboardInterrupt(
            f"interrupted while writing the results of a run that ended {summary['status']}: "
            f"saved {kept}; {rest}"
        )
    return saved


def _fmt(value: Any) -> str:
    if value is None:
        return "n/a"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _print_summary(summary: dict[str, Any]) -> None:
    keys = [k for k in summary if k != "files"]
    width = max(len(k) for k in keys)
    for key in keys:
        print(f"  {key:<{width}}  {_fmt(summary[key])}")
    print("files:")
    for key, path in summary["files"].items():
        print(f"  {key:<8} {path}")


def _print_dry_run(report: dict[str, Any]) -> None:
    print(f"dry run on {report['robot']}: {'ready' if report['ready'] else 'NOT ready'}")
    for check in report["checks"]:
        print(f"  {'ok  ' if check['ok'] else 'FAIL'} {check['name']:<12} {check['detail']}")
    for key in ("joints_deg", "start_joints_deg", "wrench", "tip_m", "tip_to_first_pose_mm"):
        value = report[key]
        text = (
            "n/a"
            if value is None
            else (
                ", ".join(f"{v:.4g}" for v in value) if isinstance(value, list) else f"{value:.4g}"
            )
        )
        print(f"  {key:<22} {text}")
    for note in report["notes"]:
        print(f"  note: {note}")


def _main(args: argparse.Namespace) -> int:
    sets = list(args.set)
    plant = args.plant
    if args.robot is not None:
        sets += robot_overrides(args.robot, args.plant)
        plant = None
    if args.dry_run:
        report = run_dry(args.scenario, tuple(sets), args.controller, args.allow_unstable)
        if args.json:
            print(json.dumps(report))
        else:
            _print_dry_run(report)
        failed = [check for check in report["checks"] if not check["ok"]]
        if failed:
            first = failed[0]
            print(
                f"error: dry run on {args.robot}: not ready ({report['status']}): "
                f"{first['name']}: {first['detail']}",
                file=sys.stderr,
            )
        return exit_code(report["status"])
    try:
        summary = run_polish(
            args.scenario,
            tuple(sets),
            args.out,
            args.controller,
            quiet=args.json,
            allow_unstable=args.allow_unstable,
            viz=args.viz,
            force=args.force,
            plant=plant,
        )
    except KeyboardInterrupt as interrupt:
        print(f"error: {interrupt}", file=sys.stderr)
        return EXIT_CODES["interrupted"]
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary)
    if summary["status"] != "completed":
        print(
            f"error: run ended with status {summary['status']}: {summary['status_message']}"
            + (f" ({summary['reason']})" if summary["reason"] else ""),
            file=sys.stderr,
        )
    return exit_code(summary["status"])


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``polish`` sub-command."""
    parser = subparsers.add_parser(
        "polish",
        help="run a whole-arm polishing scenario on the simulated FR5 or the real one",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--scenario",
        required=True,
        help="a shipped scenario (" + ", ".join(scenario_names(arm=True)) + ") or a .toml file",
    )
    parser.add_argument(
        "--controller",
        metavar="KIND",
        help="override the controller: " + ", ".join(controller_kinds()),
    )
    parser.add_argument(
        "--plant", metavar="KIND", help="override the plant: " + ", ".join(PLANTS.names())
    )
    parser.add_argument(
        "--robot",
        metavar="fr5://HOST[:PORT]",
        help="drive the real FR5 through its controller (port 20003 by default); the "
        "workpiece is in the robot's base frame",
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="with --robot: connect, read and check everything, move nothing",
    )
    parser.add_argument(
        "--out",
        type=path_argument,
        help=f"folder the run's folder SCENARIO-ROBOT-PLANT-CONTROLLER goes in "
        f"(default {DEFAULT_OUT})",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a setting"
    )
    parser.add_argument("--viz", choices=("live", "html"), help="meshcat view or HTML replay")
    parser.add_argument(
        "--allow-unstable", action="store_true", help="run settings the stability check rejects"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="run a run estimated longer than an hour or larger than 4 GB (the log then "
        "streams to disk)",
    )
    parser.set_defaults(func=_main)
