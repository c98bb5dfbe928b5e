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
    "BENCH_PLANTS",
    "BENCHMARK_SCENARIO",
    "DEFAULT_ROUNDS",
    "DEFAULT_TICKS",
    "format_plant_table",
    "format_table",
    "run_loop_benchmark",
    "run_plant_benchmark",
    "time_plant_round",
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


#: Plants the plant benchmark times, in this order: the first is compared to the last.
BENCH_PLANTS = ("mujoco", "kinematic")
#: The plant benchmark's control period [s] by default: 1 kHz (MuJoCo's physics step too).
PLANT_BENCH_DT = 1e-3
#: The longest control period it takes [s].
MAX_BENCH_PERIOD = 0.02


def time_plant_round(
    plant: str, ticks: int, control_period: float = PLANT_BENCH_DT
) -> tuple[np.ndarray, np.ndarray]:
    """Time ``ticks`` polishing ticks of ``freeform`` on ``plant``; one fresh run.

    The stack ticks every ``control_period`` [s] (``sim.dt``); MuJoCo's physics steps at its
    default 1 ms, ``control_period / 1 ms`` steps a tick.

    Returns:
        ``(tick_us, plant_us)``: per tick, the whole tick and the plant's ``step`` in it
        (for MuJoCo: its physics steps, the friction and patch updates, the sensor model and
        the truth); the stack's share (sense, supervise, force, IK, realise) and the log are
        the difference.
    """
    overrides = [f"plant.kind={plant!r}".replace("'", '"'), f"sim.dt={control_period!r}"]
    config = POLISH_SCHEMA.load(scenario_path(BENCHMARK_SCENARIO), overrides)
    loop = build(config)
    stamps = np.zeros(loop.ticks + 1)
    in_plant = np.zeros(loop.ticks + 1)
    first = int(np.flatnonzero(np.asarray(loop.path.phase) == int(Phase.POLISH))[0])
    start = first + WARMUP_TICKS
    stop = min(loop.ticks, start + ticks)
    step, clock = loop.plant.step, time.perf_counter
    tick = [0]

    def timed_step(q_cmd):
        t0 = clock()
        observation = step(q_cmd)
        in_plant[tick[0]] = clock() - t0
        return observation

    def on_tick(k: int, _log) -> None:
        stamps[k + 1] = clock()
        tick[0] = k + 1  # the plant step of tick k + 1 comes first in it
        if k + 1 >= stop:
            raise StopIteration

    loop.plant.step = timed_step  # the runner calls the plant's step through the instance
    stamps[0] = clock()
    try:
        loop.run(on_tick=on_tick)
    except StopIteration:
        pass
    finally:
        close = getattr(loop.plant, "close", None)
        if close is not None:
            close()
    return np.diff(stamps[: stop + 1])[start:] * 1e6, in_plant[start:stop] * 1e6


def run_plant_benchmark(
    ticks: int = DEFAULT_TICKS,
    rounds: int = DEFAULT_ROUNDS,
    plants: list[str] | None = None,
    control_period: float = PLANT_BENCH_DT,
) -> list[dict[str, Any]]:
    """Time polishing ticks on each plant, rounds interleaved; return one row per plant.

    The stack ticks every ``control_period`` [s] (default 1 ms: 1 kHz; the FR5's ServoJ
    period is 8 ms), MuJoCo's physics at 1 ms.

    Each row (of the quietest round, the one with the lowest median tick): ``plant``,
    ``tick_us`` (median whole tick), ``plant_us`` and ``stack_us`` (median plant step and
    the rest), ``mean_tick_us``, ``realtime_factor`` (1 ms over the median tick: simulated
    over wall time while the run has the CPU), ``realtime_factor_wall`` (1 ms over the mean
    tick: what the round got, waits for the CPU on a shared machine included),
    ``round_realtime_factors`` (every round's, from its median), ``ticks``, ``rounds``, and
    ``vs_kinematic`` (the kinematic plant's realtime factor over this one's, same process).
    """
    from ..plants.registry import PLANTS

    ticks, rounds = count("ticks", ticks), count("rounds", rounds)
    dt = float(control_period)
    steps = dt / PLANT_BENCH_DT
    if not PLANT_BENCH_DT <= dt <= MAX_BENCH_PERIOD or abs(steps - round(steps)) > 1e-9:
        raise InvalidParameter(
            "--control-period",
            control_period,
            f"a whole number of 1 ms physics steps, {PLANT_BENCH_DT:g} to {MAX_BENCH_PERIOD:g} [s]",
        )
    names = plants or list(BENCH_PLANTS)
    for name in names:
        PLANTS.get(name)  # refuses an unknown plant by name
    samples: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {name: [] for name in names}
    for _ in range(rounds):
        for name in names:
            samples[name].append(time_plant_round(name, ticks, dt))
    rows = []
    for name in names:
        medians = [float(np.median(total)) for total, _ in samples[name]]
        total, plant = samples[name][int(np.argmin(medians))]
        rows.append(
            {
                "plant": name,
                "tick_us": float(np.median(total)),
                "plant_us": float(np.median(plant)),
                "stack_us": float(np.median(total - plant)),
                "mean_tick_us": float(np.mean(total)),
                "realtime_factor": 1e6 * dt / float(np.median(total)),
                "realtime_factor_wall": 1e6 * dt / float(np.mean(total)),
                "round_realtime_factors": [1e6 * dt / m for m in medians],
                "control_period_s": dt,
                "ticks": int(total.size),
                "rounds": rounds,
            }
        )
    reference = next((r for r in rows if r["plant"] == "kinematic"), None)
    for row in rows:
        row["vs_kinematic"] = (
            None if reference is None else reference["realtime_factor"] / row["realtime_factor"]
        )
    return rows


def format_plant_table(rows: list[dict[str, Any]]) -> str:
    """Return the plant benchmark's rows as a plain-text table."""
    rounds = rows[0]["rounds"] if rows else 0
    dt = rows[0]["control_period_s"] if rows else PLANT_BENCH_DT
    lines = [
        f"polishing tick ({BENCHMARK_SCENARIO}, sim.dt = {1e3 * dt:g} ms, MuJoCo physics "
        f"1 ms) per plant: quietest of {rounds} rounds",
        "plant       tick [us]  plant [us]  stack [us]  x real time  (wall)  kinematic's / this",
    ]
    for r in rows:
        ratio = "-" if r["vs_kinematic"] is None else f"{r['vs_kinematic']:.2f}"
        lines.append(
            f"{r['plant']:<10} {r['tick_us']:>10.1f} {r['plant_us']:>11.1f} "
            f"{r['stack_us']:>11.1f} {r['realtime_factor']:>12.1f} "
            f"{r['realtime_factor_wall']:>7.1f} {ratio:>18}"
        )
    return "\n".join(lines)
