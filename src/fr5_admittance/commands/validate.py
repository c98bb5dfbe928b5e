"""``fr5-admittance validate``: every shipped arm scenario x controller on each plant, side by side.

Runs each shipped whole-arm scenario with each of the paper's controllers on the kinematic
plant (kinematic arm, spring contact) and on the MuJoCo plant (dynamic arm, tool mass on the
sensor, sprung tip on MuJoCo geometry, position servos), in memory, and prints what each run
did to the part: peak, overshoot, steady band and RMS error of the TRUE contact force along
the tool (the plant's ground truth, not the sensor), the tangential path error, the smallest
joint margin, the wall time and the real-time factor (simulated over wall seconds).

``--json`` prints ``{"validate": [{scenario, controller, plant, status, peak_N, overshoot_N,
steady_state_band_N, rms_N, path_error_rms_mm, realtime_factor, ...}, ...]}`` (the force
keys are the true force's; ``*_measured_N`` the sensor's). Every run is checked before the
first starts (bad input: one line, exit 2) and the whole is estimated: its estimate is said
on stderr, and one longer than an hour is refused without ``--force``. ``--update-readme
README.md`` rewrites the README's comparison block (no timings in it: a test keeps it equal
to what this command generates). Ctrl-C stops it: the rows finished so far are printed, the
README is left as it was, exit 130. Exit code 0 if every run completed, else 1.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .._readme import (
    add_update_readme_argument,
    block_of,
    check_readme,
    markers,
    update_block,
    update_line,
)
from ..config import scenario_names
from ..control.registry import controller_kinds
from ..errors import ConfigError, Fr5AdmittanceError
from ..plants.registry import PLANTS
from .table import TABLE_CONTROLLERS

__all__ = [
    "JSON_KEYS",
    "README_BLOCK",
    "VALIDATE_PLANTS",
    "plan_runs",
    "readme_block",
    "readme_block_of",
    "register",
    "row_of",
    "run_validate",
    "table",
]

#: The plants compared, in the order of the table.
VALIDATE_PLANTS = ("kinematic", "mujoco")
#: The README block this command owns.
README_BLOCK = "validate-table"
#: The keys of a ``--json`` row, in order (the force metrics are the true force's).
JSON_KEYS = (
    "scenario",
    "controller",
    "plant",
    "status",
    "peak_N",
    "overshoot_N",
    "steady_state_band_N",
    "rms_N",
    "path_error_rms_mm",
    "realtime_factor",
    "min_joint_margin_rad",
    "max_joint_speed_ratio",
    "peak_measured_N",
    "steady_state_band_measured_N",
    "wall_s",
    "simulated_s",
)
#: True-force summary keys -> the row's keys.
_TRUE = {
    "peak_true_N": "peak_N",
    "overshoot_true_N": "overshoot_N",
    "steady_state_band_true_N": "steady_state_band_N",
    "rms_true_N": "rms_N",
}


def row_of(summary: dict[str, Any], dt: float) -> dict[str, Any]:
    """Return the validate row of a run's summary (``polish --json``'s keys) at period ``dt``."""
    row: dict[str, Any] = dict.fromkeys(JSON_KEYS)
    for key in ("scenario", "controller", "plant", "status", "path_error_rms_mm"):
        row[key] = summary[key]
    for key in ("min_joint_margin_rad", "max_joint_speed_ratio"):
        row[key] = summary[key]
    for source, key in _TRUE.items():
        row[key] = summary[source]
    row["peak_measured_N"] = summary["peak_N"]
    row["steady_state_band_measured_N"] = summary["steady_state_band_N"]
    rate = summary.get("ticks_per_s")
    row["simulated_s"] = summary["ticks"] * dt
    if rate:
        row["realtime_factor"] = rate * dt
        row["wall_s"] = summary["ticks"] / rate
    return row


def plan_runs(
    scenarios: Sequence[str],
    controllers: Sequence[str],
    plants: Sequence[str],
    overrides: Sequence[str] = (),
) -> list[tuple[str, str, str, Any, float]]:
    """Check every run before any starts; return ``(scenario, controller, plant, config, s)``.

    ``s`` is the run's estimated wall time [s] (``sim.setup.estimate``).

    Raises:
        Fr5AdmittanceError: a run's settings are refused (the message names the run).
    """
    from ..runs import load_scenario
    from ..sim.setup import estimate, validate

    runs = []
    for scenario in scenarios:
        for plant in plants:
            for controller in controllers:
                try:
                    config = load_scenario(scenario, controller, tuple(overrides), plant)
                    _, path, _ = validate(config, force=True)
                except Fr5AdmittanceError as error:
                    raise ConfigError(f"{scenario} {controller} on {plant}: {error}") from None
                runs.append((scenario, controller, plant, config, estimate(config, path).seconds))
    return runs


def run_validate(
    runs: Sequence[tuple[str, str, str, Any, float]],
    say: Callable[[str], None] | None = None,
    done: list[dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """Run the planned runs (see :func:`plan_runs`); return their rows (:data:`JSON_KEYS`).

    ``done`` (if given) collects the rows as they finish, so a caller still has them after
    a Ctrl-C.
    """
    from ..runs import summary_of
    from ..sim.scenario import build

    rows = [] if done is None else done
    for i, (scenario, controller, plant, config, _) in enumerate(runs):
        loop = build(config)
        start = time.perf_counter()
        loop.run()
        summary = summary_of(loop, Path(scenario).stem, config, time.perf_counter() - start)
        closer = getattr(loop.plant, "close", None)
        if closer is not None:
            closer()
        row = row_of(summary, config["sim.dt"])
        rows.append(row)
        if say is not None:
            say(
                f"validate {i + 1}/{len(runs)}: {scenario} {controller} on {plant}: "
                f"{row['status']} in {row['wall_s'] or 0.0:.1f} s "
                f"({_n(row['realtime_factor'], '.2f')}x real time)"
            )
    return rows


def _n(value: float | None, fmt: str, prefix: str = "") -> str:
    return "n/a" if value is None else prefix + format(value, fmt)


def table(rows: list[dict[str, Any]]) -> str:
    """Return the rows as a Markdown table, one row per run (timings included)."""
    lines = [
        "| scenario | controller | plant | status | peak [N] | overshoot [N] | band [N] "
        "| RMS [N] | path error RMS [mm] | min joint margin [rad] | wall [s] | x real time |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['plant']} | {r['status']} | "
            f"{_n(r['peak_N'], '.2f')} | {_n(r['overshoot_N'], '.2f')} | "
            f"{_n(r['steady_state_band_N'], '.3f', '±')} | {_n(r['rms_N'], '.3f')} | "
            f"{_n(r['path_error_rms_mm'], '.4f')} | {_n(r['min_joint_margin_rad'], '.2f')} | "
            f"{_n(r['wall_s'], '.1f')} | {_n(r['realtime_factor'], '.2f')} |"
        )
    return "\n".join(lines)


def _pair(a: dict | None, b: dict | None, key: str, fmt: str, prefix: str = "") -> str:
    left = "-" if a is None else _n(a[key], fmt, prefix)
    right = "-" if b is None else _n(b[key], fmt, prefix)
    return f"{left} / {right}"


def side_by_side(rows: list[dict[str, Any]]) -> str:
    """Return the README's Markdown table: per scenario and controller, kinematic / MuJoCo.

    Only what the runs did (no wall times, which are the machine's, not the code's).
    """
    by_run: dict[tuple[str, str], dict[str, dict]] = {}
    for r in rows:
        by_run.setdefault((r["scenario"], r["controller"]), {})[r["plant"]] = r
    lines = [
        "| scenario | controller | status | peak [N] | overshoot [N] | steady band [N] "
        "| RMS error [N] | path error RMS [mm] | min joint margin [rad] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (scenario, controller), plants in by_run.items():
        a, b = plants.get("kinematic"), plants.get("mujoco")
        lines.append(
            f"| {scenario} | {controller} | {_pair(a, b, 'status', '')} | "
            f"{_pair(a, b, 'peak_N', '.2f')} | {_pair(a, b, 'overshoot_N', '.2f')} | "
            f"{_pair(a, b, 'steady_state_band_N', '.3f', '±')} | {_pair(a, b, 'rms_N', '.3f')} | "
            f"{_pair(a, b, 'path_error_rms_mm', '.3f')} | "
            f"{_pair(a, b, 'min_joint_margin_rad', '.2f')} |"
        )
    return "\n".join(lines)


def readme_block(rows: list[dict[str, Any]]) -> str:
    """Return the README block (markers included) for these rows."""
    start, end = markers(README_BLOCK)
    return "\n".join(
        [
            start,
            "Generated by `fr5-admittance validate --update-readme README.md` (every shipped "
            "scenario with the paper's controllers, shipped settings; each cell kinematic / "
            "MuJoCo; forces are the true contact force along the tool); a test keeps it "
            "current.",
            "",
            side_by_side(rows),
            end,
        ]
    )


def readme_block_of(text: str) -> str:
    """Return the validate block (markers included) of a README's text, or '' if none."""
    return block_of(text, README_BLOCK)


