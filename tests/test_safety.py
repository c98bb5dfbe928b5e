"""The safety supervisor, the Cartesian speed limit and set-up validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fr5_admittance.config import scenario_path
from fr5_admittance.errors import InvalidParameter
from fr5_admittance.ik import CartesianSpeedLimit
from fr5_admittance.robot import load_robot
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.scenario import build
from fr5_admittance.stack.supervisor import EXIT_CODES, SafetySettings, Supervisor

DT = 0.008
SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]


def wrench(fz: float) -> np.ndarray:
    w = np.zeros(6)
    w[2] = -fz
    return w


def test_good_readings_pass_through_and_bad_ones_are_held_then_abort():
    sup = Supervisor(SafetySettings(sensor_timeout=0.04), DT, 10.0)
    assert sup.reading(0, wrench(9.0), 9.0) == 9.0
    nan = np.full(6, np.nan)
    assert sup.reading(1, nan, math.nan) == 9.0
    assert sup.reading(2, wrench(500.0), 500.0) == 9.0  # beyond the sensor range
    assert not sup.tripped
    for k in range(3, 6):
        sup.reading(k, nan, math.nan)
    assert sup.status == "sensor_fault" and sup.tick == 5  # the 5th bad tick (0.04 s)


def test_a_frozen_reading_is_a_fault_but_zero_out_of_contact_is_not():
    sup = Supervisor(SafetySettings(stale_time=0.02), DT, 10.0)
    for k in range(10):
        assert sup.reading(k, wrench(0.0), 0.0) == 0.0
    assert sup.sensor_faults == 0
    held = [sup.reading(k, wrench(7.0), 7.0) for k in range(10, 14)]
    assert sup.sensor_faults > 0 and held[-1] == 7.0


def test_force_limit_trips_once_and_keeps_the_first_status():
    sup = Supervisor(SafetySettings(), DT, 10.0)
    assert sup.force_limit == 20.0
    sup.force(3, 19.9)
    assert not sup.tripped
    sup.force(4, 20.1)
    sup.workspace(5, np.array([5.0, 0.0, 0.0]))
    assert sup.status == "aborted_force_limit" and sup.tick == 4


def test_correction_is_clamped_and_rate_limited_after_contact_loss():
    settings = SafetySettings(max_correction=0.01, contact_loss_time=2 * DT)
    sup = Supervisor(settings, DT, 10.0)
    assert sup.correction(0.5, 0.0) == 0.01
    assert sup.correction(-0.003, 0.0) == -0.003
    for _ in range(2):
        sup.contact(0.0, 10.0, 10.0)
    assert sup.reapproach
    assert sup.correction(-0.003, 0.0) == pytest.approx(-settings.approach_speed * DT)
    sup.contact(5.0, 10.0, 10.0)
    assert not sup.reapproach


def test_settings_are_checked():
    with pytest.raises(InvalidParameter, match="safety.workspace_x_max"):
        SafetySettings(workspace_min=(1.0, 0.0, 0.0), workspace_max=(0.5, 1.0, 1.0))
    with pytest.raises(InvalidParameter, match="safety.retract_speed"):
        SafetySettings(retract_speed=0.0)


def test_exit_codes_are_zero_only_for_completed_and_never_2():
    assert EXIT_CODES["completed"] == 0
    others = [code for status, code in EXIT_CODES.items() if status != "completed"]
    assert all(code not in (0, 2) for code in others) and len(set(others)) == len(others)


def test_speed_limit_rows_bound_the_tool_velocity():
    robot = load_robot("fr5", tool=True)
    limit = CartesianSpeedLimit(robot, "tool_tip", 0.1)
    rows = limit.constraint(robot, DT)
    # three two-sided rows: -0.1 <= J_lin v <= 0.1
    assert rows.G.shape == (3, robot.nv) == (limit.constraint_rows, robot.nv)
    np.testing.assert_array_equal(rows.h, [0.1] * 3)
    np.testing.assert_array_equal(rows.lower, [-0.1] * 3)
    G, h = rows.one_sided()
    for direction in (1.0, -1.0):
        v = np.linalg.pinv(rows.G) @ np.array([0.3 * direction, 0.0, 0.0])
        assert np.max(G @ v - h) > 0.0  # 0.3 m/s along +x or -x is cut
    assert np.all(G @ np.zeros(robot.nv) <= h)


def _run(extra):
    config = POLISH_SCHEMA.load(scenario_path("fr5-experiment"), [*SHORT, *extra])
    loop = build(config)
    loop.run()
    return loop


def test_supervisor_on_changes_nothing_while_nothing_trips():
    on = _run(["safety.tool_speed=0"]).log.view()
    off = _run(["safety.enabled=false"]).log.view()
    for name in ("force_measured", "correction", "q"):
        np.testing.assert_array_equal(on[name], off[name])
    assert not np.any(on["safety"])


def test_speed_limit_holds_in_the_loop_and_changes_little():
    loop = _run(["safety.tool_speed=0.05"])
    p = loop.log.view()["p_tip"]
    speed = np.abs(np.diff(p, axis=0)) / DT
    assert speed.max() <= 0.05 * 1.01 + 1e-6
    assert loop.log.meta["status"] == "completed"


def test_force_abort_retracts_along_the_normal():
    loop = _run(["safety.force_limit=10.5"])
    data = loop.log.view()
    assert loop.log.meta["status"] == "aborted_force_limit"
    tick = loop.log.meta["status_tick"]
    assert "above the limit 10.5 N" in loop.log.meta["reason"]
    # it trips on the force or on its rise over the arm's reaction time, so the force never
    # runs more than 10 % past the limit
    assert data["force_measured"].max() <= 1.1 * 10.5
    assert data["correction"][-1] - data["correction"][tick] > 0.0  # moved away
    assert data["force_normal"][-1] < data["force_normal"][tick]


def test_an_approach_meets_the_part_slowly_until_the_force_has_landed():
    """Before the first touch the correction may approach only at approach_speed; the TD is
    restarted at the touch (contact() returns True once), the limit holds until half the
    desired force is felt."""
    settings = SafetySettings()
    sup = Supervisor(settings, DT, 10.0, touching_at_start=False)
    assert sup.reapproach
    assert sup.correction(-0.01, 0.0) == pytest.approx(-settings.approach_speed * DT)
    assert sup.contact(0.0, 10.0, 10.0) is False
    assert sup.contact(1.0, 10.0, 10.0) is True  # first felt: restart the setpoint shaper
    assert sup.reapproach  # 1 N < half of 10 N: still landing
    assert sup.contact(2.0, 10.0, 10.0) is False
    sup.contact(5.0, 10.0, 10.0)
    assert not sup.reapproach
    assert sup.correction(-0.01, 0.0) == -0.01


def test_a_reading_on_the_approach_neither_touches_down_nor_lands():
    """On the approach nothing is desired (0 N): a reading over contact_force there (the
    tool's own acceleration in the air, or the part met early) is no touch-down and does not
    lift the approach's speed limit; the pressing phase's first touch still restarts the
    shaper, and the landing ends at half its desired force (before the fix the first such
    reading ended the landing: half of 0 N is reached at once)."""
    settings = SafetySettings()
    sup = Supervisor(settings, DT, 10.0, touching_at_start=False)
    for force in (0.6, 1.0, 3.0):  # approach ticks: desired and setpoint 0
        assert sup.contact(force, 0.0, 0.0) is False
        assert sup.reapproach
    assert sup.correction(-0.01, 0.0) == pytest.approx(-settings.approach_speed * DT)
    assert sup.contact(1.0, 10.0, 10.0) is True  # the pressing phase's first touch
    assert sup.reapproach
    sup.contact(5.0, 10.0, 10.0)
    assert not sup.reapproach


def test_force_limit_looks_ahead_along_the_rise():
    sup = Supervisor(SafetySettings(force_limit=20.0), DT, 10.0, reaction_time=5 * DT)
    sup.force(0, 10.0)
    sup.force(1, 12.0)  # rising 2 N per tick: 22 N within 5 ticks
    assert sup.status == "aborted_force_limit" and sup.tick == 1
    calm = Supervisor(SafetySettings(force_limit=20.0), DT, 10.0, reaction_time=5 * DT)
    calm.force(0, 10.0)
    calm.force(1, 10.5)  # rising 0.5 N per tick: 13 N, below the limit
    assert not calm.tripped


def test_aac_does_not_wind_up_while_the_approach_is_held_to_its_speed():
    """AAC meeting the part from an approach: the soft landing clamps the correction every
    tick, and each clamp is fed back, so the integral does not grow while the arm is held
    (before the fix the held-up integral doubled the force: 47 N for 20 N)."""
    config = POLISH_SCHEMA.load(
        scenario_path("freeform"),
        [
            'controller.kind="AAC"',
            'path.kind="line"',
            "path.length=0.02",
            "path.dwell=0.5",
            "sim.steady_window=0.5",
        ],
    )
    loop = build(config)
    loop.run()
    data = loop.log.view()
    assert loop.log.meta["status"] == "completed"
    assert np.any(data["safety"].astype(int) & 2)  # the approach clamp acted
    assert data["force_measured"].max() < 1.3 * config["setpoint.force"]
