"""The emulated FR5 controller, over a real socket: the documented behaviour, faults, delays.

Calls go through the driver's own client (timeouts, error codes) or Python's stock
``xmlrpc.client``; the emulator serves from a thread of this process, or as
``fr5-admittance emulate`` in a process of its own.
"""

from __future__ import annotations

import gc
import signal
import subprocess
import sys
import time
import xmlrpc.client

import pytest

from _fr5 import PROCESS_TIMEOUT, SHORT, EmulateProcess, emulated
from fr5_admittance.cli import main
from fr5_admittance.emulator.controller import NOT_STARTED_BLOCK
from fr5_admittance.plants.fr5_client import Fr5Client
from fr5_admittance.plants.fr5_protocol import deg, servoj_args
from fr5_admittance.plants.plant import PlantFault

DT = 0.008


def _client(server, timeout: float = 2.0) -> Fr5Client:
    return Fr5Client("127.0.0.1", server.port, timeout)


def _start_deg(emulator) -> list[float]:
    return emulator.stats()["joints_deg"]


def test_servoj_without_servo_move_start_blocks_and_moves_nothing():
    with emulated() as (emulator, server):
        client = _client(server, timeout=0.3)
        q = _start_deg(emulator)
        start = time.perf_counter()
        with pytest.raises(PlantFault) as fault:
            client.command("ServoJ", *servoj_args("8", q, DT, 1))
        assert fault.value.status == "connection_lost" and "no answer" in fault.value.reason
        assert time.perf_counter() - start < NOT_STARTED_BLOCK
        stats = emulator.stats()
        assert stats["servoj_without_start"] == 1 and stats["servoj"] == 0


def test_servoj_in_each_form_steps_the_arm_and_bad_ones_are_refused():
    with emulated() as (emulator, server):
        client = _client(server)
        q = _start_deg(emulator)
        assert client.command("ServoMoveStart") == 0
        for form in ("8", "7", "6"):
            assert client.command("ServoJ", *servoj_args(form, q, DT, 7)) == 0
        assert emulator.stats()["servoj"] == 3 and emulator.time == pytest.approx(3 * DT)
        args = servoj_args("8", q, DT, 8)
        assert client.command("ServoJ", *args[:5]) == 3  # argument count
        assert client.command("ServoJ", *servoj_args("8", q, 0.004, 8)) == 4  # not the period
        beyond = list(q)
        beyond[2] = 170.0  # j3 is limited to 162 deg
        assert client.command("ServoJ", *servoj_args("8", beyond, DT, 9)) == 29
        stats = emulator.stats()
        assert stats["servoj"] == 3 and stats["refused"] == {"3": 1, "4": 1, "29": 1}
        assert client.command("ServoMoveEnd") == 0
        assert [e[0] for e in stats["events"]] == ["ServoMoveStart"]


def test_the_arm_follows_servoj_and_reports_in_degrees():
    with emulated() as (emulator, server):
        client = _client(server)
        q = _start_deg(emulator)
        client.command("ServoMoveStart")
        target = [v + 0.01 for v in q]
        client.command("ServoJ", *servoj_args("8", target, DT, 1))
        measured = client.query("GetActualJointPosDegree", 1, values=6)
        # the scenario's servo lags (4 ms): one period takes each joint most of the way
        for before, now, goal in zip(q, measured, target, strict=True):
            assert before + 0.005 < now < goal


def test_error14_refuses_motion_until_the_fault_is_reset():
    with emulated(faults=["error14@0"]) as (emulator, server):
        client = _client(server)
        assert client.command("ServoMoveStart") == 14
        assert client.query("GetRobotErrorCode", values=2) != [0, 0]
        assert client.command("ResetAllError") == 0
        assert client.query("GetRobotErrorCode", values=2) == [0, 0]
        assert client.command("ServoMoveStart") == 0
        assert emulator.stats()["faults"][0]["kind"] == "error14"


def test_a_safety_stop_shows_on_the_inputs_and_refuses_servoj():
    with emulated(faults=["safety_stop@0.016"]) as (emulator, server):
        client = _client(server)
        q = _start_deg(emulator)
        client.command("ServoMoveStart")
        for k in (1, 2):
            assert client.query("GetSafetyStopState", values=2) == [0, 0]
            assert client.command("ServoJ", *servoj_args("8", q, DT, k)) == 0
        assert client.query("GetSafetyStopState", values=2) == [1, 0]
        assert client.command("ServoJ", *servoj_args("8", q, DT, 3)) == 14
        stats = emulator.stats()
        assert stats["servoj"] == 2 and stats["servoj_after_fault"] == 1
        assert stats["safety_seen_wall"] > 0


def test_the_sensor_zero_is_taken_and_removed():
    with emulated() as (emulator, server):
        client = _client(server)
        emulator._wrench[:] = [1.0, -2.0, -3.5, 0.1, 0.2, 0.3]  # a reading to zero
        raw = client.query("FT_GetForceTorqueOrigin", 0, values=6)
        assert client.query("FT_GetForceTorqueRCS", 0, values=6) == raw
        assert client.command("FT_SetZero", 1) == 0
        assert client.query("FT_GetForceTorqueRCS", 0, values=6) == [0.0] * 6
        assert client.command("FT_SetZero", 0) == 0
        assert client.query("FT_GetForceTorqueRCS", 0, values=6) == raw
        assert client.command("FT_SetZero", 2) == 4