def _check_choices(values: Sequence[str] | None, allowed: Sequence[str], option: str, what: str):
    for value in values or ():
        if value not in allowed:
            raise ConfigError(
                f"{option} {value!r} is not {what}: expected one of " + ", ".join(allowed)
            )


def _main(args: argparse.Namespace) -> int:
    from ..sim.resources import MAX_RUN_SECONDS, human_seconds

    arm = scenario_names(arm=True)
    _check_choices(args.controller, controller_kinds(), "--controller", "a registered controller")
    _check_choices(args.plant, PLANTS.names(), "--plant", "a registered plant")
    if args.update_readme is not None:
        check_readme(args.update_readme, README_BLOCK)
    scenarios = args.scenario or list(arm)
    controllers = args.controller or list(TABLE_CONTROLLERS)
    plants = args.plant or list(VALIDATE_PLANTS)
    if args.update_readme is not None and (
        args.scenario or args.controller or args.plant or args.set
    ):
        raise ConfigError(
            "--update-readme writes the README's table of every shipped scenario, controller "
            "and plant at shipped settings: it takes no --scenario, --controller, --plant or --set"
        )
    runs = plan_runs(scenarios, controllers, plants, args.set)
    seconds = sum(r[4] for r in runs)
    say = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    say(
        f"validate: {len(runs)} runs ({len(scenarios)} scenarios x {len(controllers)} "
        f"controllers x {len(plants)} plants), about {human_seconds(seconds)} estimated "
        "(conservative for an idle 2-core machine; a loaded one takes longer)"
    )
    if seconds > MAX_RUN_SECONDS and not args.force:
        raise ConfigError(
            f"validate: the {len(runs)} runs are estimated at about {human_seconds(seconds)}, "
            f"longer than {human_seconds(MAX_RUN_SECONDS)}: pass --force to run them, or pick "
            "--scenario / --controller / --plant"
        )
    rows: list[dict[str, Any]] = []
    started = time.perf_counter()
    try:
        run_validate(runs, say, rows)
    except KeyboardInterrupt:
        _print(rows, args.json)
        where = f"at run {len(rows) + 1} of {len(runs)}"
        kept = f"the {len(rows)} finished rows are printed above" if rows else "no run finished"
        readme = "; the README was not changed" if args.update_readme is not None else ""
        raise KeyboardInterrupt(
            f"validate interrupted {where}: {kept}; nothing was saved{readme}"
        ) from None
    took = human_seconds(time.perf_counter() - started)
    say(f"validate: {len(rows)} runs in {took} (estimated {human_seconds(seconds)})")
    if args.update_readme is not None:
        changed = update_block(args.update_readme, README_BLOCK, readme_block(rows))
        say(update_line("validate", args.update_readme, changed))
    _print(rows, args.json)
    failed = [r for r in rows if r["status"] != "completed"]
    for r in failed:
        say(f"error: {r['scenario']} {r['controller']} on {r['plant']} ended {r['status']}")
    return 1 if failed else 0


def _print(rows: list[dict[str, Any]], as_json: bool) -> None:
    if as_json:
        print(json.dumps({"validate": rows}))
    elif rows:
        print(table(rows))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``validate`` sub-command."""
    parser = subparsers.add_parser(
        "validate",
        help="every shipped whole-arm scenario x controller on the kinematic and MuJoCo plants",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--scenario",
        action="append",
        metavar="NAME",
        help="scenario(s) to run (default: every shipped one: "
        + ", ".join(scenario_names(arm=True))
        + "), or .toml files",
    )
    parser.add_argument(
        "--controller",
        action="append",
        metavar="KIND",
        help="controller(s) (default: " + ", ".join(TABLE_CONTROLLERS) + ")",
    )
    parser.add_argument(
        "--plant",
        action="append",
        metavar="KIND",
        help="plant(s) (default: " + ", ".join(VALIDATE_PLANTS) + ")",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a setting in every run",
    )
    add_update_readme_argument(parser, "comparison")
    parser.add_argument(
        "--force", action="store_true", help="run even if estimated longer than an hour"
    )
    parser.set_defaults(func=_main)
