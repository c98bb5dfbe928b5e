"""The loop tick as a ratio to pink's IK step, in one process (not a test).

On a VM whose speed changes from minute to minute an absolute tick time says little; its
ratio to a fixed reference measured in the same minute says more. Each round times pink's
daqp IK step (``run_ik_benchmark``, median of ``--ticks``), then the whole-loop daqp tick of
``freeform`` (``time_round``, median of ``--ticks``), then pink again; the round's ratio is
the loop tick over the mean of the two pink medians. Prints one JSON line: the median ratio
and every round's figures. Run it from two trees in turn to compare them::

    PYTHONPATH=src OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/loop_ratio.py --label now
"""

from __future__ import annotations

import argparse
import json
import statistics

import numpy as np

from fr5_admittance.ik.benchmark import run_ik_benchmark
from fr5_admittance.sim.benchmark import time_round


def pink_us(ticks: int) -> float:
    median = run_ik_benchmark(ticks=ticks, solvers=["daqp"])[0]["pink_median_us"]
    if median is None:
        raise SystemExit("pink is not installed: the reference is its IK step (the peers extra)")
    return median


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--ticks", type=int, default=1000)
    parser.add_argument("--label", default="")
    args = parser.parse_args()
    ratios, pinks, loops = [], [], []
    for _ in range(args.rounds):
        before = pink_us(args.ticks)
        loop = float(np.median(time_round("daqp", args.ticks)))
        reference = (before + pink_us(args.ticks)) / 2
        ratios.append(loop / reference)
        pinks.append(reference)
        loops.append(loop)
    print(
        json.dumps(
            {
                "label": args.label,
                "ratio_median": round(statistics.median(ratios), 3),
                "ratios": [round(r, 3) for r in ratios],
                "pink_us": [round(p) for p in pinks],
                "loop_us": [round(t) for t in loops],
            }
        )
    )


if __name__ == "__main__":
    main()
