"""How sweeps scale: 2 workers against 1, Dask's cost per run, the 1-D batch engine's speed.

Three measurements, printed as a table and (``--json``) one JSON object:

1. Parallel efficiency: the same 40-run whole-arm sweep (``fr5-experiment``, the paper's
   polishing experiment, ~1-1.5 s a run: 10 noise seeds x AC, AAC, TD+AAC, TD+AC) on a local
   cluster of 1 worker, then of 2, in ``--rounds`` interleaved rounds (1, 2, 1, 2, ...: a
   machine that changes speed from one minute to the next weighs on both); efficiency =
   sum T1 / (2 sum T2), target >= 0.8, and each round's. The clusters are
   started and every worker has loaded the robot (a warm-up run) before the clock starts;
   the clock covers what ``run_sweep`` does: plan, estimate, submit, collect, write Parquet.
2. Scheduling overhead per run: of that 2-worker sweep, ``(2 T2 - sum of the runs' own wall
   times) / runs`` (what a run costs beyond itself: Dask, transfer, the table), the share of
   the workers' time spent inside runs (1 and 2 workers; the rest is the sweep machinery and
   idle workers), and the round trip of an empty task through ``client.map`` /
   ``as_completed`` (500 tasks). A run slower beside another worker than alone means the two
   workers compete for the machine (other jobs, memory bandwidth), not for the sweep.
3. The 1-D batch engine against the scalar loop (``fr5_admittance.paper.loop.simulate``), per
   run, CPU time: 4096 runs of 5000 ticks (1 ms, 5 s) of each controller on the plane and the
   sine, against 40 of the same runs one by one; target >= 50x. Then a 10,000-run 1-D map
   (stiffness x sigma x control period, AAC) through ``run_sweep`` on 2 workers, wall time,
   against the scalar loop's CPU time on 100 of its runs, scaled to all 10,000.

    PYTHONPATH=src .venv/bin/python benchmarks/sweep_scaling.py [--json] [--runs 40]

The machine is shared: run it when it is quiet, and read the efficiency with that in mind
(another process on one of the 2 cores takes the second worker's time, not the first's).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def _cluster(workers: int):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def _warm(client) -> None:
    """Every worker loads the robot and runs a few ticks (imports, URDF, first QP)."""
    from fr5_admittance.runs import run_scenario

    def warm():
        run_scenario(
            "fr5-experiment",
            "AC",
            None,
            {"path.length": 0.01, "path.dwell": 0.1, "sim.steady_window": 0.1},
        )
        return os.getpid()

    client.run(warm)


def arm_spec(runs: int):
    from fr5_admittance.sweep.spec import parse_spec

    controllers = ["AC", "AAC", "TD+AAC", "TD+AC"]
    seeds = max(1, runs // len(controllers))
    return parse_spec(
        {
            "base": "fr5-experiment",
            "controllers": controllers,
            "axes": {"sim.seed": list(range(1, seeds + 1))},
        },
        "benchmark-arm",
    )


def sweep_seconds(spec, workers: int, folder: Path) -> tuple[float, list[dict]]:
    from fr5_admittance.sweep.runner import run_sweep
    from fr5_admittance.sweep.table import read_results

    client, cluster = _cluster(workers)
    try:
        _warm(client)
        start = time.perf_counter()
        run_sweep(spec, folder, client=client, progress=False, say=lambda _: None)
        seconds = time.perf_counter() - start
    finally:
        client.close()
        cluster.close()
    return seconds, read_results(folder).to_pylist()


def empty_task_seconds(tasks: int = 500) -> float:
    from distributed import as_completed

    client, cluster = _cluster(2)
    try:
        client.run(lambda: None)
        start = time.perf_counter()
        futures = client.map(lambda i: i, range(tasks), pure=False)
        for future in as_completed(futures):
            future.result()
        return (time.perf_counter() - start) / tasks
    finally:
        client.close()
        cluster.close()


def batch_speed(batch_runs: int = 4096, scalar_runs: int = 40) -> list[dict]:
    from fr5_admittance.config import scenario_path
    from fr5_admittance.paper.settings import PAPER_SCHEMA
    from fr5_admittance.sweep.batch1d import batch_run, paper_case, scalar_run

    base = dict(PAPER_SCHEMA.load(scenario_path("paper")))
    base.update({"sim.dt": 1e-3, "sim.duration": 5.0, "sim.steady_window": 2.0})
    rng = np.random.default_rng(0)
    rows = []
    for surface in ("plane", "sine"):
        for kind in ("AC", "AAC", "TD+AC", "TD+AAC"):
            cases = []
            for _ in range(batch_runs):
                s = dict(base)
                s["env.stiffness"] = float(10 ** rng.uniform(3, 5))
                s["controller.sigma"] = float(rng.uniform(0.001, 0.1))
                cases.append(paper_case(s, kind, surface, allow_unstable=True))
            ticks = cases[0].ticks
            start = time.process_time()
            batch_run(cases)
            batch = (time.process_time() - start) / len(cases)
            start = time.process_time()
            for case in cases[:scalar_runs]:
                scalar_run(case)
            scalar = (time.process_time() - start) / scalar_runs
            rows.append(
                {
                    "surface": surface,
                    "controller": kind,
                    "ticks": ticks,
                    "batch_runs": len(cases),
                    "batch_s_per_run": batch,
                    "batch_ns_per_run_tick": batch / ticks * 1e9,
                    "scalar_s_per_run": scalar,
                    "scalar_us_per_tick": scalar / ticks * 1e6,
                    "speedup": scalar / batch,
                }
            )
    return rows


def map_seconds(workers: int = 2, sample: int = 100) -> dict:
    """A 10,000-run 1-D map (stiffness x sigma x control period, AAC) through ``run_sweep``.

    Wall time of the whole sweep on a fresh local cluster (its start included), and the
    scalar loop's CPU time on ``sample`` of its runs, scaled to all of them.
    """
    from fr5_admittance.sweep.batch1d import paper_case, scalar_run
    from fr5_admittance.sweep.plan import plan_runs
    from fr5_admittance.sweep.runner import run_sweep
    from fr5_admittance.sweep.spec import parse_spec

    spec = parse_spec(
        {
            "base": "paper",
            "controllers": ["AAC"],
            "allow_unstable": True,
            "set": {"sim.duration": 2.0, "sim.steady_window": 1.0},
            "axes": {
                "env.stiffness": {"log": [1e3, 1e5], "n": 20},
                "controller.sigma": {"log": [1e-4, 1e-1], "n": 25},
                "sim.dt": {"log": [2e-4, 5e-3], "n": 20},
            },
        },
        "benchmark-map",
    )
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        report = run_sweep(
            spec, Path(tmp) / "map", workers=workers, progress=False, say=lambda _: None
        )
        seconds = time.perf_counter() - start
    runs = plan_runs(spec)
    ticks = sum(round(r.settings["sim.duration"] / r.settings["sim.dt"]) for r in runs)
    rng = np.random.default_rng(1)
    picked = [runs[i] for i in rng.choice(len(runs), size=sample, replace=False)]
    cases = []
    for run in picked:
        try:
            cases.append(paper_case(run.settings, run.controller, run.surface, allow_unstable=True))
        except Exception:  # refused (sigma past the Routh bound): no loop to run
            continue
    start = time.process_time()
    for case in cases:
        scalar_run(case, keep=False)
    scalar = (time.process_time() - start) / max(1, len(cases))
    return {
        "runs": report.runs,
        "statuses": report.statuses,
        "run_ticks": ticks,
        "workers": workers,
        "sweep_wall_s": seconds,
        "scalar_s_per_run_sampled": scalar,
        "scalar_sampled_runs": len(cases),
        "scalar_all_runs_s": scalar * len(runs),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--runs", type=int, default=40, help="runs of the arm sweep")
    parser.add_argument(
        "--rounds", type=int, default=2, help="arm sweeps: rounds of 1 worker then 2 (pooled)"
    )
    parser.add_argument("--skip-arm", action="store_true", help="only the 1-D engine")
    parser.add_argument("--skip-1d", action="store_true", help="only the arm sweeps")
    args = parser.parse_args()
    result: dict = {"cpus": os.cpu_count(), "load_average": os.getloadavg()}
    if not args.skip_arm:
        spec = arm_spec(args.runs)
        ones, twos = [], []
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(args.rounds):  # 1 worker, 2 workers, 1, 2, ...: the same minutes
                ones.append(sweep_seconds(spec, 1, Path(tmp) / f"one-{r}"))
                twos.append(sweep_seconds(spec, 2, Path(tmp) / f"two-{r}"))
        t1, t2 = sum(t for t, _ in ones), sum(t for t, _ in twos)
        rows1 = [row for _, rows in ones for row in rows]
        rows2 = [row for _, rows in twos for row in rows]
        own1 = sum(r["wall_s"] for r in rows1)
        own = sum(r["wall_s"] for r in rows2)
        result["arm"] = {
            "runs": len(rows2) // args.rounds,
            "rounds": args.rounds,
            "statuses": sorted({r["status"] for r in rows2}),
            "run_wall_s_median_one_worker": float(np.median([r["wall_s"] for r in rows1])),
            "run_wall_s_median": float(np.median([r["wall_s"] for r in rows2])),
            "run_wall_s_min": float(min(r["wall_s"] for r in rows2)),
            "one_worker_s_rounds": [t for t, _ in ones],
            "two_workers_s_rounds": [t for t, _ in twos],
            "efficiency_rounds": [a / (2.0 * b) for (a, _), (b, _) in zip(ones, twos, strict=True)],
            # pooled over the rounds: sum of the 1-worker times / (2 x sum of the 2-worker ones)
            "one_worker_s": t1 / args.rounds,
            "two_workers_s": t2 / args.rounds,
            "speedup": t1 / t2,
            "efficiency": t1 / (2.0 * t2),
            # the share of the workers' time spent in runs: what the sweep machinery leaves
            "busy_one_worker": own1 / t1,
            "busy_two_workers": own / (2.0 * t2),
            "overhead_per_run_s": (2.0 * t2 - own) / len(rows2),
        }
        result["empty_task_s"] = empty_task_seconds()
    result["batch_1d"] = [] if args.skip_1d else batch_speed()
    if not args.skip_1d:
        result["map_10000"] = map_seconds()
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"cpus {result['cpus']}, load average {result['load_average']}")
    if "arm" in result:
        a = result["arm"]
        print(
            f"arm sweep, {a['runs']} runs (median {a['run_wall_s_median']:.2f} s, min "
            f"{a['run_wall_s_min']:.2f} s a run; statuses {', '.join(a['statuses'])}):"
        )
        print(
            f"  1 worker {a['one_worker_s']:.1f} s, 2 workers {a['two_workers_s']:.1f} s (mean of "
            f"{a['rounds']} interleaved rounds): speedup {a['speedup']:.2f}, parallel efficiency "
            f"{a['efficiency']:.2f} (target 0.8); per round "
            + ", ".join(f"{e:.2f}" for e in a["efficiency_rounds"])
        )
        print(
            f"  median run {a['run_wall_s_median_one_worker']:.2f} s alone, "
            f"{a['run_wall_s_median']:.2f} s beside the other worker; workers busy in runs "
            f"{a['busy_one_worker']:.1%} / {a['busy_two_workers']:.1%} of the sweep's time"
        )
        print(
            f"  overhead per run {a['overhead_per_run_s'] * 1e3:.1f} ms; an empty task's "
            f"round trip {result['empty_task_s'] * 1e3:.2f} ms"
        )
    if not result["batch_1d"]:
        return 0
    m = result["map_10000"]
    print(
        f"a {m['runs']}-run 1-D map ({m['run_ticks']:.3g} run-ticks) on {m['workers']} workers: "
        f"{m['sweep_wall_s']:.1f} s wall, cluster start included; the scalar loop "
        f"{m['scalar_s_per_run_sampled'] * 1e3:.1f} ms CPU a run on {m['scalar_sampled_runs']} of "
        f"them, {m['scalar_all_runs_s']:.0f} s for all"
    )
    print("1-D batch engine against the scalar loop (CPU time per run):")
    print("| surface | controller | ticks | batch [ns/run-tick] | scalar [us/tick] | speedup |")
    print("|---|---|---|---|---|---|")
    for r in result["batch_1d"]:
        print(
            f"| {r['surface']} | {r['controller']} | {r['ticks']} | "
            f"{r['batch_ns_per_run_tick']:.0f} | {r['scalar_us_per_tick']:.2f} | "
            f"{r['speedup']:.0f}x |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
