"""RobotModel and the generic loaders, on the FR5 URDF and on example-robot-data's UR5."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import LimitDefinitionError, ModelError
from fr5_admittance.robot import (
    JointLimits,
    RobotModel,
    fr5_urdf_path,
    load_example_robot,
    load_urdf,
)


@pytest.fixture
def robot() -> RobotModel:
    return load_urdf(fr5_urdf_path(), geometry=False)


def test_update_computes_the_queried_kinematics_once(robot: RobotModel) -> None:
    q = robot.random_configuration(np.random.default_rng(1))
    robot.update(q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    fid = robot.frame_id("flange")
    np.testing.assert_allclose(
        robot.frame_pose("flange").homogeneous, data.oMf[fid].homogeneous, atol=1e-12
    )
    J = pin.computeFrameJacobian(robot.model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(
        robot.frame_jacobian("flange", pin.LOCAL_WORLD_ALIGNED), J, atol=1e-12
    )
    # frame_pose returns a copy: moving the robot does not change an earlier answer.
    T_before = robot.frame_pose("flange")
    robot.update(np.zeros(robot.nq))
    assert not np.allclose(T_before.homogeneous, robot.frame_pose("flange").homogeneous)


def test_update_rejects_a_wrong_shape(robot: RobotModel) -> None:
    with pytest.raises(ModelError, match="shape"):
        robot.update(np.zeros(robot.nq + 1))


def test_unknown_frame_raises(robot: RobotModel) -> None:
    with pytest.raises(ModelError, match="no_such_frame"):
        robot.frame_pose("no_such_frame")


def test_home_defaults_to_mid_range(robot: RobotModel) -> None:
    np.testing.assert_allclose(robot.home, 0.5 * (robot.limits.lower + robot.limits.upper))


def test_random_configuration_respects_the_margin(robot: RobotModel) -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        assert np.all(robot.limits.margin(robot.random_configuration(rng, margin=0.3)) >= 0.3)


def test_add_frame_places_it_and_refuses_duplicates(robot: RobotModel) -> None:
    T_flange_marker = pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.01, 0.02, 0.03]))
    robot.add_frame("marker", "flange", T_flange_marker)
    robot.update(robot.random_configuration(np.random.default_rng(3)))
    T_expected = robot.frame_pose("flange") * T_flange_marker
    np.testing.assert_allclose(robot.frame_pose("marker").homogeneous, T_expected.homogeneous)
    with pytest.raises(ModelError, match="marker"):
        robot.add_frame("marker", "flange", pin.SE3.Identity())


def test_add_body_inertia_adds_mass_at_the_frame(robot: RobotModel) -> None:
    mass_before = pin.computeTotalMass(robot.model)
    T_flange_body = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.05]))
    robot.add_frame("body", "flange", T_flange_body)
    robot.add_body_inertia("body", pin.Inertia.FromSphere(2.0, 0.01))
    assert pin.computeTotalMass(robot.model) == pytest.approx(mass_before + 2.0)
    q = robot.random_configuration(np.random.default_rng(4))
    robot.update(q)
    # The subtree COM of the last joint moves towards the body: check through the total COM.
    com = pin.centerOfMass(robot.model, robot.data, q)
    bare = load_urdf(fr5_urdf_path(), geometry=False)
    com_bare = pin.centerOfMass(bare.model, bare.data, q)
    p_body = robot.frame_pose("body").translation
    expected = (mass_before * com_bare + 2.0 * p_body) / (mass_before + 2.0)
    np.testing.assert_allclose(com, expected, atol=1e-12)


def test_joint_limits_validation() -> None:
    ones = np.ones(2)
    with pytest.raises(LimitDefinitionError, match="above"):
        JointLimits(
            lower=np.array([0.0, 1.0]), upper=np.array([1.0, 0.5]), velocity=ones, effort=ones
        )
    with pytest.raises(LimitDefinitionError, match="velocity"):
        JointLimits(lower=-ones, upper=ones, velocity=np.array([1.0, 0.0]), effort=ones)
    with pytest.raises(LimitDefinitionError, match="shape"):
        JointLimits(lower=-ones, upper=ones, velocity=np.ones(3), effort=ones)
    limits = JointLimits(lower=-ones, upper=ones, velocity=ones, effort=ones)
    np.testing.assert_allclose(limits.margin(np.array([0.5, 1.5])), [0.5, -0.5])


def test_load_urdf_missing_file_raises(tmp_path) -> None:
    with pytest.raises(ModelError, match="does not exist"):
        load_urdf(tmp_path / "nothing.urdf")


def test_load_urdf_broken_file_raises(tmp_path) -> None:
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="cannot load"):
        load_urdf(broken)


def test_load_urdf_builds_geometry() -> None:
    robot = load_urdf(fr5_urdf_path())
    assert robot.visual_model.ngeoms > 0 and robot.collision_model.ngeoms > 0


def test_load_example_robot() -> None:
    ur5 = load_example_robot("ur5")
    assert ur5.nq == 6 and "tool0" in ur5.frame_names
    with pytest.raises(ModelError, match="no_such_robot"):
        load_example_robot("no_such_robot")
