"""``--plant mujoco`` through the commands: polish (log, plots, replay), replay, demo, faults.

One short MuJoCo polish run (a 20 mm pass at 1 ms) is shared by the module; it runs in a
temporary working directory, as every MuJoCo run here does, so nothing lands in the repo.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from fr5_admittance.cli import main
from fr5_admittance.commands.polish import run_polish
from fr5_admittance.sim.log import load_log

SHORT = ("path.length=0.02", "sim.dt=0.001", "controller.ki=20.0", "sim.steady_window=0.1")


@pytest.fixture(scope="module")
def mujoco_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("polish-mujoco")
    here = os.getcwd()
    os.chdir(out)
    try:
        summary = run_polish("paper-plane", SHORT, out, quiet=True, viz="html", plant="mujoco")
    finally:
        os.chdir(here)
    return out, summary


def test_polish_on_mujoco_records_the_plant_and_writes_every_file(mujoco_run):
    out, summary = mujoco_run
    assert summary["status"] == "completed"
    assert summary["plant"] == "mujoco" and summary["plant_info"]["plant"] == "mujoco"
    assert summary["payload"]["source"] == "identified"  # the MuJoCo sensor weighs the tool
    files = {k: Path(v) for k, v in summary["files"].items()}
    assert files["log_npz"].parent.name == "paper-plane-fr5-mujoco-TDAAC"
    for key in ("log_npz", "log_csv", "summary", "force", "path", "joints", "html"):
        assert files[key].is_file(), key
    for key in ("force", "path", "joints"):
        assert files[key].read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert files["html"].stat().st_size > 10_000
    saved = json.loads(files["summary"].read_text())
    assert saved["plant"] == "mujoco"
    assert not (out / "MUJOCO_LOG.TXT").exists()


def test_mujoco_log_has_the_kinematic_channels_and_the_plant(mujoco_run, tmp_path):
    _, summary = mujoco_run
    channels, meta = load_log(summary["files"]["log_npz"])
    assert meta["plant"] == "mujoco"
    assert meta["settings"]["plant"]["kind"] == "mujoco"
    kinematic = run_polish("paper-plane", SHORT, tmp_path, quiet=True)
    kin_channels, _ = load_log(kinematic["files"]["log_npz"])
    assert set(channels) == set(kin_channels)
    for key, values in channels.items():
        assert values.shape[1:] == kin_channels[key].shape[1:], key
    # the truth is the plant's own: the contact felt along the tool, not a copy of the reading
    pressing = channels["force_tool"] > 1.0
    assert pressing.any()
    assert not np.allclose(channels["force_tool"][pressing], channels["force_measured"][pressing])


def test_replay_of_a_mujoco_log(mujoco_run, tmp_path, capsys):
    _, summary = mujoco_run
    html = tmp_path / "again.html"
    assert main(["replay", summary["files"]["log_npz"], "--html", str(html)]) == 0
    assert html.stat().st_size > 10_000
    assert str(html) in capsys.readouterr().out


def test_mujoco_warnings_go_to_stderr_not_to_a_file(tmp_path, monkeypatch, capsys):
    import mujoco

    from fr5_admittance.plants.mujoco import MujocoPlant
    from fr5_admittance.plants.mujoco.plant import WARNINGS
    from fr5_admittance.world import Plane

    monkeypatch.chdir(tmp_path)
    plant = MujocoPlant(Plane(np.eye(4)))
    data = mujoco.MjData(plant.model)
    data.qpos[0] = float("nan")
    before = len(WARNINGS)
    mujoco.mj_checkPos(plant.model, data)
    assert len(WARNINGS) == before + 1 and "QPOS" in WARNINGS[-1]
    assert "warning: MuJoCo:" in capsys.readouterr().err
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_demo_and_faults_take_the_plant_and_refuse_an_unknown_one(capsys):
    assert main(["demo", "--plant", "nope", "--out", "/nonexistent/never"]) == 2
    assert main(["faults", "--plant", "nope"]) == 2
    err = capsys.readouterr().err
    assert "plant" in err and "nope" in err


@pytest.fixture(scope="module")
def mujoco_demo(tmp_path_factory):
    """``demo --quick --plant mujoco``: (exit code, stdout, stderr, summary, out folder)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("demo-mujoco")
    here = os.getcwd()
    os.chdir(out)
    stdout, stderr = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = main(["demo", "--out", str(out), "--quick", "--plant", "mujoco"])
    finally:
        os.chdir(here)
    summary = json.loads((out / "summary.json").read_text())
    return code, stdout.getvalue(), stderr.getvalue(), summary, out


@pytest.mark.slow
def test_quick_demo_runs_its_arm_part_on_mujoco(mujoco_demo):
    _, out, err, summary, folder = mujoco_demo
    assert "demo 2/2: whole-arm polishing, freeform with TD+AAC on mujoco" in err
    assert "FR5, mujoco plant" in out
    assert summary["polish"]["plant"] == "mujoco"
    assert summary["polish"]["plant_info"]["plant"] == "mujoco"
    assert Path(summary["files"]["polish_html"]).is_file()
    assert Path(summary["files"]["polish_log_npz"]).parent.name == "freeform-fr5-mujoco-TDAAC"
    assert not (folder / "MUJOCO_LOG.TXT").exists()


@pytest.mark.slow
def test_quick_demo_on_mujoco_completes(mujoco_demo):
    code, _, _, summary, _ = mujoco_demo
    assert summary["polish"]["status"] == "completed"
    assert code == 0
