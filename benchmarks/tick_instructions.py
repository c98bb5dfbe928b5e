r"""Instructions per loop tick, counted by callgrind: steadier than wall time on a shared VM.

Runs ``freeform`` (as ``bench loop`` does) and stops ``extra`` polishing ticks after the
first 100. Two runs under ``valgrind --tool=callgrind`` that differ only in ``extra`` give the
instructions per tick as the difference of their totals over the difference of ``extra``::

    valgrind --tool=callgrind --callgrind-out-file=/dev/null python \
        benchmarks/tick_instructions.py --extra 0     # prints "Collected : A"
    ... --extra 2000                                    # prints "Collected : B"
    # instructions per tick: (B - A) / 2000

(Debian's ``valgrind`` package; each run takes about a minute.) Not part of the test suite.
"""

from __future__ import annotations

import argparse

import numpy as np

from fr5_admittance.config import scenario_path
from fr5_admittance.planning import Phase
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.benchmark import BENCHMARK_SCENARIO, WARMUP_TICKS
from fr5_admittance.sim.scenario import build


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extra", type=int, default=0, help="polishing ticks after warm-up")
    parser.add_argument("--solver", default="daqp")
    args = parser.parse_args()
    config = POLISH_SCHEMA.load(scenario_path(BENCHMARK_SCENARIO), [f'ik.solver="{args.solver}"'])
    loop = build(config)
    first = int(np.flatnonzero(np.asarray(loop.path.phase) == int(Phase.POLISH))[0])
    stop = first + WARMUP_TICKS + args.extra

    def on_tick(k: int, _arrays: dict) -> None:
        if k + 1 >= stop:
            raise StopIteration

    try:
        loop.run(on_tick=on_tick)
    except StopIteration:
        pass


if __name__ == "__main__":
    main()
