"""Deadlines met by ``polish --robot`` against ``emulate`` on this machine, at 8 ms.

Each round starts ``fr5-admittance emulate --port 0`` (the scenario's kinematic plant, or
``--plant mujoco``: the MuJoCo plant, stepped by each ServoJ in the emulator's process) and
runs ``fr5-admittance polish --robot fr5://127.0.0.1:PORT --json`` against it, both as their
own processes, as a user would; it reads the run's ``realtime`` statistics and the emulator's
count of ServoJ carried out. Rounds alternate between normal scheduling and, if this process
may use it, the real-time scheduler (``realtime.priority`` / ``emulate --priority``), as a
robot PC would run. The watchdog is set to 0.1 s so that a round runs to its end and counts
every late tick; ``over_one_period`` is how many ticks the default watchdog (one period)
would have stopped at. Prints one JSON object; exit 0 if every round of the best schedule met
at least 99 % of its deadlines.

    .venv/bin/python benchmarks/realtime_fr5.py --rounds 3
    .venv/bin/python benchmarks/realtime_fr5.py --rounds 1 --short    # 3 s runs
    .venv/bin/python benchmarks/realtime_fr5.py --rounds 3 --plant mujoco

``--short``: the 40 mm pass the tests use instead of the whole fr5-experiment raster (3003
ticks, 24 s a round).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

SHORT = ['path.kind="line"', "path.length=0.04", "path.dwell=0.5", "sim.steady_window=0.3"]
TARGET = 0.99
PRIORITY = 20


def _sets(values) -> list[str]:
    return [arg for value in values for arg in ("--set", value)]


def _may_use_real_time() -> bool:
    try:
        policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
        os.sched_setscheduler(0, policy, param)
        return True
    except (AttributeError, OSError):
        return False


def one_round(scenario_sets: list[str], priority: int, plant: str = "kinematic") -> dict:
    python = [sys.executable, "-m", "fr5_admittance"]
    emulate = subprocess.Popen(
        [*python, "emulate", "--port", "0", "--json", "--priority", str(priority)]
        + ["--plant", plant, *_sets(scenario_sets)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        port = json.loads(emulate.stdout.readline())["port"]
        sets = [*scenario_sets, "realtime.max_lateness=0.1", f"realtime.priority={priority}"]
        sets += ["log.plots=false", "log.csv=false"]  # the run is measured, not its files
        load_before = os.getloadavg()
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            polish = subprocess.run(
                [*python, "polish", "--scenario", "fr5-experiment", "--json", "--out", out]
                + ["--robot", f"fr5://127.0.0.1:{port}", *_sets(sets)],
                capture_output=True,
                text=True,
            )
            wall = time.perf_counter() - start
        load_after = os.getloadavg()
        emulate.send_signal(signal.SIGTERM)
        out, _ = emulate.communicate(timeout=60)
        stats = json.loads(out.strip().splitlines()[-1])["stats"]
    finally:
        if emulate.poll() is None:
            emulate.kill()
    summary = json.loads(polish.stdout)
    timing = summary["realtime"]
    return {
        "priority": priority,
        "plant": plant,
        "status": summary["status"],
        "exit_code": polish.returncode,
        "servoj_carried_out": stats["servoj"],
        "wall_s": round(wall, 2),
        "load_average_1min": [round(load_before[0], 2), round(load_after[0], 2)],
        **{k: v for k, v in timing.items() if k != "stops"},
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="rounds per schedule")
    parser.add_argument("--short", action="store_true", help="the tests' 40 mm pass")
    parser.add_argument(
        "--plant", default="kinematic", choices=("kinematic", "mujoco"), help="emulated plant"
    )
    args = parser.parse_args()
    scenario_sets = SHORT if args.short else []
    priorities = [0, PRIORITY] if _may_use_real_time() else [0]
    rounds = [
        one_round(scenario_sets, p, args.plant) for _ in range(args.rounds) for p in priorities
    ]
    by_priority = {}
    for p in priorities:
        mine = [r for r in rounds if r["priority"] == p]
        ticks = sum(r["ticks"] for r in mine)
        missed = sum(r["missed"] for r in mine)
        by_priority[str(p)] = {
            "rounds": len(mine),
            "ticks": ticks,
            "missed": missed,
            "met_fraction": (ticks - missed) / ticks if ticks else None,
            "worst_round_met_fraction": min(r["met_fraction"] for r in mine),
            "over_one_period": sum(r["over_one_period"] for r in mine),
            "all_completed": all(r["status"] == "completed" for r in mine),
        }
    best = max(by_priority.values(), key=lambda s: s["worst_round_met_fraction"])
    result = {
        "benchmark": "realtime_fr5",
        "scenario": "fr5-experiment" + (" (short pass)" if args.short else ""),
        "plant": args.plant,
        "period_s": 0.008,
        "target_met_fraction": TARGET,
        "cpus": os.cpu_count(),
        "real_time_scheduler": len(priorities) > 1,
        "by_priority": by_priority,
        "rounds": rounds,
        "met": best["worst_round_met_fraction"] >= TARGET,
    }
    print(json.dumps(result, indent=2))
    return 0 if result["met"] else 1


if __name__ == "__main__":
    sys.exit(main())
