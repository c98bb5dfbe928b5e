"""The loop benchmark runs rounds per backend and reports them (no timing is asserted)."""

from __future__ import annotations

import json

import pytest

from fr5_admittance.cli import main
from fr5_admittance.errors import InvalidParameter
from fr5_admittance.sim.benchmark import format_table, run_loop_benchmark


def test_rows_report_the_quietest_round_and_every_round():
    rows = run_loop_benchmark(ticks=20, solvers=["daqp", "osqp"], rounds=2)
    assert [row["solver"] for row in rows] == ["daqp", "osqp"]
    for row in rows:
        assert row["ticks"] == 20 and row["rounds"] == 2
        assert len(row["round_medians_us"]) == 2
        assert row["median_us"] == min(row["round_medians_us"]) > 0.0
        assert row["p99_us"] >= row["median_us"]
        assert row["p99_all_us"] >= row["median_all_us"] >= row["median_us"]
    assert "quietest of 2 rounds" in format_table(rows)


def test_bench_loop_command_prints_json(capsys):
    assert (
        main(["bench", "loop", "--json", "--ticks", "5", "--rounds", "1", "--solver", "daqp"]) == 0
    )
    report = json.loads(capsys.readouterr().out)
    assert [row["solver"] for row in report["loop"]] == ["daqp"]
    assert {"solver", "median_us", "p99_us"} <= set(report["loop"][0])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"ticks": 0}, "ticks"), ({"rounds": 1.5}, "rounds"), ({"solvers": ["nope"]}, "solver")],
)
def test_bad_settings_name_the_setting(kwargs, name):
    with pytest.raises(InvalidParameter, match=name):
        run_loop_benchmark(**kwargs)


def test_bench_mujoco_splits_the_tick_and_compares_with_the_kinematic_plant(capsys):
    assert main(["bench", "mujoco", "--json", "--ticks", "5", "--rounds", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)["mujoco"]
    assert [row["plant"] for row in rows] == ["mujoco", "kinematic"]
    for row in rows:
        assert row["ticks"] == 5 and row["rounds"] == 1
        assert 0.0 < row["plant_us"] < row["tick_us"]
        assert row["stack_us"] > 0.0
        assert row["realtime_factor"] == pytest.approx(1e3 / row["tick_us"])
        assert row["realtime_factor_wall"] == pytest.approx(1e3 / row["mean_tick_us"])
    assert rows[1]["vs_kinematic"] == 1.0
    assert rows[0]["vs_kinematic"] == pytest.approx(
        rows[1]["realtime_factor"] / rows[0]["realtime_factor"]
    )
