"""``polish --robot fr5://127.0.0.1:PORT`` against the emulator: the run, its faults, Ctrl-C.

Real sockets on loopback, the real command line. The emulator runs in its own process where
the timing matters (it then shares no interpreter lock with the run), else in a thread.
Times of faults are the run's time (one period per ServoJ the emulator carried out); "within
one period" is checked on that clock, and on the machine's monotonic clock, which both
processes share.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from _fr5 import (
    PATIENT,
    PROCESS_TIMEOUT,
    SHORT,
    EmulateProcess,
    emulated,
    polish,
    polish_argv,
    with_default_sigint,
)
from fr5_admittance.planning import Phase
from fr5_admittance.plants.fr5_protocol import meaning
from fr5_admittance.robot.tool import PolishingTool
from fr5_admittance.runs import load_scenario, run_scenario
from fr5_admittance.sim.log import load_log
from fr5_admittance.sim.scenario import TRUE_FORCE_KEYS
from fr5_admittance.status import EXIT_CODES

DT = 0.008
#: The watchdog of runs whose subject is not it: a busy 2-core machine delays a tick past
#: 8 ms now and then (by 0.4 s once in the benchmark, past 0.5 s at a load of 15), which the
#: default one-period watchdog rightly stops (tested in test_realtime.py); and a call's answer
#: past the default 50 ms timeout.
CALM = ("realtime.max_lateness=1.0", "fr5.timeout=0.5")


def _slack(summary: dict) -> float:
    """How late the run's latest command was [s]: a wall-clock reaction within N periods
    can be late by that much more, and by no more."""
    return summary["realtime"]["late_max_ms"] / 1e3


def _offline(*sets: str) -> dict:
    values = {}
    for text in (*SHORT, *sets):
        key, value = text.split("=", 1)
        values[key] = json.loads(value) if value[0] != '"' else value.strip('"')
    return run_scenario("fr5-experiment", overrides=values)


def _fired(stats: dict, kind: str) -> dict:
    return next(f for f in stats["faults"] if f["kind"] == kind)


def _check_stopped(stats: dict) -> None:
    """The run ended with ServoMoveEnd, then StopMotion, after its last ServoJ."""
    events = [e for e in stats["events"] if e[0] in ("ServoMoveEnd", "StopMotion")]
    assert [e[0] for e in events] == ["ServoMoveEnd", "StopMotion"]
    assert events[0][2] >= stats["last_servoj_wall"] and stats["servoing"] is False


# zeroed: slow (the MuJoCo test below zeroes the sensor in the default run); unzeroed: the
# exact equivalence, default
@pytest.mark.parametrize("zero", [pytest.param(True, marks=pytest.mark.slow), False])
def test_a_run_on_the_emulator_ends_as_the_offline_run(zero, tmp_path, capsys):
    sets = [*CALM, f"fr5.zero_sensor={'true' if zero else 'false'}"]
    with EmulateProcess(wait=False) as emulate:
        offline = _offline()  # while the emulator starts
        code, summary, _ = polish(emulate.wait().port, tmp_path, capsys, *sets)
        stats = emulate.stop()
    assert code == 0 and summary["status"] == offline["status"] == "completed"
    assert summary["plant"] == "fr5" and summary["ticks"] == offline["ticks"]
    if zero:  # the zero is one noisy reading (0.1 N noise): the peak moves a little
        assert summary["peak_N"] == pytest.approx(offline["peak_N"], rel=0.1)
    else:  # the same plant, the same noise: the same run, to rounding through degrees
        assert summary["peak_N"] == pytest.approx(offline["peak_N"], abs=1e-6)
        assert summary["rms_N"] == pytest.approx(offline["rms_N"], abs=1e-6)
    timing = summary["realtime"]
    assert timing["ticks"] == stats["servoj"] == summary["ticks"] - 1
    assert timing["period_s"] == DT and timing["compute_p99_ms"] > 0.0
    assert 0.0 <= timing["late_p99_ms"] and 0 <= timing["missed"] <= timing["ticks"]
    assert timing["stops"] == {"ServoMoveEnd": 0, "StopMotion": 0}
    assert stats["servoj_without_start"] == 0 and not stats["refused"]
    _check_stopped(stats)
    for key in TRUE_FORCE_KEYS:  # a robot has no ground truth; the simulation has
        assert summary[key] is None and offline[key] is not None
    assert summary["plant_info"]["plant"] == "fr5" and summary["payload"] is None


def test_the_mujoco_emulator_and_a_stored_tool_payload_end_as_offline(tmp_path, capsys):
    # the MuJoCo plant's sensor reads the tool's weight: offline the stack identifies it
    # (payload.compensation = auto); on the robot it is stored, the sensor zeroed at the start
    # pose, where the stored tool's weight then is the zero's offsets
    config = load_scenario("fr5-experiment", overrides=list(SHORT))
    mass, offset = config["robot.tool_mass"], config["robot.tool_offset"]
    com = [float(c) for c in PolishingTool(offset, mass).inertia().lever]
    stored = ['payload.compensation="stored"', f"payload.mass={mass}", f"payload.com={com}"]
    with EmulateProcess("--plant", "mujoco", wait=False) as emulate:
        offline = _offline('plant.kind="mujoco"')  # while the emulator starts
        assert emulate.wait().listening["plant"] == "mujoco"
        code, summary, _ = polish(emulate.port, tmp_path, capsys, *CALM, *stored)
        stats = emulate.stop()
    assert offline["payload"]["source"] == "identified"
    assert code == 0 and summary["status"] == offline["status"] == "completed"
    assert summary["peak_N"] == pytest.approx(offline["peak_N"], rel=0.1)
    payload = summary["payload"]
    assert payload["source"] == "stored" and payload["mass_kg"] == mass
    # the tool hangs straight down at the start: the zero holds its whole weight along z
    assert abs(payload["force_bias_N"][2]) == pytest.approx(mass * 9.81, rel=0.02)
    for key in TRUE_FORCE_KEYS:
        assert summary[key] is None and offline[key] is not None
    assert stats["servoj"] == summary["realtime"]["ticks"] == summary["ticks"] - 1
    assert stats["calls"]["FT_SetZero"] == 1 and not stats["refused"]
    _check_stopped(stats)


@pytest.mark.slow
def test_the_whole_fr5_experiment_on_the_emulator(tmp_path, capsys):
    from fr5_admittance.cli import main

    with EmulateProcess(short=False) as emulate:
        argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
        argv += ["--robot", f"fr5://127.0.0.1:{emulate.port}", "--set", CALM[0], "--set", CALM[1]]
        code = main(argv)
        summary = json.loads(capsys.readouterr().out)
        stats = emulate.stop()
    offline = run_scenario("fr5-experiment")
    assert code == 0 and summary["status"] == offline["status"] == "completed"
    assert summary["peak_N"] == pytest.approx(offline["peak_N"], rel=0.1)
    assert summary["realtime"]["ticks"] == stats["servoj"] == offline["ticks"] - 1


def test_a_safety_stop_mid_run_stops_the_servo_stream_within_a_period(tmp_path, capsys):
    with EmulateProcess("--fault", "safety_stop@0.8") as emulate:
        code, summary, err = polish(emulate.port, tmp_path, capsys, *CALM)
        stats = emulate.stop()
    fired = _fired(stats, "safety_stop")
    assert code == EXIT_CODES["safety_stop"] and summary["status"] == "safety_stop"
    assert "safety stop" in summary["reason"] and "no ServoJ was sent" in summary["reason"]
    assert "run ended with status safety_stop" in err
    assert stats["servoj_after_fault"] == 0 and not stats["refused"]
    assert summary["status_time_s"] - fired["run_s"] <= DT + 1e-9
    assert stats["safety_seen_wall"] - fired["wall"] <= DT + _slack(summary)
    _check_stopped(stats)
    assert (tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz").exists()


def test_a_disconnect_is_a_lost_connection_within_two_periods(tmp_path, capsys):
    with EmulateProcess("--fault", "disconnect@0.8") as emulate:
        code, summary, _ = polish(emulate.port, tmp_path, capsys, *CALM)
        stats = emulate.stop(ends_by_itself=True)  # the disconnect ends it
    fired = _fired(stats, "disconnect")
    assert code == EXIT_CODES["connection_lost"] and summary["status"] == "connection_lost"
    assert "closed the connection" in summary["reason"]
    assert summary["status_time_s"] - fired["run_s"] <= 2 * DT + 1e-9
    _, meta = load_log(tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz")
    assert meta["status_monotonic_s"] - fired["wall"] <= 2 * DT + _slack(summary)
    # the stops were tried, and the controller was gone
    for method in ("ServoMoveEnd", "StopMotion"):
        assert "connection refused" in summary["realtime"]["stops"][method]


def test_latency_spikes_of_20_ms_are_counted_and_the_force_stays_below_its_limit(tmp_path, capsys):
    spikes = [arg for t in (0.7, 1.2, 1.7, 2.2) for arg in ("--fault", f"spike@{t}")]
    with EmulateProcess(*spikes, "--spike-ms", "20") as emulate:
        code, summary, _ = polish(emulate.port, tmp_path, capsys, *CALM)
        stats = emulate.stop()
    assert len(stats["faults"]) == 4
    assert code == 0 and summary["status"] == "completed"
    timing = summary["realtime"]
    assert timing["over_one_period"] >= 4 and timing["missed"] >= 4
    assert timing["late_max_ms"] >= 20.0 - DT * 1e3
    assert summary["peak_N"] < summary["force_limit_N"]


@pytest.mark.slow  # the watchdog's safe stop is in the default run in test_realtime.py
def test_a_spike_beyond_the_watchdog_is_a_safe_stop_that_retracts(tmp_path, capsys):
    # a 150 ms spike against a 0.1 s watchdog: far beyond what a busy machine adds by itself
    with EmulateProcess("--fault", "spike@0.6", "--spike-ms", "150") as emulate:
        code, summary, _ = polish(
            emulate.port, tmp_path, capsys, "realtime.max_lateness=0.1", "fr5.timeout=0.5"
        )
        stats = emulate.stop()
    assert code == EXIT_CODES["deadline_missed"] and summary["status"] == "deadline_missed"
    assert summary["status_time_s"] >= 0.6 and "ms late" in summary["reason"]
    assert summary["peak_N"] < summary["force_limit_N"]
    channels, _ = load_log(tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz")
    k = summary["status_tick"]
    assert channels["force_measured"][k - 1] > 5.0  # pressing when it stopped
    assert np.all(channels["phase"][k:] == int(Phase.RETRACT))  # retract to the end
    assert channels["force_measured"][-1] < 0.5  # off the part
    _check_stopped(stats)


def test_error_14_mid_run_is_refused_with_the_vendors_meaning(tmp_path, capsys):
    with emulated(faults=["error14@0.8"]) as (emulator, server):
        code, summary, _ = polish(server.port, tmp_path, capsys, *PATIENT)
        stats = emulator.stats()
    assert code == EXIT_CODES["robot_error"] and summary["status"] == "robot_error"
    assert f"ServoJ with error 14: {meaning(14)}" in summary["reason"]
    assert stats["refused"] == {"14": 1}  # the one ServoJ it refused, and none after
    _check_stopped(stats)


def test_error_14_before_the_run_moves_nothing(tmp_path, capsys):
    with emulated(faults=["error14@0"]) as (emulator, server):
        code, summary, _ = polish(server.port, tmp_path, capsys, *PATIENT)
        stats = emulator.stats()
    assert code == EXIT_CODES["robot_error"] and summary["ticks"] == 0
    assert "reports fault" in summary["reason"] and stats["calls"].get("ServoJ", 0) == 0


def test_a_hung_controller_is_a_lost_connection_after_its_timeout(tmp_path, capsys):
    with emulated(faults=["hang@0.8"]) as (emulator, server):
        # 0.2 s: short, and longer than a busy machine holds a thread emulator's answer
        code, summary, _ = polish(server.port, tmp_path, capsys, *CALM, "fr5.timeout=0.2")
        fired = _fired(emulator.stats(), "hang")
    assert code == EXIT_CODES["connection_lost"] and "within 200 ms" in summary["reason"]
    _, meta = load_log(tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz")
    assert meta["status_monotonic_s"] - fired["wall"] < 0.2 + DT + _slack(summary)
    for method in ("ServoMoveEnd", "StopMotion"):
        assert "no answer" in summary["realtime"]["stops"][method]


def test_ctrl_c_ends_the_servo_stream_saves_the_log_and_exits_130(tmp_path):
    with emulated() as (emulator, server):
        argv = [
            sys.executable,
            "-m",
            "fr5_admittance",
            *polish_argv(server.port, tmp_path, *PATIENT),
        ]
        process = subprocess.Popen(
            argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=with_default_sigint
        )
        try:
            deadline = time.monotonic() + PROCESS_TIMEOUT
            while emulator.stats()["servoj"] < 50:  # well into the run
                assert process.poll() is None and time.monotonic() < deadline
                time.sleep(0.02)
            process.send_signal(signal.SIGINT)
            _, err = process.communicate(timeout=PROCESS_TIMEOUT)
        finally:
            if process.poll() is None:
                process.kill()
        stats = emulator.stats()
    assert process.returncode == 130
    message = err.decode().strip().splitlines()[-1]
    log_path = tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz"
    assert message.startswith("error: interrupted at tick") and str(log_path) in message
    _check_stopped(stats)
    channels, meta = load_log(log_path)
    assert meta["status"] == "interrupted" and meta["robot_stop"] == {
        "ServoMoveEnd": 0,
        "StopMotion": 0,
    }
    assert 50 <= meta["ticks"] < 384 and len(channels["t"]) == meta["ticks"]
    assert stats["servoj"] == meta["realtime"]["ticks"]


def test_a_run_near_the_start_pose_starts_from_where_the_arm_is(tmp_path, capsys):
    from _fr5 import scenario

    q_start = scenario().q0.copy()
    q_start[0] += np.radians(0.3)  # within fr5.start_tolerance (0.5 deg)
    with emulated(q_start=q_start) as (_, server):
        code, summary, _ = polish(server.port, tmp_path, capsys, *PATIENT)
    assert code == 0 and summary["status"] == "completed"
    channels, _ = load_log(tmp_path / "fr5-experiment-fr5-fr5-TDAAC" / "log.npz")
    assert channels["q"][0] == pytest.approx(q_start, abs=1e-12)
