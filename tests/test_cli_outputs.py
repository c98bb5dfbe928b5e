"""Outputs a user can find and keep: the documented layout, one mode, no overwrites, and
Ctrl-C at any moment saying what was saved and where."""

from __future__ import annotations

import json
import os
import signal

import pytest

from fr5_admittance._output import DeferredInterrupt
from fr5_admittance.cli import main
from fr5_admittance.commands import polish
from fr5_admittance.sim.log import load_log

SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]
LAYOUT = {"log.npz", "log.csv", "summary.json", "force.png", "path.png", "joints.png"}


def _argv(out, *sets):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(out)]
    for value in [*SHORT, *sets]:
        argv += ["--set", value]
    return argv


def test_out_holds_one_folder_per_run_with_the_documented_files(tmp_path, capsys):
    assert main(_argv(tmp_path)) == 0
    summary = json.loads(capsys.readouterr().out)
    folder = tmp_path / "fr5-experiment-fr5-kinematic-TDAAC"
    assert [p.name for p in tmp_path.iterdir()] == [folder.name]
    assert {p.name for p in folder.iterdir()} == LAYOUT
    assert (summary["robot"], summary["plant"], summary["controller"]) == (
        "fr5",
        "kinematic",
        "TD+AAC",
    )
    assert set(summary) == {*polish.SUMMARY_KEYS, "files"}
    modes = {p.stat().st_mode & 0o777 for p in folder.iterdir()}
    assert len(modes) == 1, modes
    saved = json.loads((folder / "summary.json").read_text())
    assert saved == summary
    _, meta = load_log(folder / "log.npz")
    assert (meta["robot"], meta["plant"], meta["controller"]) == ("fr5", "kinematic", "TD+AAC")


def test_another_robot_or_controller_never_overwrites_a_run(tmp_path, capsys):
    assert main(_argv(tmp_path)) == 0
    assert main(_argv(tmp_path, 'robot.name="ur5"')) == 0
    assert main([*_argv(tmp_path), "--controller", "AC"]) == 0
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "fr5-experiment-fr5-kinematic-AC",
        "fr5-experiment-fr5-kinematic-TDAAC",
        "fr5-experiment-ur5-kinematic-TDAAC",
    ]


def test_log_csv_false_writes_no_csv_and_log_every_thins_the_log(tmp_path, capsys):
    assert main(_argv(tmp_path, "log.csv=false", "log.every=10")) == 0
    summary = json.loads(capsys.readouterr().out)
    folder = tmp_path / "fr5-experiment-fr5-kinematic-TDAAC"
    assert "log.csv" not in {p.name for p in folder.iterdir()}
    channels, meta = load_log(folder / "log.npz")
    assert meta["every"] == 10 and len(channels["t"]) == -(-summary["ticks"] // 10)


def test_a_rerun_replaces_every_file_of_the_earlier_run(tmp_path, capsys):
    folder = tmp_path / "fr5-experiment-fr5-kinematic-TDAAC"
    keep = folder / "notes.txt"  # not ours: never touched
    assert main(_argv(tmp_path)) == 0
    keep.write_text("mine\n")
    assert main(_argv(tmp_path, "log.csv=false")) == 0
    summary = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert {p.name for p in folder.iterdir()} == (LAYOUT - {"log.csv"}) | {"notes.txt"}
    assert "log_csv" not in summary["files"] and keep.read_text() == "mine\n"


def test_a_deferred_interrupt_waits_for_the_step_in_hand():
    with DeferredInterrupt() as interrupt:
        os.kill(os.getpid(), signal.SIGINT)
        assert interrupt.pending
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)  # the old handler is back


def test_ctrl_c_while_writing_says_what_was_saved(tmp_path, capsys, monkeypatch):
    from fr5_admittance.sim.log import TickLog

    save_csv = TickLog.save_csv

    def interrupted_csv(self, path):
        os.kill(os.getpid(), signal.SIGINT)  # arrives while the CSV is being written
        return save_csv(self, path)

    monkeypatch.setattr(TickLog, "save_csv", interrupted_csv)
    assert main(_argv(tmp_path)) == 130
    err = capsys.readouterr().err.strip().splitlines()[-1]
    folder = tmp_path / "fr5-experiment-fr5-kinematic-TDAAC"
    assert err.startswith("error: interrupted while writing the results of a run that ended ")
    assert str(folder / "log.npz") in err and str(folder / "log.csv") in err
    assert "not written: plots" in err
    assert not (folder / "force.png").exists()
    _, meta = load_log(folder / "log.npz")
    assert meta["status"] == "completed"  # the run itself did complete
    # the summary lists the files that were written, the CSV written after it included
    files = json.loads((folder / "summary.json").read_text())["files"]
    assert set(files) == {"log_npz", "summary", "log_csv"}


def test_ctrl_c_during_set_up_says_nothing_was_saved(tmp_path, capsys, monkeypatch):
    import fr5_admittance.sim.scenario as scenario

    def interrupted_build(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario, "build", interrupted_build)
    assert main(_argv(tmp_path)) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: interrupted during set-up, before the run started: nothing was saved"]
    assert not any(tmp_path.iterdir())
