"""IK step timings on the FR5, ours next to pink's (``python benchmarks/bench_ik.py``).

Not part of the test suite. The implementation lives in :mod:`fr5_admittance.ik.benchmark`
so that ``fr5-admittance bench ik`` runs the same code; this file re-exports it.
"""

from __future__ import annotations

import argparse
import json

from fr5_admittance.ik.benchmark import (
    DEFAULT_TICKS,
    PINK_INSTALL_HINT,
    format_table,
    run_ik_benchmark,
)

__all__ = ["format_table", "main", "run_ik_benchmark"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=DEFAULT_TICKS)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = run_ik_benchmark(ticks=args.ticks)
    if args.json:
        print(json.dumps({"ik": rows}, indent=2))
    else:
        print(format_table(rows))
        if rows and rows[0]["pink_median_us"] is None:
            print(PINK_INSTALL_HINT)


if __name__ == "__main__":
    main()
