"""Whole-tick timings of the polishing loop, one row per QP backend.

A tick is everything in :meth:`Runner.run`'s loop body: actual FK, contact, sensor, safety
supervisor, force controller, IK (kinematics update + QP with joint limits and the tool speed
rows), anti-windup read-back, servo and logging. The run is ``freeform`` (curved part,
friction, sensor noise, 1 ms); the ticks timed are ``ticks`` of its polishing phase (after
``WARMUP_TICKS`` of it), timed from inside the loop.

Each backend is timed in ``rounds`` rounds, interleaved across the backends. A shared 2-core
VM swings in speed by up to 2x within seconds (the same fixed workload took 10 to 23 us
here), so a single window measures the neighbours as much as the code. ``median_us`` and
``p99_us`` are those of the quietest round (lowest median), as ``timeit`` takes the best of
its repeats; ``median_all_us`` pools every round's ticks, and ``round_medians_us`` lists
them all, so the spread is in the result too.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .._checks import count
from ..config import scenario_path
from ..errors import InvalidParameter
from ..ik.backends import available
from ..planning import Phase
from .arm_settings import POLISH_SCHEMA
from .scenario import build

__all__ = [
    "BENCHMARK_SCENARIO",
    "DEFAULT_ROUNDS",
    "DEFAULT_TICKS",
    "format_table",
    "run_loop_benchmark",
    "time_round",
]

#: The scenario timed, and how many ticks of it (after warm-up) per round and solver.
BENCHMARK_SCENARIO = "freeform"
DEFAULT_TICKS = 1000
#: Rounds per solver, interleaved across the solvers.
DEFAULT_ROUNDS = 5
WARMUP_TICKS = 100
#: Backends timed when installed, in this order.
LOOP_SOLVERS = ("osqp", "proxqp", "daqp", "quadprog")


def time_round(solver: str, ticks: int) -> np.ndarray:
    """Return the durations [us] of ``ticks`` polishing ticks of one fresh run (it stops there)."""
    config = POLISH_SCHEMA.load(scenario_path(BENCHMARK_SCENARIO), [f'ik.solver="{solver}"'])
    loop = build(config)
    stamps = np.zeros(loop.ticks + 1)
    first = int(np.flatnonzero(np.asarray(loop.path.phase) == int(Phase.POLISH))[0])
    start = first + WARMUP_TICKS
    stop = min(loop.ticks, start + ticks)

    def on_tick(k: int, _arrays: dict) -> None:
        stamps[k + 1] = time.perf_counter()
        if k + 1 >= stop:
            raise StopIteration  # enough ticks timed: leave the loop

    stamps[0] = time.perf_counter()
    try:
        loop.run(on_tick=on_tick)
    except StopIteration:
        pass
    return np.diff(stamps[: stop + 1])[start:] * 1e6


def run_loop_benchmark(
    ticks: int = DEFAULT_TICKS,
    solvers: list[str] | None = None,
    rounds: int = DEFAULT_ROUNDS,
) -> list[dict[str, Any]]:
    """Time whole loop ticks for each solver; return one row per solver.

    Each row: ``solver``, ``median_us`` and ``p99_us`` (of the quietest round),
    ``median_all_us`` and ``p99_all_us`` (every round pooled), ``round_medians_us``,
    ``ticks`` (per round) and ``rounds``.
    """
    ticks, rounds = count("ticks", ticks), count("rounds", rounds)
    names = solvers or [s for s in LOOP_SOLVERS if s in available()]
    for name in names:
        if name not in available():
            raise InvalidParameter(
                "solver", name, "an installed backend: " + ", ".join(available())
            )
    samples: dict[str, list[np.ndarray]] = {name: [] for name in names}
    for _ in range(rounds):
        for name in names:
            samples[name].append(time_round(name, ticks))
    rows = []
    for name in names:
        medians = [float(np.median(durations)) for durations in samples[name]]
        quietest = samples[name][int(np.argmin(medians))]
        pooled = np.concatenate(samples[name])
        rows.append(
            {
                "solver": name,
                "median_us": min(medians),
                "p99_us": float(np.percentile(quietest, 99)),
                "median_all_us": float(np.median(pooled)),
                "p99_all_us": float(np.percentile(pooled, 99)),
                "round_medians_us": medians,
                "ticks": int(quietest.size),
                "rounds": rounds,
            }
        )
    return rows


def format_table(rows: list[dict[str, Any]]) -> str:
    """Return the rows as a plain-text table."""
    rounds = rows[0]["rounds"] if rows else 0
    lines = [
        f"whole loop tick ({BENCHMARK_SCENARIO}, 1 ms): quietest of {rounds} rounds, and all",
        "solver      median [us]   p99 [us]   all: median [us]   p99 [us]",
    ]
    for row in rows:
        lines.append(
            f"{row['solver']:<10} {row['median_us']:>12.1f} {row['p99_us']:>10.1f}"
            f" {row['median_all_us']:>18.1f} {row['p99_all_us']:>10.1f}"
        )
    return "\n".join(lines)
