"""The FR5 description and loader: DH agreement, Jacobians, limits, tool, home, dispatch."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter, ModelError
from fr5_admittance.robot import (
    FR5_HOME,
    PolishingTool,
    RobotModel,
    fr5_tool_down_configuration,
    fr5_urdf_path,
    load_fr5,
    load_robot,
)
from fr5_admittance.robot.fr5 import FR5_URDF_ENV

HALF_PI = 0.5 * math.pi
# Standard DH table of the FR5 (the maker's published parameters): (a, d, alpha) per joint.
DH_TABLE = [
    (0.0, 0.152, HALF_PI),
    (-0.425, 0.0, 0.0),
    (-0.395, 0.0, 0.0),
    (0.0, 0.102, HALF_PI),
    (0.0, 0.102, -HALF_PI),
    (0.0, 0.100, 0.0),
]
# The same table with the manufacturer URDF's unrounded lengths (a3 = 0.39501, d4 = 0.1021).
DH_TABLE_URDF = [row for row in DH_TABLE]
DH_TABLE_URDF[2] = (-0.39501, 0.0, 0.0)
DH_TABLE_URDF[3] = (0.0, 0.1021, HALF_PI)

POSITION_TOLERANCE = 2e-4  # [m] issue 3: flange FK vs rounded DH table
ANGLE_TOLERANCE = 1e-3  # [rad]
FD_STEP = 1e-6  # finite-difference step [rad]
FD_TOLERANCE = 1e-5
N_RANDOM = 100

LIMITS_TABLE = {  # joint: (lower [rad], upper [rad], velocity [rad/s], effort [N m])
    "j1": (-3.0543, 3.0543, 3.15, 150.0),
    "j2": (-4.6251, 1.4835, 3.15, 150.0),
    "j3": (-2.8274, 2.8274, 3.15, 150.0),
    "j4": (-4.6251, 1.4835, 3.2, 28.0),
    "j5": (-3.0543, 3.0543, 3.2, 28.0),
    "j6": (-3.0543, 3.0543, 3.2, 28.0),
}


def dh_forward(q: np.ndarray, table: list[tuple[float, float, float]]) -> np.ndarray:
    """Standard DH: T_0_6 = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)."""
    T = np.eye(4)
    for theta, (a, d, alpha) in zip(q, table, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        T = T @ np.array(
            [
                [ct, -st * ca, st * sa, a * ct],
                [st, ct * ca, -ct * sa, a * st],
                [0.0, sa, ca, d],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
    return T


@pytest.fixture(scope="module")
def fr5() -> RobotModel:
    return load_fr5()


@pytest.fixture(scope="module")
def bare_fr5() -> RobotModel:
    return load_fr5(tool=False, geometry=False)


def random_configurations(robot: RobotModel, n: int, seed: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [robot.random_configuration(rng) for _ in range(n)]


def pose_errors(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    position = float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3]))
    angle = float(np.linalg.norm(pin.log3(T_a[:3, :3].T @ T_b[:3, :3])))
    return position, angle


def test_flange_is_dh_frame_6_exactly_with_urdf_lengths(bare_fr5: RobotModel) -> None:
    # The URDF chain regroups the DH product: no joint offsets, no constant rotation.
    for q in random_configurations(bare_fr5, N_RANDOM):
        bare_fr5.update(q)
        position, angle = pose_errors(
            bare_fr5.frame_pose("flange").homogeneous, dh_forward(q, DH_TABLE_URDF)
        )
        assert position < 1e-9 and angle < 1e-9


def test_flange_matches_rounded_dh_table(bare_fr5: RobotModel) -> None:
    worst = 0.0
    for q in random_configurations(bare_fr5, N_RANDOM, seed=11):
        bare_fr5.update(q)
        position, angle = pose_errors(
            bare_fr5.frame_pose("flange").homogeneous, dh_forward(q, DH_TABLE)
        )
        assert position < POSITION_TOLERANCE
        assert angle < ANGLE_TOLERANCE
        worst = max(worst, position)
    # 0.1 mm (d4) + 0.01 mm (a3) bound the rounding of the table.
    assert worst < 1.2e-4


def test_hand_checkable_joint_origins(bare_fr5: RobotModel) -> None:
    bare_fr5.update(np.array([0.0, -HALF_PI, HALF_PI, -HALF_PI, -HALF_PI, 0.0]))
    expected = {
        "j2": (0.0, 0.0, 0.152),
        "j3": (0.0, 0.0, 0.577),
        "j4": (-0.39501, 0.0, 0.577),
        "j5": (-0.39501, -0.1021, 0.577),
        "j6": (-0.49701, -0.1021, 0.577),
        "flange": (-0.49701, -0.1021, 0.477),
    }
    for frame, position in expected.items():
        np.testing.assert_allclose(bare_fr5.frame_pose(frame).translation, position, atol=1e-9)
    # Flange z points down here: the tool axis is world -z.
    np.testing.assert_allclose(bare_fr5.frame_pose("flange").rotation[:, 2], [0, 0, -1], atol=1e-9)


def finite_difference_jacobians(
    robot: RobotModel, q: np.ndarray, frame: str
) -> tuple[np.ndarray, np.ndarray]:
    """Central differences: (J_local, J_local_world_aligned), linear rows first."""
    J_local = np.zeros((6, robot.nv))
    J_aligned = np.zeros((6, robot.nv))
    for i in range(robot.nv):
        dq = np.zeros(robot.nv)
        dq[i] = FD_STEP
        robot.update(q + dq)
        T_plus = robot.frame_pose(frame)
        robot.update(q - dq)
        T_minus = robot.frame_pose(frame)
        J_local[:, i] = pin.log6(T_minus.actInv(T_plus)).vector / (2 * FD_STEP)
        J_aligned[:3, i] = (T_plus.translation - T_minus.translation) / (2 * FD_STEP)
        J_aligned[3:, i] = pin.log3(T_plus.rotation @ T_minus.rotation.T) / (2 * FD_STEP)
    robot.update(q)
    return J_local, J_aligned


@pytest.mark.parametrize("frame", ["flange", "tool_tip"])
def test_frame_jacobians_match_finite_differences(fr5: RobotModel, frame: str) -> None:
    for q in random_configurations(fr5, 20, seed=5):
        J_local_fd, J_aligned_fd = finite_difference_jacobians(fr5, q, frame)
        fr5.update(q)
        np.testing.assert_allclose(
            fr5.frame_jacobian(frame, pin.LOCAL), J_local_fd, atol=FD_TOLERANCE
        )
        np.testing.assert_allclose(
            fr5.frame_jacobian(frame, pin.LOCAL_WORLD_ALIGNED), J_aligned_fd, atol=FD_TOLERANCE
        )


def test_limits_equal_the_table(fr5: RobotModel) -> None:
    assert fr5.joint_names == list(LIMITS_TABLE)
    table = np.array(list(LIMITS_TABLE.values()))
    np.testing.assert_array_equal(fr5.limits.lower, table[:, 0])
    np.testing.assert_array_equal(fr5.limits.upper, table[:, 1])
    np.testing.assert_array_equal(fr5.limits.velocity, table[:, 2])
    np.testing.assert_array_equal(fr5.limits.effort, table[:, 3])


@pytest.mark.parametrize("offset", [0.03, 0.18, 0.35])
def test_tool_tip_is_offset_along_flange_z(offset: float) -> None:
    robot = load_fr5(tool_offset=offset, geometry=False)
    for q in random_configurations(robot, 5):
        robot.update(q)
        T_flange_tip = robot.frame_pose("flange").actInv(robot.frame_pose("tool_tip"))
        np.testing.assert_allclose(T_flange_tip.rotation, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(T_flange_tip.translation, [0, 0, offset], atol=1e-12)
        T_flange_sensor = robot.frame_pose("flange").actInv(robot.frame_pose("ft_sensor"))
        np.testing.assert_allclose(T_flange_sensor.homogeneous, np.eye(4), atol=1e-12)


def test_tool_mass_and_centre_of_mass_are_added(bare_fr5: RobotModel) -> None:
    tool_mass = 1.5
    robot = load_fr5(tool_mass=tool_mass, geometry=False)
    arm_mass = pin.computeTotalMass(bare_fr5.model)
    assert pin.computeTotalMass(robot.model) == pytest.approx(arm_mass + tool_mass)
    # Wrist-3 + tool COM lies on the flange axis, beyond the wrist's own COM (z = 0.076 m).
    inertia = robot.model.inertias[robot.model.getJointId("j6")]
    parts = PolishingTool(mass=tool_mass).parts()
    tool_com_z = sum(p.mass * p.z_center for p in parts) / tool_mass
    assert 0.05 < tool_com_z < 0.13  # [m] beyond the flange, inside the 0.18 m tool
    wrist_mass, wrist_com_z, d6 = 0.52542, 0.076122, 0.100  # URDF wrist3_link, flange
    expected_com_z = (wrist_mass * wrist_com_z + tool_mass * (d6 + tool_com_z)) / (
        wrist_mass + tool_mass
    )
    assert inertia.lever[2] == pytest.approx(expected_com_z, abs=1e-6)
    assert pin.computeTotalMass(load_fr5(tool_mass=0.0, geometry=False).model) == pytest.approx(
        arm_mass
    )


def test_tool_parts_stack_to_the_tip_and_sum_to_the_mass() -> None:
    for offset in (0.03, 0.18, 0.45):
        tool = PolishingTool(offset=offset, mass=1.2)
        parts = tool.parts()
        assert parts[0].z_start == 0.0
        assert parts[-1].z_start + parts[-1].length == pytest.approx(offset)
        assert sum(p.mass for p in parts) == pytest.approx(1.2)
        assert tool.inertia().mass == pytest.approx(1.2)
    assert [p.name for p in PolishingTool(offset=0.03).parts()] == ["sensor", "pad"]


def test_tool_is_in_the_visual_and_collision_models(fr5: RobotModel) -> None:
    for geometry_model in (fr5.visual_model, fr5.collision_model):
        names = [g.name for g in geometry_model.geometryObjects]
        assert {"tool_sensor", "tool_spindle", "tool_pad"} <= set(names)
    arm_only = load_fr5(tool=False)
    assert fr5.visual_model.ngeoms == arm_only.visual_model.ngeoms + 3


@pytest.mark.parametrize(
    ("offset", "mass"), [(0.0, 1.0), (-0.1, 1.0), (0.5, 1.0), (math.nan, 1.0), (0.18, -0.1)]
)
def test_bad_tool_parameters_raise(offset: float, mass: float) -> None:
    with pytest.raises(InvalidParameter):
        load_fr5(tool_offset=offset, tool_mass=mass, geometry=False)


def test_home_points_the_tool_down_in_front_of_the_robot(fr5: RobotModel) -> None:
    np.testing.assert_array_equal(fr5.home, FR5_HOME)
    fr5.update(fr5.home)
    T_world_tip = fr5.frame_pose("tool_tip")
    np.testing.assert_allclose(T_world_tip.rotation, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_allclose(T_world_tip.translation, [0.45, 0.0, 0.25], atol=1e-12)
    assert np.all(fr5.limits.margin(fr5.home) > 1.0)  # [rad] well inside every limit
    assert abs(math.sin(fr5.home[4])) == pytest.approx(1.0)  # j5 far from the wrist singularity
    assert abs(fr5.home[2]) > 1.0  # elbow bent, not stretched
    J = fr5.frame_jacobian("tool_tip", pin.LOCAL_WORLD_ALIGNED)
    assert np.linalg.svd(J, compute_uv=False)[-1] > 0.2


def test_tool_down_configuration_reaches_points_across_the_workspace(
    bare_fr5: RobotModel,
) -> None:
    rng = np.random.default_rng(7)
    for _ in range(30):
        p_world_flange = rng.uniform([0.3, -0.3, 0.2], [0.6, 0.3, 0.6])
        q = fr5_tool_down_configuration(p_world_flange)
        bare_fr5.update(q)
        T = bare_fr5.frame_pose("flange")
        np.testing.assert_allclose(T.translation, p_world_flange, atol=1e-9)
        np.testing.assert_allclose(T.rotation[:, 2], [0, 0, -1], atol=1e-9)
    with pytest.raises(ModelError):
        fr5_tool_down_configuration(np.array([1.5, 0.0, 0.3]))


def test_urdf_location_from_environment(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    copy = tmp_path / "copy.urdf"
    shutil.copy(fr5_urdf_path(), copy)
    monkeypatch.setenv(FR5_URDF_ENV, str(copy))
    assert fr5_urdf_path() == copy
    assert load_fr5(tool=False, geometry=False).nq == 6


def test_missing_urdf_raises_model_error(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    monkeypatch.setenv(FR5_URDF_ENV, str(tmp_path / "missing.urdf"))
    with pytest.raises(ModelError, match=FR5_URDF_ENV):
        load_fr5()


def test_load_robot_dispatches(fr5: RobotModel) -> None:
    robot = load_robot("fr5")
    np.testing.assert_array_equal(robot.home, fr5.home)
    assert robot.frame_names == fr5.frame_names

    from_path = load_robot(str(fr5_urdf_path()), tool=False)
    assert from_path.nq == 6 and "flange" in from_path.frame_names

    ur5 = load_robot("ur5", tool_offset=0.1)
    assert ur5.nq == 6
    ur5.update(ur5.random_configuration(np.random.default_rng(0)))
    T_tool0_tip = ur5.frame_pose("tool0").actInv(ur5.frame_pose("tool_tip"))
    np.testing.assert_allclose(T_tool0_tip.translation, [0, 0, 0.1], atol=1e-12)

    with pytest.raises(ModelError):
        load_robot("no_such_robot_anywhere")
