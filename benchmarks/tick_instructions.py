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

from fr5_admittance.sim.benchmark import time_round


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extra", type=int, default=0, help="polishing ticks after warm-up")
    parser.add_argument("--solver", default="daqp")
    args = parser.parse_args()
    time_round(args.solver, args.extra)  # the ticks bench loop times, and no more


if __name__ == "__main__":
    main()
