"""Whole-tick timings of the polishing loop, one row per QP backend.

A tick is everything in :meth:`ArmLoop.run`'s loop body: actual FK, contact, sensor, safety
supervisor, force controller, IK (kinematics update + QP with joint limits and the tool speed
rows), anti-windup read-back, servo and logging. The run is ``freeform`` (curved part,
friction, sensor noise, 1 ms); the ticks timed are the first ``ticks`` of its polishing phase
(after ``WARMUP_TICKS`` of it), timed from inside the loop.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..config import scenario_path
from ..ik.backends import available
from ..planning import Phase
from .arm_settings import POLISH_SCHEMA
from .scenario import build

__all__ = ["BENCHMARK_SCENARIO", "DEFAULT_TICKS", "format_table", "run_loop_benchmark"]

#: The scenario timed, and how many ticks of it (after warm-up) per solver.
BENCHMARK_SCENARIO = "freeform"
DEFAULT_TICKS = 3000
WARMUP_TICKS = 100
#: Backends timed when installed, in this order.
LOOP_SOLVERS = ("osqp", "proxqp", "daqp", "quadprog")


def _time_solver(solver: str, ticks: int) -> dict[str, Any]:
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
    per_tick = np.diff(stamps[: stop + 1])[start:] * 1e6
    return {
        "solver": solver,
        "median_us": float(np.median(per_tick)),
        "p99_us": float(np.percentile(per_tick, 99)),
        "ticks": int(per_tick.size),
    }


def run_loop_benchmark(
    ticks: int = DEFAULT_TICKS, solvers: list[str] | None = None
) -> list[dict[str, Any]]:
    """Time whole loop ticks for each solver; return ``[{solver, median_us, p99_us}, ...]``."""
    names = solvers or [s for s in LOOP_SOLVERS if s in available()]
    return [_time_solver(name, ticks) for name in names]


def format_table(rows: list[dict[str, Any]]) -> str:
    """Return the rows as a plain-text table."""
    lines = [f"whole loop tick ({BENCHMARK_SCENARIO}, 1 ms)", "solver      median [us]   p99 [us]"]
    for row in rows:
        lines.append(f"{row['solver']:<10} {row['median_us']:>12.1f} {row['p99_us']:>10.1f}")
    return "\n".join(lines)
