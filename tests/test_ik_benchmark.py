"""The IK benchmark runs and reports its rows (no timing is asserted)."""

from __future__ import annotations

import json

from fr5_admittance.cli import main
from fr5_admittance.ik.benchmark import format_table, run_ik_benchmark

KEYS = {"solver", "ours_median_us", "ours_p99_us", "pink_median_us", "pink_p99_us"}


def test_run_ik_benchmark_rows():
    rows = run_ik_benchmark(ticks=5, solvers=["daqp"])
    assert [row["solver"] for row in rows] == ["daqp"]
    assert KEYS | {"speedup_vs_pink"} == set(rows[0])
    assert rows[0]["ours_median_us"] > 0.0
    assert "daqp" in format_table(rows)


def test_bench_ik_command_prints_json(capsys):
    assert main(["bench", "ik", "--json", "--ticks", "3", "--solver", "osqp"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [row["solver"] for row in report["ik"]] == ["osqp"]
    assert KEYS <= set(report["ik"][0])
