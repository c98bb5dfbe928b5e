"""``fr5-admittance polish``: the JSON summary, its status and exit codes, on a short path."""

from __future__ import annotations

import json

import pytest

from fr5_admittance.cli import main
from fr5_admittance.sim.log import load_log

SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]
KEYS = {
    "scenario",
    "controller",
    "status",
    "peak_N",
    "overshoot_N",
    "steady_state_band_N",
    "rms_N",
    "settling_time_s",
    "path_error_rms_mm",
    "path_error_max_mm",
    "min_joint_margin_rad",
    "max_joint_speed_ratio",
    "ik_median_us",
    "ik_p99_us",
    "ticks_per_s",
}


def _sets(values):
    return [arg for value in values for arg in ("--set", value)]


def test_polish_json_has_every_key_and_exits_0(tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
    code = main(argv + _sets(SHORT))
    summary = json.loads(capsys.readouterr().out)
    assert code == 0
    assert KEYS <= set(summary)
    assert summary["status"] == "completed"
    assert summary["scenario"] == "fr5-experiment" and summary["controller"] == "TD+AAC"
    _, meta = load_log(summary["files"]["log_npz"])
    assert meta["status"] == "completed"
    saved = json.loads(
        (tmp_path / "fr5-experiment-fr5-kinematic-TDAAC" / "summary.json").read_text()
    )
    assert saved["status"] == "completed"


def test_an_abort_is_a_status_and_a_nonzero_exit_code(tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
    code = main(argv + _sets([*SHORT, "safety.force_limit=10.5"]))
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "aborted_force_limit"
    assert code == 3
    _, meta = load_log(summary["files"]["log_npz"])
    assert meta["status"] == "aborted_force_limit" and meta["status_tick"] >= 0


def test_a_path_outside_the_workspace_is_rejected_before_the_run(tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--out", str(tmp_path)]
    code = main(argv + _sets(["workpiece.x=1.5"]))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "tick 0" in err[0] and "workspace" in err[0]
    assert not (tmp_path / "fr5-experiment-fr5-kinematic-TDAAC").exists()


def test_a_path_out_of_reach_midway_names_its_first_bad_waypoint(tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--out", str(tmp_path)]
    code = main(argv + _sets(['path.kind="line"', "path.length=0.75", "workpiece.y=0.2"]))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "unreachable waypoint: tick" in err[0]


def test_a_run_that_fails_midway_still_saves_its_ticks(tmp_path, monkeypatch):
    from fr5_admittance.commands.polish import run_polish
    from fr5_admittance.runner import Runner

    run = Runner.run

    def failing(self, progress=None, on_tick=None):
        def tick(k, arrays):
            if k == 50:
                raise ZeroDivisionError("injected")

        return run(self, progress, tick)

    monkeypatch.setattr(Runner, "run", failing)
    with pytest.raises(RuntimeError, match="saved in"):
        run_polish(
            "fr5-experiment",
            ("path.length=0.01", "sim.steady_window=1"),
            out=tmp_path,
            quiet=True,
        )
    channels, meta = load_log(tmp_path / "fr5-experiment-fr5-kinematic-TDAAC" / "log.npz")
    assert len(channels["t"]) == 51
    assert meta["status"] == "failed" and meta["reason"] == "injected"
