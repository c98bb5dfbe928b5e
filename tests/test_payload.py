"""Tool payload: least-squares identification, and the compensated reading on both plants."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.robot.tool import PolishingTool
from fr5_admittance.runs import load_scenario
from fr5_admittance.sim.faults import BASE_OVERRIDES
from fr5_admittance.sim.scenario import build
from fr5_admittance.stack.payload import (
    Calibration,
    Payload,
    ToolInertia,
    calibration_poses,
    check_poses,
    identify_payload,
)

# the tool: 1.5 kg, its centre of mass where the stack's tool model puts it
TOOL_MASS = 1.5
TRUE_COM = np.array(PolishingTool(0.18, TOOL_MASS).inertia().lever)


def _rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    return pin.utils.rpyToMatrix(rx, ry, rz)


WELL_SPREAD = [
    _rotation(math.pi, 0.0, 0.0),
    _rotation(math.pi + 0.6, 0.0, 0.0),
    _rotation(math.pi - 0.6, 0.0, 0.0),
    _rotation(math.pi, 0.6, 0.0),
    _rotation(math.pi, -0.6, 0.0),
    _rotation(math.pi + 0.6, 0.0, 1.5),
]


@settings(max_examples=40, deadline=None)
@given(
    mass=st.floats(0.1, 5.0),
    com=st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3),
    biases=st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6),
)
def test_identification_recovers_an_exact_payload(mass, com, biases):
    true = Payload(mass, tuple(com), tuple(biases[:3]), tuple(biases[3:]))
    readings = [np.array(true.wrench(R)) for R in WELL_SPREAD]
    found = identify_payload(WELL_SPREAD, readings)
    assert found.mass == pytest.approx(mass, rel=1e-9, abs=1e-9)
    assert np.allclose(found.com, com, atol=1e-9)
    assert np.allclose(found.force_bias, biases[:3], atol=1e-9)
    assert np.allclose(found.torque_bias, biases[3:], atol=1e-9)
    assert found.residual < 1e-9
    for R in WELL_SPREAD:  # and compensation leaves nothing at any of the poses
        assert np.allclose(found.compensate(true.wrench(R), R), 0.0, atol=1e-9)


def test_orientations_too_alike_are_refused():
    same = [WELL_SPREAD[0]] * 4
    with pytest.raises(InvalidParameter, match="payload poses"):
        check_poses(same)
    readings = [np.array(Payload(1.0, (0, 0, 0.1)).wrench(R)) for R in same]
    with pytest.raises(InvalidParameter, match="tilt the wrist further"):
        identify_payload(same, readings)
    with pytest.raises(InvalidParameter, match="at least 3"):
        identify_payload(WELL_SPREAD[:2], readings[:2])


def test_a_weightless_tool_has_only_offsets():
    readings = [np.array([0.1, 0.2, 0.3, 0.01, 0.02, 0.03])] * len(WELL_SPREAD)
    found = identify_payload(WELL_SPREAD, readings)
    assert abs(found.mass) < 1e-9
    assert found.com == (0.0, 0.0, 0.0)
    assert np.allclose(found.torque_bias, [0.01, 0.02, 0.03])


def test_calibration_poses_stay_inside_the_limits():
    lower, upper = -np.ones(6), np.ones(6)
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.95, 0.0])
    poses = calibration_poses(q, lower, upper, 0.6, 0.02)
    assert len(poses) == 7
    for pose in poses:
        assert np.all(pose >= lower + 0.02 - 1e-12) and np.all(pose <= upper - 0.02 + 1e-12)
    assert poses[1][4] == pytest.approx(0.35)  # +0.6 would leave: mirrored


def _runner(plant: str, **sets):
    config = load_scenario(
        "fr5-experiment",
        plant=plant,
        overrides={"robot.tool_mass": TOOL_MASS, "sensor.tool_weight": True, **sets},
    )
    return build(config)


def _reorientation(start: np.ndarray) -> list[np.ndarray]:
    """A full wrist reorientation: the tool tilted both ways, spun through a whole turn."""
    poses = []
    for tilt in (-0.7, 0.0, 0.7):
        for spin in np.linspace(-math.pi, math.pi, 9):
            pose = start.copy()
            pose[3] += 0.5 * tilt
            pose[4] += tilt
            pose[5] += spin
            poses.append(pose)
    return poses


@pytest.mark.parametrize("plant", ["kinematic", "mujoco"])
def test_payload_identified_and_compensated(plant):
    runner = _runner(plant)  # the scenario's sensor noise (0.1 N per axis) on
    assert runner.calibration is not None  # auto: the reading has the weight
    payload = runner.calibrate()
    assert payload.mass == pytest.approx(TOOL_MASS, rel=0.02)
    assert np.linalg.norm(np.array(payload.com) - TRUE_COM) < 0.005
    # the compensated reading at rest over a full wrist reorientation, noise off
    quiet = _runner(plant, **{"sensor.noise_std": 0.0})
    quiet.stack.payload = payload
    start = quiet.calibration.start
    rotations, wrenches = quiet.static_readings(Calibration(start, _reorientation(start), 40))
    raw = max(np.linalg.norm(w[:3]) for w in wrenches)
    assert raw == pytest.approx(TOOL_MASS * 9.81, rel=0.01)  # it read the weight
    pairs = zip(rotations, wrenches, strict=True)
    left = [np.linalg.norm(payload.compensate(w, R)[:3]) for R, w in pairs]
    assert max(left) < 0.3, left


def test_stored_payload_is_used_and_off_means_raw():
    stored = _runner(
        "kinematic",
        **{
            "payload.compensation": "stored",
            "payload.mass": TOOL_MASS,
            "payload.com": TRUE_COM.tolist(),
            "payload.inertia": True,  # the kinematic sensor reads the tool's m a too
            "sensor.noise_std": 0.0,
        },
    )
    assert stored.calibration is None
    assert stored.stack.payload.mass == TOOL_MASS
    stored.run()
    summary_force = stored.metrics.summary()["peak_N"]
    assert summary_force == pytest.approx(stored.true_metrics.summary()["peak_N"], rel=1e-3)
    off = _runner("kinematic", **{"payload.compensation": "off"})
    assert off.calibration is None and off.stack.payload is None


def _force_trace(**sets) -> np.ndarray:
    runner = build(
        load_scenario(
            "fr5-experiment",
            overrides={
                "robot.tool_mass": TOOL_MASS,
                "sensor.noise_std": 0.0,
                "path.length": 0.03,
                **sets,
            },
        )
    )
    runner.run()
    assert runner.log.meta["status"] == "completed"
    return runner.log.arrays["force_measured"][: runner.log.ticks]


def test_weight_and_inertia_compensated_give_the_force_of_a_sensor_without_the_tool():
    """The kinematic sensor reads m g - m a; the stack, knowing the tool, takes both off.

    Through the sensor's 100 Hz low-pass (the scenario's): the compensation shapes its
    estimate as the reading is shaped. Without the inertia term the force the controller sees
    keeps the tool's m a.
    """
    stored = {
        "sensor.tool_weight": True,
        "payload.compensation": "stored",
        "payload.mass": TOOL_MASS,
        "payload.com": TRUE_COM.tolist(),
    }
    bare = _force_trace()
    compensated = _force_trace(**stored, **{"payload.inertia": True})
    np.testing.assert_allclose(compensated, bare, rtol=0.0, atol=1e-6)
    weight_only = _force_trace(**stored, **{"payload.inertia": False})
    assert np.max(np.abs(weight_only - bare)) > 0.01  # [N] the tool's m a, regulated on


def test_tool_inertia_is_m_a_in_sensor_axes_delayed_and_filtered_like_the_reading():
    payload = Payload(2.0, (0.0, 0.0, 0.1))
    dt = 0.01
    R = pin.utils.rpyToMatrix(0.0, 0.5 * math.pi, 0.0)  # sensor z along world -x
    # at rest at ticks 0 and 1, then a second difference of 3 m/s^2 from tick 2 on
    path = [np.array([0.0, 0.0, 1.5 * dt * dt * k * (k - 1)]) for k in range(7)]
    inertia = ToolInertia(dt, delay_ticks=2)
    out = np.array([inertia.wrench(payload, pin.SE3(R, p)) for p in path])
    f = R.T @ np.array([0.0, 0.0, 2.0 * 3.0])  # m a in sensor axes
    assert np.allclose(out[:4], 0.0)  # at rest (ticks 0, 1), then the delay's two ticks
    np.testing.assert_allclose(out[4:, :3], np.tile(f, (3, 1)), atol=1e-9)
    np.testing.assert_allclose(out[4, 3:], np.cross([0.0, 0.0, 0.1], f), atol=1e-9)
    filtered = ToolInertia(dt, cutoff_hz=10.0)
    out = np.array([filtered.wrench(payload, pin.SE3(R, p)) for p in path])
    alpha = 1.0 - math.exp(-2.0 * math.pi * 10.0 * dt)
    np.testing.assert_allclose(out[2, :3], alpha * f, atol=1e-9)
    np.testing.assert_allclose(out[3, :3], (alpha + alpha * (1.0 - alpha)) * f, atol=1e-9)
    with pytest.raises(InvalidParameter, match="cutoff_hz"):
        ToolInertia(dt, cutoff_hz=0.0)


def test_auto_is_off_without_the_weight():
    config = load_scenario("fr5-experiment")
    runner = build(config)
    assert runner.calibration is None and runner.stack.payload is None


def test_a_payload_on_a_sensor_zeroed_at_rest_reads_zero_there_and_its_weight_elsewhere():
    tool = Payload(TOOL_MASS, tuple(TRUE_COM), (0.4, -0.2, 1.0), (0.01, 0.02, -0.03))
    R0, R1 = WELL_SPREAD[0], WELL_SPREAD[3]
    # what a sensor zeroed at R0 reads at rest: the weight's change since R0
    reading = np.array(tool.wrench(R1)) - np.array(tool.wrench(R0))
    zeroed = tool.zeroed(R0)
    assert (zeroed.mass, zeroed.com) == (tool.mass, tool.com)
    assert np.allclose(zeroed.wrench(R0), 0.0, atol=1e-12)
    assert np.allclose(zeroed.compensate(reading, R1), 0.0, atol=1e-12)
    assert np.linalg.norm(reading[:3]) > 0.5 * TOOL_MASS * 9.81  # the tilt moved the weight
    assert zeroed.zeroed(R1).force_bias != zeroed.force_bias  # each zero sets its own


def _contact_forces(*sets: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A run from 10 mm above the part, the tool on the sensor and known: the forces the
    supervisor judged the contact by, the controller's, and the true ones, per tick."""
    runner = build(
        load_scenario(
            "fr5-experiment",
            "TD+AAC",
            [
                *BASE_OVERRIDES,  # the fault matrix's run: 10 mm above the part
                "sensor.noise_std=0.0",
                f"robot.tool_mass={TOOL_MASS}",
                "sensor.tool_weight=true",
                'payload.compensation="stored"',
                f"payload.mass={TOOL_MASS}",
                f"payload.com={TRUE_COM.tolist()}",
                *sets,
            ],
        )
    )
    judged = []
    contact = runner.stack.supervisor.contact

    def recorded(force, desired, setpoint):
        judged.append(force)
        return contact(force, desired, setpoint)

    runner.stack.supervisor.contact = recorded
    runner.run()
    assert runner.log.meta["status"] == "completed"
    data = runner.log.view()
    return np.array(judged), data["force_measured"], data["force_tool"]


def test_the_contact_is_judged_without_the_tools_inertia():
    """payload.contact_inertia (default): the supervisor's contact force has the tool's m a
    taken off while the controller's keeps it (payload.inertia off): in the air it reads
    nothing though the reading has the accelerated tool. Off, the two are the same."""
    judged, measured, true = _contact_forces()
    air = slice(0, int(np.flatnonzero(true > 0.0)[0]))
    assert np.max(np.abs(measured[air])) > 0.3  # [N] the tool's m a on the approach
    assert np.max(np.abs(judged[air])) < 1e-6
    judged, measured, _ = _contact_forces("payload.contact_inertia=false")
    np.testing.assert_array_equal(judged, measured)
