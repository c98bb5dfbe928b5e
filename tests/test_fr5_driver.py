"""The FR5 driver against the emulator over a real socket: units, readiness, the stops.

The units test puts a plant of its own behind the emulated controller, so every value the
driver sends (joints) and reads (joints, wrench) is compared with what the plant saw and
said, through degrees, XML-RPC and the driver's conversions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _fr5 import emulated, scenario
from fr5_admittance.emulator import EmulatedFr5, running
from fr5_admittance.plants.fr5 import Fr5Plant
from fr5_admittance.plants.plant import NO_TRUTH, Observation, PlantFault

DT = 0.008
LOWER = np.radians([-175.0, -265.0, -162.0, -265.0, -175.0, -175.0])
UPPER = np.radians([175.0, 85.0, 162.0, 85.0, 175.0, 175.0])


class EchoPlant:
    """A plant that is where it is told and reads what the test says (units under test)."""

    dt, truth = DT, NO_TRUTH

    def __init__(self) -> None:
        self.commanded: list[np.ndarray] = []
        self.wrench = np.zeros(6)
        self.q = np.zeros(6)

    def reset(self, q0):
        self.q = np.array(q0, dtype=float)
        return Observation(0.0, self.q, self.wrench.copy())

    def step(self, q_cmd):
        self.commanded.append(np.array(q_cmd))
        self.q = np.array(q_cmd, dtype=float)
        return Observation(0.0, self.q, self.wrench.copy())

    def close(self):
        pass


def _driver(server, **options) -> Fr5Plant:
    options.setdefault("zero_sensor", False)
    return Fr5Plant("127.0.0.1", server.port, DT, timeout=2.0, **options)


joints = st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in zip(LOWER, UPPER, strict=True)))
forces = st.floats(-500.0, 500.0, allow_nan=False)
moments = st.floats(-50.0, 50.0, allow_nan=False)
wrenches = st.tuples(forces, forces, forces, moments, moments, moments)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_joints_and_wrench_round_trip_through_driver_and_emulator(sign):
    plant = EchoPlant()
    start = 0.5 * (LOWER + UPPER)
    emulator = EmulatedFr5(plant, DT, start, np.column_stack((LOWER, UPPER)))
    with running(emulator, port=0) as server, _driver(server, force_sign=sign) as driver:
        driver.reset(start)

        @settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
        @given(joints, wrenches)
        def round_trip(q, wrench):
            plant.wrench = np.array(wrench)
            observation = driver.step(np.array(q))
            # the plant got the joints the driver was given [rad], through degrees on the wire
            assert plant.commanded[-1] == pytest.approx(q, rel=1e-14, abs=1e-14)
            assert emulator.stats()["joints_deg"] == pytest.approx(np.degrees(q), abs=1e-12)
            # and the driver reads back the plant's joints [rad] and wrench [N, N m]
            assert observation.q == pytest.approx(q, rel=1e-14, abs=1e-14)
            assert observation.wrench.tolist() == [sign * w for w in wrench]

        round_trip()
        assert driver.sent["ServoJ"] == len(plant.commanded)


def test_a_run_starts_only_at_the_start_pose():
    q0 = scenario().q0
    away = q0.copy()
    away[0] += math.radians(2.0)
    with emulated(q_start=away) as (emulator, server):
        driver = _driver(server)
        with pytest.raises(PlantFault) as fault:
            driver.reset(q0)
        driver.close()
        stats = emulator.stats()
    assert fault.value.status == "robot_not_ready"
    assert "2.000 deg (j1)" in fault.value.reason and "move the arm to the start pose" in (
        fault.value.reason
    )
    # nothing was set up or moved; the run still ended with both stops
    assert "ServoMoveStart" not in stats["calls"] and "ServoJ" not in stats["calls"]
    assert "FT_SetZero" not in stats["calls"]
    assert [e[0] for e in stats["events"]] == ["ServoMoveEnd", "StopMotion"]


@pytest.mark.parametrize(
    ("fault", "status", "says"),
    [
        ("safety_stop@0", "safety_stop", "code 99: safety stop"),
        ("error14@0", "robot_error", "reports fault"),
    ],
)
def test_a_faulted_controller_is_refused_before_anything_moves(fault, status, says):
    with emulated(faults=[fault]) as (emulator, server):
        driver = _driver(server)
        with pytest.raises(PlantFault) as refused:
            driver.reset(scenario().q0)
        driver.close()
        stats = emulator.stats()
    assert refused.value.status == status and says in refused.value.reason
    assert "ServoMoveStart" not in stats["calls"] and stats["calls"].get("ServoJ", 0) == 0


def test_soft_limits_tighter_than_the_ik_range_are_refused():
    with emulated() as (emulator, server):
        soft = emulator.soft_limits
        wide = (soft[:, 0].copy(), soft[:, 1].copy())
        wide[1][2] += math.radians(1.0)  # the IK may take j3 1 deg beyond the soft limit
        driver = _driver(server, joint_range=wide)
        with pytest.raises(PlantFault) as fault:
            driver.reset(scenario().q0)
        driver.close()
    assert fault.value.status == "robot_not_ready"
    assert "j3 IK range" in fault.value.reason and "ik.position_margin" in fault.value.reason


def test_a_controller_without_a_needed_method_is_not_ready():
    with emulated() as (emulator, server):
        del emulator._methods["GetSafetyStopState"]
        driver = _driver(server)
        with pytest.raises(PlantFault) as fault:
            driver.reset(scenario().q0)
        driver.close()
    assert fault.value.status == "robot_not_ready"
    assert "GetSafetyStopState" in fault.value.reason and "not supported" in fault.value.reason


@pytest.mark.parametrize("http", ["lean", "stdlib"])
def test_a_started_run_sets_the_sensor_up_and_ends_with_both_stops(http):
    with emulated(http=http) as (emulator, server):
        driver = _driver(server, zero_sensor=True, payload_mass=1.2, payload_cog=(0, 0, 0.05))
        first = driver.reset(scenario().q0)
        for _ in range(5):
            driver.step(first.q)
        driver.close()
        stats = emulator.stats()
    names = [e[0] for e in stats["events"]]
    assert names == [
        "FT_SetRCS",
        "SetForceSensorPayload",
        "SetForceSensorPayloadCog",
        "FT_SetZero",
        "ServoMoveStart",
        "ServoMoveEnd",
        "StopMotion",
    ]
    assert stats["servoj"] == 5 and stats["payload"] == pytest.approx([1.2, 0.0, 0.0, 50.0])
    assert driver.stop_answers == {"ServoMoveEnd": 0, "StopMotion": 0}
    assert stats["servoing"] is False


def test_stops_are_still_tried_after_the_connection_is_lost():
    with emulated(faults=["disconnect@0.04"]) as (emulator, server):
        driver = _driver(server)
        first = driver.reset(scenario().q0)
        with pytest.raises(PlantFault) as lost:
            for _ in range(10):
                driver.step(first.q)
        driver.close()
        stats = emulator.stats()
    assert lost.value.status == "connection_lost"
    assert stats["servoj"] == 5  # 40 ms of 8 ms periods, then the controller went away
    for method in ("ServoMoveEnd", "StopMotion"):
        assert "connection refused" in driver.stop_answers[method]


def test_a_safety_stop_mid_run_sends_no_further_servoj():
    with emulated(faults=["safety_stop@0.08"]) as (emulator, server):
        driver = _driver(server)
        first = driver.reset(scenario().q0)
        with pytest.raises(PlantFault) as stop:
            for _ in range(20):
                driver.step(first.q)
        driver.close()
        stats = emulator.stats()
    assert stop.value.status == "safety_stop" and "no ServoJ was sent" in stop.value.reason
    assert stats["servoj"] == 10 and stats["servoj_after_fault"] == 0
    assert stats["calls"]["ServoJ"] == 10
