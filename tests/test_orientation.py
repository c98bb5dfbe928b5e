"""Orientation compliance: the tool axis follows the estimated normal, bounded, switchable."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import arm_run
from fr5_admittance.analysis.passes import normal_error_deg
from fr5_admittance.runs import load_scenario
from fr5_admittance.sim.scenario import build
from fr5_admittance.stack.tilt import ToolTilt, rotation_vector_matrix

UP = (0.0, 0.0, 1.0)


def _angle(tilt) -> float:
    return math.sqrt(sum(v * v for v in tilt))


def test_the_tilt_is_bounded_in_rate_and_angle_and_returns_out_of_contact():
    tilt = ToolTilt(0.01, max_angle=math.radians(10.0), max_rate=0.5)
    target = (0.0, math.sin(math.radians(30.0)), math.cos(math.radians(30.0)))
    previous = 0.0
    for _ in range(100):
        angle = _angle(tilt.update(UP, target, True))
        assert angle - previous <= 0.5 * 0.01 + 1e-12  # the rate bound
        previous = angle
    assert angle == pytest.approx(math.radians(10.0))  # the angle bound
    for _ in range(100):
        tilt.update(UP, target, False)
    assert _angle(tilt.tilt) == pytest.approx(0.0, abs=1e-12)


def test_the_tilt_turns_the_planned_axis_onto_the_estimated_normal():
    tilt = ToolTilt(0.01, max_angle=1.0, max_rate=100.0)
    normal = (0.1, -0.2, math.sqrt(1 - 0.05))
    tilt.update(UP, normal, True)
    R_planned = np.diag([1.0, -1.0, -1.0])  # tool z down: its outward axis is world +z
    R = tilt.apply(R_planned)
    np.testing.assert_allclose(-R[:, 2], normal, atol=1e-12)
    M = np.array(rotation_vector_matrix(0.3, -0.1, 0.2))
    np.testing.assert_allclose(M @ M.T, np.eye(3), atol=1e-12)


def test_switched_off_the_stack_follows_the_plan_exactly():
    config = load_scenario("fr5-experiment", None, {"path.length": 0.01, "sim.steady_window": 0.3})
    assert not config["orientation.enabled"]
    assert build(config).stack.tilt is None


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("arm_runs")  # shares conftest.arm_run's cached runs
def test_on_the_misregistered_part_the_tool_axis_follows_the_real_normal():
    """Within 1 degree RMS after the first 0.5 s of contact; ~5 degrees without; no limit."""
    _, loop, summary = arm_run("freeform-misregistered", "TD+AAC")
    assert summary["status"] == "completed"
    assert normal_error_deg(loop.log.view(), after=0.5) <= 1.0
    assert summary["min_joint_margin_rad"] > 0.0
    off = build(load_scenario("freeform-misregistered", "TD+AAC", {"orientation.enabled": False}))
    off.run()
    assert normal_error_deg(off.log.view(), after=0.5) > 4.0
