"""The arm robustness map: every controller over contact stiffness x servo delay (not a test).

Runs the cells of the shipped sweep spec ``scenarios/sweeps/robustness.toml`` (its base
scenario, its axes, its controllers) through ``run_scenario``, a few at a time in worker
processes, and prints for each controller how many cells it completes and the maps of its
status and of the RMS error of the true contact force, as Markdown (the README's blocks).
Each run is started even where the controller's stability check would refuse the settings
(``allow_unstable``): a refused cell is marked ``R`` and counts as not completed whatever the
simulation then does; its simulated status is kept in the JSON.

    .venv/bin/python benchmarks/robustness_map.py [--workers 2] [--json map.json]
        [--controllers TD+AAC,TD+IAC] [--update-readme README.md]

This is the sweep issue 13's engine will run (``fr5-admittance sweep``), measured here by a
small script until it lands.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from importlib import resources
from pathlib import Path

SPEC = "robustness.toml"
BLOCK = "robustness-map"


def load_spec() -> dict:
    folder = resources.files("fr5_admittance") / "scenarios" / "sweeps"
    return tomllib.loads((folder / SPEC).read_text(encoding="utf-8"))


def run_cell(job: tuple[str, str, dict]) -> dict:
    from fr5_admittance.errors import UnstableSettings
    from fr5_admittance.runs import load_scenario, run_scenario
    from fr5_admittance.sim.setup import check_scenario_stability

    base, controller, cell = job
    refused = None
    try:
        check_scenario_stability(load_scenario(base, controller, cell))
    except UnstableSettings as error:
        refused = str(error)
    start = time.perf_counter()
    summary = run_scenario(base, controller, overrides=cell, allow_unstable=True)
    return {
        "controller": controller,
        **cell,
        "refused": refused,
        "status": summary["status"],
        "rms_true_N": summary["rms_true_N"],
        "overshoot_true_N": summary["overshoot_true_N"],
        "min_joint_margin_rad": summary["min_joint_margin_rad"],
        "wall_s": time.perf_counter() - start,
    }


def completed(row: dict) -> bool:
    return row["refused"] is None and row["status"] == "completed"


def markdown(rows: list[dict], axes: dict, controllers: list[str]) -> str:
    (x_key, xs), (y_key, ys) = axes.items()
    lines = [
        "| controller | completed (of 25) | where TD+AAC completes: completed, RMS no higher |",
        "|---|---|---|",
    ]
    by = {(r["controller"], r[x_key], r[y_key]): r for r in rows}
    reference = {(x, y) for x in xs for y in ys if completed(by[("TD+AAC", x, y)])}
    for c in controllers:
        done = sum(completed(by[(c, x, y)]) for x in xs for y in ys)
        ok = sum(
            completed(by[(c, x, y)])
            and by[(c, x, y)]["rms_true_N"] <= by[("TD+AAC", x, y)]["rms_true_N"]
            for x, y in reference
        )
        lines.append(f"| {c} | {done} | {ok} of {len(reference)} |")
    lines += [
        "",
        f"RMS error of the true force [N] ({x_key} across, {y_key} down; "
        "R: refused by its stability check, x: did not complete):",
        "",
    ]
    for c in controllers:
        lines.append(f"**{c}**")
        lines.append("")
        lines.append(
            "| " + y_key + " \\ " + x_key + " | " + " | ".join(f"{x:g}" for x in xs) + " |"
        )
        lines.append("|---" * (len(xs) + 1) + "|")
        for y in ys:
            cells = []
            for x in xs:
                r = by[(c, x, y)]
                if r["refused"] is not None:
                    cells.append("R")
                elif r["status"] != "completed":
                    cells.append("x")
                else:
                    cells.append(f"{r['rms_true_N']:.3f}")
            lines.append(f"| {y} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--controllers", help="comma-separated kinds (default: the spec's)")
    parser.add_argument("--json", type=Path, help="write every row here")
    parser.add_argument("--update-readme", type=Path, metavar="README")
    parser.add_argument(
        "--from-json", type=Path, help="take the rows of an earlier --json instead of running"
    )
    args = parser.parse_args()
    spec = load_spec()
    axes = spec["axes"]
    controllers = args.controllers.split(",") if args.controllers else spec["controllers"]
    if "TD+AAC" not in controllers:
        controllers = ["TD+AAC", *controllers]
    keys = list(axes)
    jobs = [
        (spec["base"], c, dict(zip(keys, values, strict=True)))
        for c in controllers
        for values in itertools.product(*axes.values())
    ]
    start = time.perf_counter()
    if args.from_json:
        rows = json.loads(args.from_json.read_text(encoding="utf-8"))
        controllers = list(dict.fromkeys(row["controller"] for row in rows))
    else:
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            rows = []
            for i, row in enumerate(pool.map(run_cell, jobs), 1):
                rows.append(row)
                print(f"[{i}/{len(jobs)}] {row['controller']} {row} ", file=sys.stderr)
        print(f"{len(jobs)} runs in {time.perf_counter() - start:.0f} s", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    text = markdown(rows, axes, controllers)
    print(text)
    if args.update_readme:
        from fr5_admittance._readme import markers, update_block

        first, last = markers(BLOCK)
        block = "\n".join(
            [
                first,
                "Measured by `.venv/bin/python benchmarks/robustness_map.py --controllers "
                f"{','.join(controllers)} --update-readme README.md` (the cells of "
                "`src/fr5_admittance/scenarios/sweeps/robustness.toml`, `fr5-experiment` with "
                "its shipped settings otherwise).",
                "",
                text,
                last,
            ]
        )
        update_block(args.update_readme, BLOCK, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
