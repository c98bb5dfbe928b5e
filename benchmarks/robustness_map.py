"""The arm robustness map: every controller over contact stiffness x servo delay (not a test).

Runs the shipped sweep spec ``scenarios/sweeps/robustness.toml`` (``fr5-experiment``, contact
stiffness x servo transport delay, every controller of the spec) on the sweep engine, the
same runs as ``fr5-admittance sweep robustness``, and prints for each controller how many
cells it completes and the maps of its status and of the RMS error of the TRUE contact force,
as Markdown (the README's block). A cell counts as completed when the run ends ``completed``;
one the controller's stability check refuses (status ``unstable``) is marked ``R``.

    .venv/bin/python benchmarks/robustness_map.py [--workers 2] [--out DIR]
        [--controllers TD+AAC,TD+IAC] [--update-readme README.md]
    .venv/bin/python benchmarks/robustness_map.py --from-sweep DIR   # a sweep already run

``--from-sweep`` reads the table of ``fr5-admittance sweep robustness --out DIR``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import tomllib
from pathlib import Path

SPEC = "robustness"
BLOCK = "robustness-map"
REFERENCE = "TD+AAC"


def load_spec(controllers: list[str] | None = None):
    """The shipped spec, checked; with ``controllers`` in place of its own (TD+AAC kept)."""
    from fr5_admittance.sweep.spec import parse_spec, spec_path

    path = spec_path(SPEC)
    table = tomllib.loads(path.read_text(encoding="utf-8"))
    if controllers:
        table["controllers"] = list(dict.fromkeys([REFERENCE, *controllers]))
    return parse_spec(table, str(path))


def rows_of(folder: Path) -> list[dict]:
    from fr5_admittance.errors import ConfigError
    from fr5_admittance.sweep.table import read_results

    try:
        return read_results(folder).to_pylist()
    except ConfigError as error:  # a folder without a sweep: one line, not a traceback
        raise SystemExit(f"error: {error}") from None


def completed(row: dict) -> bool:
    return row["status"] == "completed"


def markdown(rows: list[dict], axes: dict[str, list], controllers: list[str]) -> str:
    (x_key, xs), (y_key, ys) = axes.items()
    cells = len(xs) * len(ys)
    lines = [
        f"| controller | completed (of {cells}) | where {REFERENCE} completes: completed, RMS "
        "no higher |",
        "|---|---|---|",
    ]
    by = {(r["controller"], r[x_key], r[y_key]): r for r in rows}
    missing = [(c, x, y) for c in controllers for x in xs for y in ys if (c, x, y) not in by]
    if missing:
        raise SystemExit(f"the sweep table lacks {len(missing)} cells, e.g. {missing[0]}")
    reference = {(x, y) for x in xs for y in ys if completed(by[(REFERENCE, x, y)])}
    for c in controllers:
        done = sum(completed(by[(c, x, y)]) for x in xs for y in ys)
        ok = sum(
            completed(by[(c, x, y)])
            and by[(c, x, y)]["rms_true_N"] <= by[(REFERENCE, x, y)]["rms_true_N"]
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
        lines += [f"**{c}**", ""]
        lines.append(f"| {y_key} \\ {x_key} | " + " | ".join(f"{x:g}" for x in xs) + " |")
        lines.append("|---" * (len(xs) + 1) + "|")
        for y in ys:
            row = []
            for x in xs:
                r = by[(c, x, y)]
                if r["status"] == "unstable":
                    row.append("R")
                elif not completed(r):
                    row.append("x")
                else:
                    row.append(f"{r['rms_true_N']:.3f}")
            lines.append(f"| {y:g} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--controllers", help="comma-separated kinds (default: the spec's)")
    parser.add_argument("--out", type=Path, help="the sweep's folder (default: a temporary one)")
    parser.add_argument("--from-sweep", type=Path, metavar="DIR", help="a sweep already run")
    parser.add_argument("--update-readme", type=Path, metavar="README")
    args = parser.parse_args()
    spec = load_spec(args.controllers.split(",") if args.controllers else None)
    axes = {axis.key: list(axis.values) for axis in spec.axes}
    if args.from_sweep:
        rows = rows_of(args.from_sweep)
    else:
        from fr5_admittance.sweep.runner import run_sweep

        with tempfile.TemporaryDirectory() as scratch:
            out = args.out or Path(scratch) / "robustness"
            report = run_sweep(spec, out, workers=args.workers)
            rows = rows_of(out)
        print(f"{report.done} runs in {report.seconds:.0f} s", file=sys.stderr)
    controllers = [c for c in spec.controllers if any(r["controller"] == c for r in rows)]
    text = markdown(rows, axes, controllers)
    print(text)
    if args.update_readme:
        from fr5_admittance._readme import markers, update_block

        first, last = markers(BLOCK)
        block = "\n".join(
            [
                first,
                "Measured by `.venv/bin/python benchmarks/robustness_map.py --update-readme "
                "README.md`: the runs of `fr5-admittance sweep robustness` (the spec "
                "`src/fr5_admittance/scenarios/sweeps/robustness.toml`: `fr5-experiment` with "
                "its shipped settings otherwise), on the sweep engine.",
                "",
                text,
                last,
            ]
        )
        update_block(args.update_readme, BLOCK, block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
