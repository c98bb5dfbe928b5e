"""IK tasks: objectives, Jacobians (finite differences), satisfied tasks, free tool spin."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.ik import (
    DampingTask,
    FrameTask,
    PostureTask,
    TargetNotSet,
    solve_ik,
)
from fr5_admittance.robot import load_robot

DT = 0.008  # FR5 ServoJ period [s]
FD_STEP = 1e-6
FD_TOL = 1e-5


@pytest.fixture(scope="module", params=["fr5", "ur5"])
def robot(request):
    return load_robot(request.param)


def test_star_import_exports_exist():
    import fr5_admittance.ik as ik

    for name in ik.__all__:
        assert hasattr(ik, name), name


def test_frame_task_jacobian_matches_finite_differences(robot):
    rng = np.random.default_rng(0)
    task = FrameTask("tool_tip", 1.0, 1.0)
    for _ in range(5):
        robot.update(robot.random_configuration(rng, margin=0.3))
        task.set_target(robot.frame_pose("tool_tip") * pin.exp6(rng.normal(0, 0.3, 6)))
        q0 = robot.q.copy()
        J = task.jacobian(robot)
        e0 = task.error(robot)
        J_fd = np.zeros_like(J)
        for i in range(robot.nv):
            dq = np.zeros(robot.nv)
            dq[i] = FD_STEP
            robot.update(pin.integrate(robot.model, q0, dq))
            J_fd[:, i] = (task.error(robot) - e0) / FD_STEP
        robot.update(q0)
        np.testing.assert_allclose(J, J_fd, atol=FD_TOL)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_satisfied_tasks_yield_zero_velocity(robot, solver):
    robot.update(robot.random_configuration(np.random.default_rng(1), margin=0.3))
    frame = FrameTask("tool_tip", 1.0, 1.0)
    frame.set_target_from_robot(robot)
    posture = PostureTask(1e-2, robot.q)
    v = solve_ik(robot, [frame, posture, DampingTask(1e-3)], [], DT, solver=solver)
    np.testing.assert_allclose(v, 0.0, atol=1e-8)


def test_orientation_cost_leaves_spin_about_target_z_free(robot):
    robot.update(robot.random_configuration(np.random.default_rng(2), margin=0.3))
    spun = robot.frame_pose("tool_tip") * pin.SE3(pin.rpy.rpyToMatrix(0, 0, 0.4), np.zeros(3))
    free = FrameTask("tool_tip", 1.0, [1.0, 1.0, 0.0])
    free.set_target(spun)
    np.testing.assert_allclose(solve_ik(robot, [free], [], DT, solver="daqp"), 0.0, atol=1e-8)
    held = FrameTask("tool_tip", 1.0, 1.0)
    held.set_target(spun)
    assert np.linalg.norm(solve_ik(robot, [held], [], DT, solver="daqp")) > 1e-2


def test_frame_task_objective_is_least_squares_of_the_rate():
    robot = load_robot("fr5")
    task = FrameTask("tool_tip", [1.0, 2.0, 3.0], [0.5, 0.25, 1.0], gain=0.3, lm_damping=0.0)
    task.damping = 0.0
    task.set_target(robot.frame_pose("tool_tip") * pin.exp6(np.full(6, 0.05)))
    H, c = task.objective(robot, DT)
    W = np.diag(task.weight)
    J = task.jacobian(robot)
    r = -0.3 * task.error(robot) / DT
    np.testing.assert_allclose(H, J.T @ W @ W @ J, atol=1e-12)
    np.testing.assert_allclose(c, -J.T @ W @ W @ r, atol=1e-9)


def test_lm_damping_grows_with_the_squared_error():
    robot = load_robot("fr5")
    task = FrameTask("tool_tip", 1.0, 1.0, lm_damping=2.0, damping=1e-6)
    pose = robot.frame_pose("tool_tip")
    task.set_target(pose)
    H_on_target = task.objective(robot, DT).H
    J = task.jacobian(robot)
    np.testing.assert_allclose(H_on_target - J.T @ J, 1e-6 * np.eye(robot.nv), atol=1e-12)
    offset = np.array([0.1, 0, 0, 0, 0, 0])
    task.set_target(pose * pin.exp6(offset))
    H_off = task.objective(robot, DT).H
    e = task.error(robot)
    J = task.jacobian(robot)
    np.testing.assert_allclose(H_off - J.T @ J, (1e-6 + 2.0 * e @ e) * np.eye(robot.nv), atol=1e-12)


def test_target_velocity_feed_forward_removes_tracking_lag():
    robot = load_robot("fr5")
    twist = np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.1])  # [m/s, rad/s] in the target frame
    errors = {}
    for feed_forward in (False, True):
        robot.update(robot.home)
        task = FrameTask("tool_tip", 1.0, 1.0, gain=0.5)
        target = robot.frame_pose("tool_tip")
        for _ in range(200):
            task.set_target(target, twist if feed_forward else None)
            v = solve_ik(robot, [task], [], DT, solver="daqp")
            robot.update(robot.q + v * DT)
            target = target * pin.exp6(twist * DT)
        task.set_target(target)
        errors[feed_forward] = np.linalg.norm(task.error(robot))
    assert errors[False] > 1e-4
    assert errors[True] < 1e-2 * errors[False]


def test_posture_task_commands_the_gain_times_the_error():
    robot = load_robot("fr5")
    target = robot.home + 0.01
    task = PostureTask(1.0, target, gain=0.5)
    v = solve_ik(robot, [task], [], DT, solver="daqp")
    np.testing.assert_allclose(v, 0.5 * (target - robot.home) / DT, atol=1e-8)


def test_damping_task_objective():
    robot = load_robot("fr5")
    H, c = DampingTask(0.1).objective(robot, DT)
    np.testing.assert_allclose(H, 0.01 * np.eye(robot.nv))
    np.testing.assert_array_equal(c, 0.0)


def test_task_validation():
    with pytest.raises(InvalidParameter):
        FrameTask("tool_tip", -1.0, 1.0)
    with pytest.raises(InvalidParameter):
        FrameTask("tool_tip", 1.0, [1.0, 1.0])
    with pytest.raises(InvalidParameter):
        FrameTask("tool_tip", gain=0.0)
    with pytest.raises(InvalidParameter):
        PostureTask(np.nan, np.zeros(6))
    with pytest.raises(TargetNotSet):
        FrameTask("tool_tip").objective(load_robot("fr5"), DT)
    with pytest.raises(TargetNotSet):
        PostureTask(1.0).objective(load_robot("fr5"), DT)
