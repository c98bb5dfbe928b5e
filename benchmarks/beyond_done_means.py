"""Measure the done-means of the beyond-the-paper features that are not league tables (not a test).

Prints, from full runs of the shipped scenarios with their shipped settings:

- estimation: on paper-plane, paper-slope and paper-sine (TD+AAC), the largest relative error
  of the stiffness estimate and the largest error of the surface estimate [mm] from 0.5 s to
  1.0 s after the first contact, and from 0.5 s to the run's end;
- learning across passes: the true-force RMS error of each pass over `wavy-strip`, with and
  without the ILC wrapper;
- orientation compliance: on `freeform-misregistered`, the RMS angle between the tool axis and
  the real surface normal after the first 0.5 s of contact, with compensation and without,
  the run's status and its smallest joint margin.

    .venv/bin/python benchmarks/beyond_done_means.py [--only estimation,ilc,orientation]
        [--ilc TD+AAC+ILC,TD+IAC+ILC] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from fr5_admittance.analysis.passes import normal_error_deg, pass_rms
from fr5_admittance.runs import load_scenario, summary_of
from fr5_admittance.sim.scenario import build


def _run(scenario: str, controller: str, overrides: dict | None = None):
    config = load_scenario(scenario, controller, overrides or {})
    loop = build(config)
    start = time.perf_counter()
    loop.run()
    wall = time.perf_counter() - start
    print(f"  ran {scenario} {controller} {overrides or ''} in {wall:.0f} s", file=sys.stderr)
    return config, loop, summary_of(loop, scenario, config, wall)


def _truth_surface(surface, point, normal) -> float:
    """Where the planned normal line through the planned point meets the real surface [m]."""
    s = 0.0
    for _ in range(12):
        d, nx, ny, nz = surface.distance_normal_xyz(*(point + s * normal).tolist())
        s -= d / (nx * normal[0] + ny * normal[1] + nz * normal[2])
    return s


def estimation(scenario: str) -> dict:
    _, loop, _ = _run(scenario, "TD+AAC", {"estimation.enabled": "on"})
    log = loop.log.view()
    t, force = log["t"], log["force_tool"]
    first = t[np.flatnonzero(force > 0.5)[0]]
    out = {}
    for name, stop in (("0.5-1.0 s", 1.0), ("0.5 s-end", 1e9)):
        rows = np.flatnonzero((t >= first + 0.5) & (t <= first + stop))[::25]
        truth = np.array(
            [
                _truth_surface(loop.workpiece.actual, log["p_tip_planned"][i], log["n_planned"][i])
                for i in rows
            ]
        )
        k_error = np.abs(log["stiffness_est"][rows] / log["stiffness"][rows] - 1.0)
        x_error = np.abs(log["surface_est"][rows] - truth)
        out[name] = {
            "stiffness_error_max_rel": float(np.max(k_error)),
            "surface_error_max_mm": 1e3 * float(np.max(x_error)),
        }
    return out


def ilc(controller: str) -> dict:
    config, loop, summary = _run("wavy-strip", controller)
    rms = pass_rms(loop.log.view(), config["setpoint.force"])
    ratios = [b / a for a, b in zip(rms, rms[1:], strict=False)]
    return {
        "status": summary["status"],
        "pass_rms_true_N": rms,
        "pass6_over_pass1": rms[5] / rms[0] if len(rms) >= 6 else None,
        "worst_pass_over_previous": max(ratios) if ratios else None,
    }


def orientation(controller: str) -> dict:
    out = {}
    for enabled in (True, False):
        _, loop, summary = _run(
            "freeform-misregistered", controller, {"orientation.enabled": enabled}
        )
        out["with" if enabled else "without"] = {
            "status": summary["status"],
            "normal_error_rms_deg": normal_error_deg(loop.log.view(), after=0.5),
            "min_joint_margin_rad": summary["min_joint_margin_rad"],
            "rms_true_N": summary["rms_true_N"],
        }
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="estimation,ilc,orientation")
    parser.add_argument("--ilc", default="TD+AAC,TD+AAC+ILC")
    parser.add_argument("--json", help="write the results here too")
    args = parser.parse_args()
    parts = set(args.only.split(","))
    results: dict = {}
    if "estimation" in parts:
        results["estimation"] = {
            s: estimation(s) for s in ("paper-plane", "paper-slope", "paper-sine")
        }
        print(json.dumps({"estimation": results["estimation"]}, indent=1), flush=True)
    if "ilc" in parts:
        results["ilc"] = {c: ilc(c) for c in args.ilc.split(",")}
        print(json.dumps({"ilc": results["ilc"]}, indent=1), flush=True)
    if "orientation" in parts:
        results["orientation"] = orientation("TD+AAC")
        print(json.dumps({"orientation": results["orientation"]}, indent=1), flush=True)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(results, out, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
