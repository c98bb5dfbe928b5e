"""``polish --robot``'s dry run on the emulator, and the robot's bad input refused up front."""

from __future__ import annotations

import contextlib
import io
import math
import socket

import pytest

from _fr5 import LEAN, SHORT, emulated, polish, scenario
from fr5_admittance.cli import main
from fr5_admittance.status import EXIT_CODES


def test_a_dry_run_reads_the_robot_checks_it_and_moves_nothing(tmp_path, capsys):
    with emulated() as (emulator, server):
        code, report, _ = polish(server.port, tmp_path, capsys, extra=["--dry-run"])
        stats = emulator.stats()
    assert code == 0 and report["dry_run"] is True and report["ready"] is True
    assert report["status"] == "completed"
    assert [c["name"] for c in report["checks"]] == [
        "connection",
        "methods",
        "safety",
        "fault",
        "soft_limits",
        "start_pose",
        "workspace",
    ]
    assert all(c["ok"] for c in report["checks"])
    assert report["joints_deg"] == pytest.approx(report["start_joints_deg"], abs=1e-9)
    assert len(report["wrench"]) == 6 and report["tip_to_first_pose_mm"] < 0.01
    # the emulator carried out no command: only queries came
    assert stats["calls"].get("ServoJ", 0) == 0 and stats["servoj"] == 0
    assert not stats["events"]  # no ServoMoveStart, zeroing, stop, ...
    assert report["sent"] == stats["calls"]
    assert any("starts on the part" in note for note in report["notes"])
    assert not (tmp_path / "fr5-experiment-fr5-fr5-TDAAC").exists()


def test_a_dry_run_away_from_the_start_pose_says_where_to_move(tmp_path, capsys):
    away = scenario().q0.copy()
    away[1] -= math.radians(5.0)
    with emulated(q_start=away) as (emulator, server):
        code, report, _ = polish(server.port, tmp_path, capsys, extra=["--dry-run"])
        stats = emulator.stats()
    assert code == EXIT_CODES["robot_not_ready"] and report["ready"] is False
    failed = [c for c in report["checks"] if not c["ok"]]
    assert [c["name"] for c in failed] == ["start_pose"]
    assert "5.000 deg (j2)" in failed[0]["detail"] and "move the arm" in failed[0]["detail"]
    assert report["tip_to_first_pose_mm"] > 10.0
    assert stats["servoj"] == 0 and not stats["events"]


def test_a_dry_run_with_nothing_listening_says_so_on_stderr(tmp_path, capsys):
    with socket.socket() as free:  # a port nobody listens on
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    code, report, err = polish(port, tmp_path, capsys, extra=["--dry-run"])
    assert code == EXIT_CODES["connection_lost"] and report["ready"] is False
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: dry run on fr5://127.0.0.1:")
    assert "connection refused" in lines[0] and not list(tmp_path.iterdir())


def test_a_dry_run_in_words(tmp_path):
    with emulated() as (_, server):
        argv = ["polish", "--scenario", "fr5-experiment", "--dry-run"]
        argv += ["--robot", f"fr5://127.0.0.1:{server.port}", "--out", str(tmp_path)]
        for value in SHORT:
            argv += ["--set", value]
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(argv) == 0
    text = out.getvalue()
    assert f"dry run on fr5://127.0.0.1:{server.port}: ready" in text
    assert "ok   start_pose" in text and "nothing was moved" in text


def test_a_dry_run_with_nobody_listening_is_a_lost_connection(tmp_path, capsys):
    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    code, report, _ = polish(port, tmp_path, capsys, extra=["--dry-run"])
    assert code == EXIT_CODES["connection_lost"] and report["checks"][0]["ok"] is False
    assert "connection refused" in report["checks"][0]["detail"]


ROBOT = ["--robot", "fr5://127.0.0.1:9"]  # refused before anything would connect to it
STORED = ["--set", 'payload.compensation="stored"', "--set", "payload.mass=1.2"]
STORED += ["--set", "payload.com=[0, 0, 0.09]"]


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--robot", "http://10.0.0.1"], "--robot 'http://10.0.0.1'"),
        (["--robot", "fr5://10.0.0.1:99999"], "1..65535"),
        ([*ROBOT, "--plant", "kinematic"], "--plant 'kinematic' cannot go with it"),
        (["--dry-run"], "--dry-run looks at a real robot"),
        ([*ROBOT, "--set", "safety.enabled=false"], "safety.enabled = False"),
        ([*ROBOT, "--set", "sim.dt=0.02"], "sim.dt = 0.02"),
        ([*ROBOT, "--set", "robot.name=ur5"], "robot.name = 'ur5'"),
        ([*ROBOT, "--set", "fr5.timeout=0"], "fr5.timeout"),
        ([*ROBOT, "--set", "fr5.force_sign=2"], "+1 or -1"),
        ([*ROBOT, "--set", "fr5.payload_cog=[1, 2]"], "fr5.payload_cog"),
        ([*ROBOT, "--set", 'fr5.servoj_form="9"'], "fr5.servoj_form"),
        ([*ROBOT, "--set", 'payload.compensation="identify"'], "payload.compensation = 'identify'"),
        (
            [*ROBOT, *STORED, "--set", "fr5.payload_mass=1.2"],
            "fr5.payload_mass = 1.2 is not allowed: expected 0 and fr5.payload_cog = []",
        ),
        ([*ROBOT, "--set", "fr5.start_tolerance=1"], "fr5.start_tolerance"),
        ([*ROBOT, "--set", "realtime.max_lateness=-1"], "realtime.max_lateness"),
        ([*ROBOT, "--set", "realtime.priority=100"], "realtime.priority"),
        (["--set", "realtime.enabled=true", "--set", "safety.enabled=false"], "realtime"),
    ],
)
def test_robot_settings_are_refused_before_anything_runs(args, says, tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--out", str(tmp_path / "out"), *args]
    for value in SHORT:
        argv += ["--set", value]
    assert main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and says in lines[0], lines
    assert captured.out == "" and not (tmp_path / "out").exists()


def test_fr5_settings_without_the_fr5_have_no_effect(tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
    for value in (*SHORT, *LEAN, "fr5.timeout=0.2"):
        argv += ["--set", value]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "--set fr5.timeout=0.2 has no effect: plant.kind 'kinematic' does not read it" in err


def test_the_fault_matrix_is_not_run_on_the_real_arm(capsys):
    assert main(["faults", "--plant", "fr5"]) == 2
    assert "--plant 'fr5' is the real arm" in capsys.readouterr().err


def test_the_real_arm_takes_a_stored_payload_and_is_not_moved_to_identify_one():
    from fr5_admittance.runs import load_scenario
    from fr5_admittance.sim.arm_settings import payload_mode, unused_settings

    robot = ['plant.kind="fr5"', *SHORT]
    # its sensor reads the tool's weight, but auto does not identify it on the arm: off (the
    # start pose's zero takes the weight off there), or stored when given
    config = load_scenario("fr5-experiment", overrides=[*robot, "payload.tilt=0.5"])
    assert payload_mode(config) == "off"
    assert (
        "--set payload.tilt=0.5 has no effect: payload.compensation is 'auto' and plant.kind "
        "'fr5' is not moved to identify" in unused_settings(config)
    )
    stored = [*robot, 'payload.compensation="stored"', "payload.mass=1.2"]
    assert payload_mode(load_scenario("fr5-experiment", overrides=stored)) == "stored"
    simulated = load_scenario("fr5-experiment", overrides=['plant.kind="mujoco"', *SHORT])
    assert payload_mode(simulated) == "identify"
