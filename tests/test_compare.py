"""``fr5-admittance compare``: the league table, its JSON, its bad input and the README."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import arm_run
from fr5_admittance.cli import main
from fr5_admittance.commands.compare import (
    COMPARE_KEYS,
    README_SCENARIOS,
    default_controllers,
    league,
    readme_block,
    readme_block_of,
    run_compare,
)
from fr5_admittance.control.registry import controller_kinds

ROOT = Path(__file__).resolve().parents[1]
SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]
SETS = [arg for item in SHORT for arg in ("--set", item)]


def test_json_rows_are_exactly_the_keys_sorted_by_the_true_rms(capsys):
    argv = ["compare", "--scenario", "fr5-experiment", "--controllers", "TD+AAC,SPAC,AC"]
    assert main([*argv, "--json", *SETS]) == 0
    rows = json.loads(capsys.readouterr().out)["compare"]
    assert [tuple(row) for row in rows] == [COMPARE_KEYS] * 3
    assert {row["controller"] for row in rows} == {"TD+AAC", "SPAC", "AC"}
    rms = [row["rms_true_N"] for row in rows]
    assert rms == sorted(rms) and all(r is not None for r in rms)


def test_the_default_league_is_every_registered_controller_with_and_without_the_td():
    assert default_controllers() == controller_kinds()
    assert {"AC", "AAC", "TD+AAC", "IAC", "TD+SPAC", "TD+VSAAC", "AVIC"} <= set(
        default_controllers()
    )


def test_runs_without_a_steady_window_come_last():
    rows = [
        {"controller": "B", "rms_true_N": None},
        {"controller": "A", "rms_true_N": 0.2},
        {"controller": "C", "rms_true_N": 0.1},
    ]
    assert [r["controller"] for r in league(rows)] == ["C", "A", "B"]


@pytest.mark.parametrize(
    "controllers, says",
    [("TD+AAC,NOPE", "NOPE"), ("IAC+XYZ", "XYZ"), ("TD+AAC,,AC", "comma-separated")],
)
def test_bad_controllers_are_refused_before_anything_runs(capsys, controllers, says):
    argv = ["compare", "--scenario", "fr5-experiment", "--controllers", controllers]
    assert main([*argv, *SETS]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and says in err and "compare:" not in err


def test_an_unstable_controller_is_refused_naming_it(capsys):
    argv = ["compare", "--scenario", "fr5-experiment", "--controllers", "TD+AAC,IAC"]
    assert (
        main([*argv, *SETS, "--set", "iac.integral_gain=0.9", "--set", "servo.delay_ticks=4"]) == 2
    )
    err = capsys.readouterr().err
    assert "iac.integral_gain" in err and "compare:" not in err


@pytest.mark.slow
@pytest.mark.xdist_group("arm_runs")  # shares conftest.arm_run's cached runs
@pytest.mark.parametrize(
    "scenario",
    [
        pytest.param(name, marks=pytest.mark.long) if name.startswith("paper-") else name
        for name in README_SCENARIOS
    ],
)
def test_readme_league_tables_are_current(scenario):
    summaries = run_compare(scenario, run=lambda s, c, p: arm_run(s, c)[2])
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(readme, scenario) == readme_block(scenario, summaries), (
        f"README is stale: run `fr5-admittance compare --scenario {scenario} "
        "--update-readme README.md`"
    )
