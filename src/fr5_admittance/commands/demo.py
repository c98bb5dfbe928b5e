"""``fr5-admittance demo``: the paper reproduction, then one whole-arm polishing run, in one go.

1. the paper's simulation (Fig. 5 TD, AC/AAC/TD+AAC on plane, slope and sine), figures and
   ``paper.json`` under ``OUT/paper/``, with the paper's claims checked one by one;
2. the ``freeform`` scenario (a raster over a curved part) on the simulated FR5 with TD+AAC:
   log, plots and an offline HTML 3-D replay under ``OUT/polish/``, on the kinematic plant
   or, with ``--plant mujoco``, on the MuJoCo one;
3. a short summary on stdout, every file written, and ``OUT/summary.json`` with the metrics.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._output import check_folder, path_argument
from ..paper.settings import load_settings
from ..plants.registry import PLANTS
from ..runs import load_scenario
from ..status import describe, exit_code
from .polish import run_polish

__all__ = [
    "DEFAULT_OUT",
    "POLISH_CONTROLLER",
    "POLISH_SCENARIO",
    "QUICK_PAPER",
    "QUICK_POLISH",
    "format_summary",
    "register",
    "run_demo",
]

#: Where the demo writes unless ``--out`` is given (relative to the working directory).
DEFAULT_OUT = Path("results")
#: The whole-arm run: a raster over a convex cylinder reads best in 3-D (tool tilting).
POLISH_SCENARIO = "freeform"
POLISH_CONTROLLER = "TD+AAC"
#: ``--quick`` overrides: a smoke run whose numbers mean nothing (tests, CI).
QUICK_PAPER = ("sim.duration=1.0", "sim.steady_window=0.5")
QUICK_POLISH = (
    "path.length=0.02",
    "path.width=0.025",
    "path.dwell=0.5",
    "sim.dt=0.002",
    "sim.steady_window=0.5",
)


def _finite(value: Any) -> Any:
    return None if isinstance(value, float) and not math.isfinite(value) else value


def run_demo(
    out: Path = DEFAULT_OUT,
    quick: bool = False,
    say: Callable[[str], None] | None = None,
    plant: str | None = None,
) -> dict[str, Any]:
    """Run the paper reproduction and the whole-arm run; write everything under ``out``.

    Args:
        out: the output folder (``paper/``, ``polish/`` and ``summary.json`` go there).
        quick: shortened runs (:data:`QUICK_PAPER`, :data:`QUICK_POLISH`) for smoke tests.
        say: called with progress lines (default: print on stderr).
        plant: ``plant.kind`` of the whole-arm run (the scenario's, kinematic, by default).

    Returns:
        The summary, as written to ``out/summary.json``; ``files`` lists every file written.
    """
    say = say or (lambda line: print(line, file=sys.stderr, flush=True))
    out = check_folder(Path(out), "--out")
    overrides = QUICK_POLISH if quick else ()
    # the whole-arm run's settings are checked before the paper's part starts
    polish_config = load_scenario(POLISH_SCENARIO, POLISH_CONTROLLER, overrides, plant)
    started = time.perf_counter()
    files: dict[str, str] = {}
    try:
        return _run(out, quick, say, started, files, polish_config)
    except KeyboardInterrupt as interrupt:
        detail = str(interrupt) or "interrupted"
        kept = ", ".join(files.values()) or "nothing"
        raise KeyboardInterrupt(f"demo {detail}; the demo had saved: {kept}") from None


def _run(
    out: Path, quick: bool, say, started: float, files: dict[str, str], config
) -> dict[str, Any]:
    """The demo's two parts; ``files`` collects every file written, as it is written."""
    from ..paper.report import paper_claims, to_json, write_figures
    from ..paper.runs import reproduce

    say("demo 1/2: the paper's simulation (Fig. 5, Figs. 7-9)")
    settings = load_settings(overrides=QUICK_PAPER if quick else ())
    rep = reproduce(settings, progress=say)
    paper_dir = out / "paper"
    for name, path in write_figures(rep, paper_dir).items():
        files[f"paper_{name}"] = str(path)
    paper_json = paper_dir / "paper.json"
    paper_json.write_text(json.dumps(to_json(rep), indent=2, allow_nan=False) + "\n")
    files["paper_json"] = str(paper_json)
    claims = paper_claims(rep)
    paper_s = time.perf_counter() - started

    plant = config["plant.kind"]
    say(f"demo 2/2: whole-arm polishing, {POLISH_SCENARIO} with {POLISH_CONTROLLER} on {plant}")
    polish_started = time.perf_counter()
    overrides = QUICK_POLISH if quick else ()
    polish = run_polish(
        POLISH_SCENARIO,
        overrides,
        out / "polish",
        POLISH_CONTROLLER,
        viz="html",
        plant=plant,
    )
    polish_s = time.perf_counter() - polish_started
    for name, path in polish["files"].items():
        files[f"polish_{name}"] = path

    summary_path = out / "summary.json"
    files["summary"] = str(summary_path)
    metrics = {k: _finite(v) for k, v in polish.items() if k != "files"}
    summary: dict[str, Any] = {
        "quick": quick,
        "paper": {
            "claims_met": sum(c["met"] for c in claims),
            "claims": len(claims),
            "checks": claims,
            "seconds": paper_s,
        },
        "polish": {**metrics, "force_N": config["setpoint.force"], "seconds": polish_s},
        "seconds": time.perf_counter() - started,
        "files": files,
    }
    summary_path.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    return summary


def _num(value: Any, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def format_summary(summary: dict[str, Any]) -> str:
    """Return the demo's short human-readable summary and its file list."""
    paper, arm = summary["paper"], summary["polish"]
    quick = " (--quick: shortened runs, numbers not meaningful)" if summary["quick"] else ""
    lines = [
        "",
        f"demo summary{quick}",
        f"  paper (1-D, Figs. 5, 7-9): {paper['claims_met']}/{paper['claims']} claims met "
        f"in {paper['seconds']:.1f} s",
    ]
    for c in paper["checks"]:
        mark = "ok  " if c["met"] else "MISS"
        lines.append(f"    {mark} {c['claim']}: paper {c['paper']}, ours {c['ours']}")
    lines += [
        f"  arm ({arm['scenario']}, {arm['controller']}, FR5, {arm['plant']} plant): "
        f"{arm['status']} "
        f"in {arm['seconds']:.1f} s",
        f"    force: set {_num(arm.get('force_N'), 'g')} N,"
        f" peak {_num(arm.get('peak_N'), '.2f')} N,"
        f" steady band ±{_num(arm.get('steady_state_band_N'), '.3f')} N,"
        f" rms error {_num(arm.get('rms_N'), '.3f')} N",
        f"    path error (tangential): rms {_num(arm.get('path_error_rms_mm'), '.4f')} mm, "
        f"max {_num(arm.get('path_error_max_mm'), '.4f')} mm",
        f"    IK per tick: median {_num(arm.get('ik_median_us'), '.0f')} us, "
        f"p99 {_num(arm.get('ik_p99_us'), '.0f')} us; "
        f"{_num(arm.get('ticks_per_s'), '.0f')} ticks/s",
        f"  total {summary['seconds']:.1f} s",
        "files written:",
    ]
    width = max(len(k) for k in summary["files"])
    lines += [f"  {k:<{width}}  {v}" for k, v in summary["files"].items()]
    html = summary["files"].get("polish_html")
    if html:
        lines.append(f"open {html} in a browser for the 3-D replay (time slider: Animations)")
    return "\n".join(lines)


def _main(args: argparse.Namespace) -> int:
    try:
        summary = run_demo(args.out, quick=args.quick, plant=args.plant)
    except KeyboardInterrupt as interrupt:
        print(f"error: {interrupt}", file=sys.stderr)
        return exit_code("interrupted")
    print(format_summary(summary))
    status = summary["polish"]["status"]
    if status != "completed":
        print(f"error: the whole-arm run ended {status}: {describe(status)}", file=sys.stderr)
        return exit_code(status)
    paper = summary["paper"]
    if not summary["quick"] and paper["claims_met"] < paper["claims"]:
        print(
            f"error: {paper['claims'] - paper['claims_met']} of the paper's claims are not met",
            file=sys.stderr,
        )
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command."""
    parser = subparsers.add_parser(
        "demo",
        help="paper reproduction + one whole-arm polishing run with a 3-D replay (start here)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--out",
        type=path_argument,
        default=DEFAULT_OUT,
        help=f"output folder (default {DEFAULT_OUT}/)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="shortened runs for a smoke test (numbers not meaningful)",
    )
    parser.add_argument(
        "--plant",
        metavar="KIND",
        help="the plant of the whole-arm run: " + ", ".join(PLANTS.names()),
    )
    parser.set_defaults(func=_main)
