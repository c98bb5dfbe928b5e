"""``fr5-admittance polish``: run one whole-arm polishing scenario on the simulated FR5.

Loads a shipped scenario (or a TOML file), applies ``--controller`` and ``--set``, runs the
loop with a progress bar, writes the per-tick log (``.npz`` and ``.csv``), PNG plots and a
metrics JSON into ``--out``, prints a summary (or one JSON object with ``--json``), and can
show the run in meshcat (``--viz live``) or export an offline HTML replay (``--viz html``).

Every run ends with a status, written to the log's meta, the JSON summary and the exit code:
0 completed, 3 aborted_force_limit, 4 sensor_fault, 5 solver_failure, 6 workspace_violation,
7 unreachable, 130 interrupted (Ctrl-C: the ticks run so far are saved, and the message says
where). Bad input (settings, an unstable loop, a path outside the workspace or out of reach)
is found before the run starts: one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from .._progress import ProgressBar
from ..analysis.arm_plots import write_run_plots
from ..config import scenario_names, scenario_path
from ..control import CONTROLLER_KINDS
from ..errors import Fr5AdmittanceError
from ..sim.arm_settings import POLISH_SCHEMA
from ..sim.safety import EXIT_CODES
from ..sim.scenario import build, summarise

__all__ = ["register", "run_polish"]

#: Where ``polish`` writes when ``--out`` is not given.
DEFAULT_OUT = Path("results/polish")


def run_polish(
    scenario: str,
    overrides: tuple[str, ...] = (),
    out: Path | None = None,
    controller: str | None = None,
    quiet: bool = False,
    allow_unstable: bool = False,
    viz: str | None = None,
) -> dict[str, Any]:
    """Run one scenario; write its files under ``out``; return the JSON summary.

    The summary's ``status`` says how the run ended (see the module doc). On Ctrl-C the log,
    plots and summary of the ticks run so far are written first, then ``KeyboardInterrupt``
    is raised again with the log's path in its message.
    """
    sets = list(overrides)
    if controller is not None:
        sets.append(f'controller.kind="{controller}"')
    config = POLISH_SCHEMA.load(scenario_path(scenario), sets)
    name = Path(scenario).stem
    kind = config["controller.kind"]
    out = (out or DEFAULT_OUT) / f"{name}-{kind.replace('+', '')}"
    loop = build(config, allow_unstable=allow_unstable)
    live = None
    if viz == "live":
        from ..viz.run import live_view_for

        live = live_view_for(loop)
    bar = ProgressBar(f"polish {name} {kind}", enabled=not quiet)
    start = time.perf_counter()
    interrupted = False
    failure: Exception | None = None
    try:
        loop.run(progress=bar, on_tick=live)
    except KeyboardInterrupt:
        interrupted = True
    except Exception as error:  # keep the ticks run so far, then report it (below)
        failure = error
    elapsed = time.perf_counter() - start
    if interrupted:
        loop.log.meta.update(status="interrupted", status_tick=loop.log.count)
    if failure is not None:
        loop.log.meta.update(status="failed", status_tick=loop.log.count, reason=str(failure))
    status = loop.log.meta.get("status", "completed")
    bar.close(status)
    loop.log.meta.update(scenario=name, controller=kind, settings=config.as_nested())
    npz, csv = loop.log.save(out / "log")
    summary: dict[str, Any] = {"scenario": name, "controller": kind, "status": status}
    for key in ("status_tick", "status_time_s", "reason"):
        if key in loop.log.meta:
            summary[key] = loop.log.meta[key]
    summary["ticks"] = loop.log.count
    summary.update(summarise(loop, config["sim.steady_window"]))
    summary["ticks_per_s"] = loop.log.count / elapsed if elapsed > 0 else None
    files = {"log_npz": npz, "log_csv": csv}
    files.update(
        write_run_plots(
            loop.log.view(),
            loop.robot.limits.lower,
            loop.robot.limits.upper,
            f"{name}, {kind}",
            out,
        )
    )
    if viz == "html":
        from ..viz.run import replay_loop

        files["html"] = replay_loop(loop, out / "replay.html")
    summary["files"] = {k: str(v) for k, v in files.items()}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    summary["files"]["summary"] = str(out / "summary.json")
    if failure is not None:
        saved = f"the ticks run so far are saved in {npz}"
        if isinstance(failure, Fr5AdmittanceError):
            raise type(failure)(f"{failure} (at tick {loop.log.count}; {saved})") from failure
        raise RuntimeError(f"the run failed at tick {loop.log.count}; {saved}") from failure
    if interrupted:
        raise KeyboardInterrupt(
            f"interrupted at tick {loop.log.count} of {loop.ticks}; the ticks run so far are "
            f"saved in {npz} (summary {out / 'summary.json'})"
        )
    return summary


def _print_summary(summary: dict[str, Any]) -> None:
    def fmt(value: Any) -> str:
        return f"{value:.4g}" if isinstance(value, float) else str(value)

    keys = [k for k in summary if k != "files"]
    width = max(len(k) for k in keys)
    for key in keys:
        print(f"  {key:<{width}}  {fmt(summary[key])}")
    print("files:")
    for key, path in summary["files"].items():
        print(f"  {key:<8} {path}")


def _main(args: argparse.Namespace) -> int:
    try:
        summary = run_polish(
            args.scenario,
            tuple(args.set),
            Path(args.out) if args.out else None,
            args.controller,
            quiet=args.json,
            allow_unstable=args.allow_unstable,
            viz=args.viz,
        )
    except KeyboardInterrupt as interrupt:
        print(f"error: {interrupt}", file=sys.stderr)
        return EXIT_CODES["interrupted"]
    if args.json:
        print(json.dumps(summary))
    else:
        _print_summary(summary)
    if summary["status"] != "completed":
        reason = summary.get("reason", "")
        print(f"error: run ended with status {summary['status']}: {reason}", file=sys.stderr)
    return EXIT_CODES.get(summary["status"], 1)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``polish`` sub-command."""
    parser = subparsers.add_parser(
        "polish",
        help="run a whole-arm polishing scenario on the simulated FR5",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--scenario",
        required=True,
        help="a shipped scenario (" + ", ".join(scenario_names()) + ") or a .toml file",
    )
    parser.add_argument("--controller", choices=CONTROLLER_KINDS, help="override the controller")
    parser.add_argument("--out", help=f"output folder (default {DEFAULT_OUT}/NAME-CONTROLLER)")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a setting"
    )
    parser.add_argument("--viz", choices=("live", "html"), help="meshcat view or HTML replay")
    parser.add_argument(
        "--allow-unstable", action="store_true", help="run settings the stability check rejects"
    )
    parser.set_defaults(func=_main)
