"""Peak memory of a run far longer than memory would hold: ``path.dwell=100000 --force``.

Runs ``fr5-admittance polish --scenario fr5-experiment --set path.dwell=100000 --force`` (1.25e7
ticks at 8 ms; the log streams to disk) as a child process, samples its resident memory every
second from ``/proc/PID/status``, interrupts it with SIGINT after ``--seconds`` (the log of the
ticks run so far is then written, streamed from the spool), and prints one JSON object: the
child's peak resident set (``ru_maxrss`` of the finished child, the kernel's own count),
ticks run, log rows, the RSS samples and the exit code.

    .venv/bin/python benchmarks/long_run_memory.py --seconds 300 --out /tmp/long-run

Without ``--seconds`` the run goes to its end (tens of minutes and ~12 GB of log on disk).
"""

from __future__ import annotations

import argparse
import json
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, help="interrupt the run after this long")
    parser.add_argument("--out", default="results/long-run", help="output folder")
    parser.add_argument("--set", action="append", default=[], help="more settings")
    args = parser.parse_args()
    argv = [sys.executable, "-m", "fr5_admittance", "polish", "--scenario", "fr5-experiment"]
    argv += ["--set", "path.dwell=100000", "--force", "--json", "--out", args.out]
    for value in args.set:
        argv += ["--set", value]
    child = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    start = time.perf_counter()
    samples: list[tuple[float, float]] = []
    interrupted = False
    while child.poll() is None:
        elapsed = time.perf_counter() - start
        rss = rss_mb(child.pid)
        if rss is not None:
            samples.append((round(elapsed, 1), round(rss, 1)))
        if args.seconds is not None and elapsed > args.seconds and not interrupted:
            child.send_signal(signal.SIGINT)
            interrupted = True
        time.sleep(1.0)
    out, err = child.communicate()
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    folder = Path(args.out) / "fr5-experiment-fr5-kinematic-TDAAC"
    summary = json.loads((folder / "summary.json").read_text()) if folder.exists() else {}
    print(
        json.dumps(
            {
                "exit_code": child.returncode,
                "wall_s": round(time.perf_counter() - start, 1),
                "peak_rss_mb": round(peak_mb, 1),
                "ticks": summary.get("ticks"),
                "ticks_planned": summary.get("ticks_planned"),
                "status": summary.get("status"),
                "log_npz_bytes": (folder / "log.npz").stat().st_size
                if (folder / "log.npz").exists()
                else None,
                "rss_samples_mb": samples[:: max(1, len(samples) // 60)],
                "stderr_tail": err.decode().strip().splitlines()[-2:],
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
