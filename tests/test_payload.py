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
from fr5_admittance.sim.scenario import build
from fr5_admittance.stack.payload import (
    Calibration,
    Payload,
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


def test_auto_is_off_without_the_weight():
    config = load_scenario("fr5-experiment")
    runner = build(config)
    assert runner.calibration is None and runner.stack.payload is None
