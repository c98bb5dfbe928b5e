"""IK limits: boxes, joint subsets, recovery from outside, acceleration, box intersection."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter, LimitDefinitionError
from fr5_admittance.ik import (
    AccelerationLimit,
    Bounds,
    ConfigurationLimit,
    Constraint,
    DiffIK,
    FrameTask,
    Limit,
    PostureTask,
    VelocityLimit,
    build_ik,
    solve_ik,
    velocity_bounds,
)
from fr5_admittance.ik.problem import UNBOUNDED_VELOCITY, intersect
from fr5_admittance.robot import load_robot

DT = 0.008  # [s]
EXACT = 1e-8  # exact active-set solver tolerance [rad/s]


@pytest.fixture()
def robot():
    return load_robot("fr5")


def test_configuration_limit_box(robot):
    limit = ConfigurationLimit(robot, margin=0.1, gain=0.5)
    lower, upper = limit.bounds(robot, DT)
    q = robot.q
    np.testing.assert_allclose(upper, 0.5 * (robot.limits.upper - 0.1 - q) / DT)
    np.testing.assert_allclose(lower, 0.5 * (robot.limits.lower + 0.1 - q) / DT)


def test_configuration_limit_outside_allows_only_inward_motion(robot):
    q = robot.home.copy()
    q[2] = robot.limits.upper[2] + 0.05  # past the upper limit
    q[4] = robot.limits.lower[4] + 0.01  # inside the 0.02 rad margin of the lower limit
    robot.update(q)
    lower, upper = ConfigurationLimit(robot, margin=0.02).bounds(robot, DT)
    assert upper[2] == 0.0 and lower[2] < 0.0
    assert lower[4] == 0.0 and upper[4] > 0.0
    assert np.all(lower <= 0.0) and np.all(upper >= 0.0)


def test_margin_must_leave_a_range(robot):
    with pytest.raises(LimitDefinitionError):
        ConfigurationLimit(robot, margin=4.0)
    with pytest.raises(InvalidParameter):
        ConfigurationLimit(robot, margin=-0.1)
    with pytest.raises(InvalidParameter):
        ConfigurationLimit(robot, gain=1.5)


def test_joint_subset(robot):
    names = robot.joint_names
    limit = VelocityLimit(robot, scale=0.5, joints=[names[1], names[3]])
    lower, upper = limit.bounds(robot, DT)
    np.testing.assert_array_equal(limit.indices, [1, 3])
    np.testing.assert_allclose(upper[[1, 3]], 0.5 * robot.limits.velocity[[1, 3]])
    assert np.all(np.isinf(upper[[0, 2, 4, 5]]))
    with pytest.raises(InvalidParameter):
        VelocityLimit(robot, joints=["no_such_joint"])


@pytest.mark.parametrize("joints", [None, ["j2", "j5"]])
def test_written_box_is_the_box_made_finite(robot, joints):
    """write_bounds (the IK's first box, in place) gives bounds() with +-inf as +-unbounded."""
    rng = np.random.default_rng(2)
    names = None if joints is None else [robot.joint_names[int(j[1]) - 1] for j in joints]
    for limit in (ConfigurationLimit(robot, 0.01, joints=names), VelocityLimit(robot, 0.5, names)):
        for _ in range(5):
            robot.update(robot.random_configuration(rng))
            box = limit.bounds(robot, DT)
            lower, upper = np.full(robot.nv, np.nan), np.full(robot.nv, np.nan)
            assert limit.write_bounds(robot, DT, lower, upper, 1e6)
            np.testing.assert_array_equal(lower, np.maximum(box.lower, -1e6))
            np.testing.assert_array_equal(upper, np.minimum(box.upper, 1e6))
    assert not Limit(robot).write_bounds(robot, DT, lower, upper, 1e6)  # no box: nothing


@pytest.mark.parametrize("joints", [None, ["j1", "j3", "j6"]])
def test_a_constant_box_folded_into_the_first_is_the_plain_intersection(robot, joints):
    """The velocity box the IK folds into the position box's writer: the same numbers.

    Checked against the boxes intersected one after the other, from inside the limits,
    outside them (the outward side 0) and at a NaN configuration (NaN kept, as NumPy's).
    """
    rng = np.random.default_rng(5)
    names = None if joints is None else [robot.joint_names[int(j[1]) - 1] for j in joints]
    position = ConfigurationLimit(robot, 0.01, joints=names)
    velocity = VelocityLimit(robot, 0.3, names)
    ik = DiffIK(robot, [PostureTask(1.0, robot.home)], [position, velocity], DT, solver="daqp")
    assert ik._within is velocity.bounds(robot, DT)  # folded: one box written, not two
    outside = robot.limits.upper + 0.05
    for q in [*(robot.random_configuration(rng) for _ in range(5)), outside]:
        robot.update(q)
        problem = ik.problem(assemble=True)
        first, second = position.bounds(robot, DT), velocity.bounds(robot, DT)
        lower = np.maximum(np.maximum(first.lower, -UNBOUNDED_VELOCITY), second.lower)
        upper = np.minimum(np.minimum(first.upper, UNBOUNDED_VELOCITY), second.upper)
        np.testing.assert_array_equal(problem.lb, lower)
        np.testing.assert_array_equal(problem.ub, upper)
    lower, upper = np.zeros(robot.nv), np.zeros(robot.nv)
    q = robot.q.copy()
    q[0] = np.nan
    robot.q[:] = q
    position.write_bounds(robot, DT, lower, upper, 1e6, velocity.bounds(robot, DT))
    assert np.isnan(lower[0]) == np.isnan(upper[0]) == (joints is None or "j1" in joints)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_far_limit_is_inactive_near_limit_is_exact(robot, solver):
    target = robot.home.copy()
    target[0] += 0.02
    task = PostureTask(1.0, target, gain=0.5)
    free = solve_ik(robot, [task], [], DT, solver=solver)
    far = solve_ik(robot, [task], [ConfigurationLimit(robot), VelocityLimit(robot)], DT, solver)
    np.testing.assert_allclose(far, free, atol=EXACT if solver == "daqp" else 1e-5)
    # Now put joint 0 just below its upper limit and ask it to move past it.
    q = robot.home.copy()
    q[0] = robot.limits.upper[0] - 1e-3
    robot.update(q)
    task.set_target(q + 0.5)
    limit = ConfigurationLimit(robot, gain=0.5)
    v = solve_ik(robot, [task], [limit, VelocityLimit(robot)], DT, solver=solver)
    bound = limit.bounds(robot, DT).upper[0]
    assert v[0] <= bound  # clipped: never beyond
    assert v[0] == pytest.approx(bound, abs=EXACT if solver == "daqp" else 1e-5)


def test_velocity_limit_binds_exactly(robot):
    task = PostureTask(1.0, robot.home + 1.0)
    v = solve_ik(robot, [task], [VelocityLimit(robot, scale=0.2)], DT, solver="osqp")
    assert np.all(v <= 0.2 * robot.limits.velocity)  # never beyond (clipped)
    np.testing.assert_allclose(v, 0.2 * robot.limits.velocity, atol=1e-6)  # OSQP, eps 1e-7


def test_acceleration_limit_is_stateful(robot):
    limit = AccelerationLimit(robot, acceleration=10.0)
    task = PostureTask(1.0, robot.home + 1.0)
    ik = DiffIK(robot, [task], [limit, VelocityLimit(robot)], DT, solver="daqp")
    v1 = ik.step().v
    np.testing.assert_allclose(v1, 10.0 * DT, atol=EXACT)
    v2 = ik.step().v
    np.testing.assert_allclose(v2, 2 * 10.0 * DT, atol=EXACT)
    np.testing.assert_array_equal(limit.v_prev, v2)
    ik.reset()
    np.testing.assert_array_equal(limit.v_prev, 0.0)


def test_crossing_boxes_resolve_toward_safety_in_any_order(robot):
    q = robot.home.copy()
    q[1] = robot.limits.upper[1] + 0.01  # outside: joint 1 may only move down
    robot.update(q)
    v_prev = np.zeros(robot.nv)
    v_prev[1] = 2.0  # but it was moving up fast
    accel = AccelerationLimit(robot, acceleration=5.0, v_prev=v_prev)
    config = ConfigurationLimit(robot)
    for limits in ([accel, config], [config, accel]):
        lower, upper = velocity_bounds(robot, limits, DT)
        assert lower[1] == upper[1] == 0.0  # the nearest point of the position box
        assert np.all(lower <= upper)


def test_intersect_rule():
    lower, upper = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    intersect(lower, upper, Bounds(np.array([-0.5, 2.0, -3.0]), np.array([0.5, 3.0, -2.0])))
    np.testing.assert_array_equal(lower, [-0.5, 1.0, -1.0])
    np.testing.assert_array_equal(upper, [0.5, 1.0, -1.0])


class SumSpeedLimit(Limit):
    """Test limit: the sum of joint velocities at most ``bound`` [rad/s] (one row)."""

    def __init__(self, robot, bound):
        super().__init__(robot)
        self.bound = bound

    @property
    def constraint_rows(self):
        return 1

    def constraint(self, robot, dt):
        return Constraint(np.ones((1, robot.nv)), np.array([self.bound]))


@pytest.mark.parametrize("solver", ["daqp", "osqp", "proxqp", "quadprog"])
def test_general_rows_are_enforced(robot, solver):
    task = FrameTask("tool_tip")
    task.set_target(robot.frame_pose("tool_tip") * pin.exp6(np.full(6, 0.05)))
    limits = [SumSpeedLimit(robot, 0.1), VelocityLimit(robot)]
    problem = build_ik(robot, [task], limits, DT)
    assert problem.G.shape == (1, robot.nv)
    v = solve_ik(robot, [task], limits, DT, solver=solver)
    ik = DiffIK(robot, [task], limits, DT, solver=solver)
    w = ik.step().v
    for x in (v, w):
        assert x.sum() <= 0.1 + 1e-6
    np.testing.assert_allclose(v, w, atol=1e-5)
