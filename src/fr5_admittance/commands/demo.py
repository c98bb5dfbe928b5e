"""``fr5-admittance demo``: the paper reproduction, then one whole-arm polishing run, in one go.

1. the paper's simulation (Fig. 5 TD, AC/AAC/TD+AAC on plane, slope and sine), figures and
   ``paper.json`` under ``OUT/paper/``, with the paper's claims checked one by one;
2. the ``freeform`` scenario (a raster over a curved part) on the simulated FR5 with TD+AAC:
   log, plots and an offline HTML 3-D replay under ``OUT/polish/``;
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

from .._output import check_folder
from ..config import scenario_path
from ..sim.arm_settings import POLISH_SCHEMA
from ..sim.paper1d import SURFACES
from ..status import describe, exit_code
from .paper import PAPER_BANDS, Reproduction, load_settings, reproduce
from .paper import to_json as paper_to_json
from .paper import write_figures as write_paper_figures
from .polish import run_polish

__all__ = [
    "BAND_TOLERANCE",
    "DEFAULT_OUT",
    "POLISH_CONTROLLER",
    "POLISH_SCENARIO",
    "QUICK_PAPER",
    "QUICK_POLISH",
    "REACH_TOLERANCE",
    "format_summary",
    "paper_claims",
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
#: A Fig. 5 reach time meets the paper's 2*sqrt(step/r0) within this fraction.
REACH_TOLERANCE = 0.10
#: "No overshoot" (Fig. 5): at most this fraction of the step.
OVERSHOOT_TOLERANCE = 1e-3
#: An AC steady band meets the paper's value within this fraction (the paper reads its
#: bands off plots, to one or two digits); a TD+AAC band meets it if it is no wider.
BAND_TOLERANCE = 0.10


def paper_claims(rep: Reproduction) -> list[dict[str, Any]]:
    """Check the paper's Section III/V.A claims against a reproduction.

    Returns:
        One ``{"claim", "paper", "ours", "met"}`` dict per claim.
    """
    claims: list[dict[str, Any]] = []

    def claim(text: str, paper: str, ours: str, met: bool) -> None:
        claims.append({"claim": text, "paper": paper, "ours": ours, "met": bool(met)})

    for curve in rep.td:
        reach = curve.metrics.reach_time
        ok = (
            reach is not None
            and abs(reach - curve.expected_reach_time)
            <= REACH_TOLERANCE * curve.expected_reach_time
            and curve.metrics.overshoot <= OVERSHOOT_TOLERANCE
        )
        ours = "never" if reach is None else f"{reach:.2f} s"
        claim(
            f"Fig. 5: TD r0 = {curve.r0:g} reaches the step without overshoot",
            f"{curve.expected_reach_time:.2f} s",
            f"{ours}, overshoot {100 * curve.metrics.overshoot:.3f} %",
            ok,
        )
    for surface in SURFACES:
        runs = {k: rep.run(surface, k).metrics for k in ("AC", "AAC", "TD+AAC")}
        if any(m is None for m in runs.values()):
            claim(f"{surface}: peaks AAC > AC, TD+AAC < AAC", "yes", "diverged", False)
            continue
        ac, aac, td = (runs[k].peak for k in ("AC", "AAC", "TD+AAC"))
        claim(
            f"{surface}: peak AAC above AC, TD+AAC below AAC",
            "yes",
            f"{ac:.2f} / {aac:.2f} / {td:.2f} N",
            aac > ac and td < aac,
        )
    for surface in ("slope", "sine"):
        for kind in ("AC", "TD+AAC"):
            paper = PAPER_BANDS[(surface, kind)]
            metrics = rep.run(surface, kind).metrics
            if metrics is None:
                claim(f"{surface}: {kind} steady band", f"±{paper:g} N", "diverged", False)
                continue
            band = metrics.steady_state_band
            met = band <= paper if kind == "TD+AAC" else abs(band - paper) <= BAND_TOLERANCE * paper
            claim(f"{surface}: {kind} steady band", f"±{paper:g} N", f"±{band:.3f} N", met)
    return claims


def _finite(value: Any) -> Any:
    return None if isinstance(value, float) and not math.isfinite(value) else value


def run_demo(
    out: Path = DEFAULT_OUT,
    quick: bool = False,
    say: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the paper reproduction and the whole-arm run; write everything under ``out``.

    Args:
        out: the output folder (``paper/``, ``polish/`` and ``summary.json`` go there).
        quick: shortened runs (:data:`QUICK_PAPER`, :data:`QUICK_POLISH`) for smoke tests.
        say: called with progress lines (default: print on stderr).

    Returns:
        The summary, as written to ``out/summary.json``; ``files`` lists every file written.
    """
    say = say or (lambda line: print(line, file=sys.stderr, flush=True))
    out = check_folder(Path(out), "--out")
    started = time.perf_counter()
    files: dict[str, str] = {}
    try:
        return _run(out, quick, say, started, files)
    except KeyboardInterrupt as interrupt:
        detail = str(interrupt) or "interrupted"
        kept = ", ".join(files.values()) or "nothing"
        raise KeyboardInterrupt(f"demo {detail}; the demo had saved: {kept}") from None


def _run(out: Path, quick: bool, say, started: float, files: dict[str, str]) -> dict[str, Any]:
    """The demo's two parts; ``files`` collects every file written, as it is written."""
    say("demo 1/2: the paper's simulation (Fig. 5, Figs. 7-9)")
    settings = load_settings(overrides=QUICK_PAPER if quick else ())
    rep = reproduce(settings, progress=say)
    paper_dir = out / "paper"
    for name, path in write_paper_figures(rep, paper_dir).items():
        files[f"paper_{name}"] = str(path)
    paper_json = paper_dir / "paper.json"
    paper_json.write_text(json.dumps(paper_to_json(rep), indent=2, allow_nan=False) + "\n")
    files["paper_json"] = str(paper_json)
    claims = paper_claims(rep)
    paper_s = time.perf_counter() - started

    say(f"demo 2/2: whole-arm polishing, {POLISH_SCENARIO} with {POLISH_CONTROLLER}")
    polish_started = time.perf_counter()
    overrides = QUICK_POLISH if quick else ()
    force = POLISH_SCHEMA.load(scenario_path(POLISH_SCENARIO), overrides)["setpoint.force"]
    polish = run_polish(
        POLISH_SCENARIO,
        overrides,
        out / "polish",
        POLISH_CONTROLLER,
        viz="html",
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
        "polish": {**metrics, "force_N": force, "seconds": polish_s},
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
        f"  arm ({arm['scenario']}, {arm['controller']}, FR5): {arm['status']} "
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
        summary = run_demo(Path(args.out), quick=args.quick)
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
        "--out", default=str(DEFAULT_OUT), help=f"output folder (default {DEFAULT_OUT}/)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="shortened runs for a smoke test (numbers not meaningful)",
    )
    parser.set_defaults(func=_main)
