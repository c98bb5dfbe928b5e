"""Whole polishing-loop tick timings per QP backend (``python benchmarks/bench_loop.py``).

Not part of the test suite; the implementation is :mod:`fr5_admittance.sim.benchmark`, which
``fr5-admittance bench loop`` runs too.
"""

from __future__ import annotations

import argparse
import json

from fr5_admittance.sim.benchmark import (
    DEFAULT_ROUNDS,
    DEFAULT_TICKS,
    format_table,
    run_loop_benchmark,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=DEFAULT_TICKS)
    parser.add_argument("--rounds", type=int, default=DEFAULT_ROUNDS)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = run_loop_benchmark(ticks=args.ticks, rounds=args.rounds)
    print(json.dumps({"loop": rows}, indent=2) if args.json else format_table(rows))


if __name__ == "__main__":
    main()