def test_a_disconnect_closes_and_refuses_connections():
    with emulated(faults=["disconnect@0"]) as (_, server):
        with pytest.raises(PlantFault) as fault:
            _client(server).query("GetControllerIP", values=1)
        assert fault.value.status == "connection_lost"
        with pytest.raises(PlantFault) as refused:
            _client(server).query("GetControllerIP", values=1)
        assert "connection refused" in refused.value.reason


def test_a_hung_controller_answers_nothing():
    with emulated(faults=["hang@0"]) as (_, server):
        start = time.perf_counter()
        with pytest.raises(PlantFault) as fault:
            _client(server, timeout=0.2).query("GetControllerIP", values=1)
        assert fault.value.status == "connection_lost" and "within 200 ms" in fault.value.reason
        assert 0.2 <= time.perf_counter() - start < 1.0


def test_latency_jitter_spikes_and_drops():
    with emulated(faults=["spike@0"], latency=0.004, jitter=0.002, spike=0.03) as (_, server):
        client = _client(server)
        times = []
        for _ in range(11):
            start = time.perf_counter()
            client.query("GetControllerIP", values=1)
            times.append(time.perf_counter() - start)
        assert times[0] >= 0.034  # the spike: the first call at or after t = 0
        assert all(t >= 0.004 for t in times[1:])
        assert min(times[1:]) < 0.03 and sorted(times[1:])[5] < 0.0065 + 0.005
    with emulated(drop=1.0) as (_, server):
        with pytest.raises(PlantFault) as fault:
            _client(server, timeout=0.2).query("GetControllerIP", values=1)
        assert fault.value.status == "connection_lost" and server.dropped == 1


@pytest.mark.parametrize("http", ["lean", "stdlib"])
def test_stock_xmlrpc_and_both_request_handlers_interoperate(http):
    with emulated(http=http) as (emulator, server):
        stock = xmlrpc.client.ServerProxy(server.url)
        ours = _client(server)
        assert stock.GetActualJointPosDegree(1) == [0, *deg(emulator._q)]
        assert ours.query("GetActualJointPosDegree", 1, values=6) == deg(emulator._q)
        assert stock.ServoMoveStart() == 0 and ours.command("ServoMoveEnd") == 0
        with pytest.raises(xmlrpc.client.Fault, match="not supported"):
            stock.NoSuchMethod()
        assert stock.emulator.stats()["calls"]["ServoMoveStart"] == 1
        stock("close")()


def test_emulate_listens_on_loopback_says_so_and_stops_with_its_counts():
    with EmulateProcess() as emulate:
        listening = emulate.listening
        assert listening["host"] == "127.0.0.1" and listening["loopback"] is True
        assert listening["port"] > 0 and listening["plant"] == "kinematic"
        client = Fr5Client("127.0.0.1", emulate.port, 2.0)
        assert client.command("ServoMoveStart") == 0
        stats = emulate.stop()
    assert stats["calls"] == {"ServoMoveStart": 1} and stats["servoing"] is True


@pytest.mark.slow  # a second emulate process; the JSON one above says loopback in the default run
def test_emulate_in_words_names_the_loopback_address():
    argv = [sys.executable, "-m", "fr5_admittance", "emulate", "--port", "0"]
    for value in SHORT:
        argv += ["--set", value]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = process.stdout.readline()
        process.send_signal(signal.SIGTERM)
        out, _ = process.communicate(timeout=PROCESS_TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    assert "http://127.0.0.1:" in line and "this machine only (loopback)" in line
    assert process.returncode == 0 and "stopped" in out


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--port", "70000"], "--port = 70000"),
        (["--drop", "1.5"], "--drop = 1.5"),
        (["--latency-ms", "-1"], "--latency-ms = -1.0"),
        (["--fault", "boom@1"], "--fault 'boom@1'"),
        (["--fault", "hang@-1"], "--fault 'hang@-1'"),
        (["--fault", "hang"], "KIND@T"),
        (["--plant", "fr5"], "--plant = 'fr5'"),
        (["--plant", "nope"], "plant.kind = 'nope'"),
        (["--host", "a b"], "--host = 'a b'"),
        (["--start-joints", "1,2,x"], "--start-joints"),
        (["--start-joints", "1,2,3"], "start joints"),
        (["--set", "sim.dt=-1"], "sim.dt"),
    ],
)
def test_emulate_refuses_bad_input_in_one_line(args, says, capsys):
    assert main(["emulate", "--port", "0", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and says in err[0], err


def test_emulate_refuses_a_port_in_use(capsys):
    with emulated() as (_, server):
        argv = ["emulate", "--port", str(server.port), *sum([["--set", s] for s in SHORT], [])]
        assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot listen there" in err and "in use" in err
    assert gc.get_freeze_count() == 0  # its set-up is back in the collector's care
