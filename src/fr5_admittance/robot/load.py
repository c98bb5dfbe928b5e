"""Load any arm by name or file, with the polishing tool and only its arm joints.

``load_robot("fr5")`` is our FR5 (:mod:`.fr5`); ``load_robot("ur5")`` any example-robot-data
model; ``load_robot("path/to/arm.urdf")`` any URDF. The polishing tool is mounted on the arm's
flange (:data:`MOUNT_FRAMES` for the arms we test, else the model's last frame). Joints that
do not move that frame, or that belong to a gripper (names with ``finger``, ``gripper`` or
``jaw``), are locked at their neutral value in a reduced model (Pinocchio's
``buildReducedModel``): the IK only ever moves the arm.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from .fr5 import FLANGE_FRAME, load_fr5
from .model import RobotModel, load_example_robot, load_urdf
from .tool import DEFAULT_TOOL_MASS, DEFAULT_TOOL_OFFSET, PolishingTool, attach_tool

__all__ = ["GRIPPER_WORDS", "MOUNT_FRAMES", "TESTED_ARMS", "arm_joints", "load_robot"]

#: The flange a polishing tool replaces the gripper on, for the arms we test.
MOUNT_FRAMES = {
    "fr5": FLANGE_FRAME,
    "ur3": "tool0",
    "ur5": "tool0",
    "ur10": "tool0",
    "panda": "panda_link8",
}
#: The arms the test suite polishes with (``tests/test_robot_generality.py``).
TESTED_ARMS = ("fr5", "ur5", "ur10", "panda")
#: A joint whose name holds one of these belongs to a gripper and is locked.
GRIPPER_WORDS = ("finger", "gripper", "jaw")


def _check_mount(model: pin.Model, mount: str, name: str) -> None:
    if not model.existFrame(mount):
        raise ModelError(
            f"{name} has no frame {mount!r} to mount the tool on (robot.tool_parent); its "
            "frames include " + ", ".join(str(f.name) for f in list(model.frames)[-8:])
        )


def arm_joints(model: pin.Model, mount: str) -> list[int]:
    """Return the ids of the joints that move frame ``mount`` and are not gripper joints."""
    _check_mount(model, mount, "the robot")
    parent = model.frames[model.getFrameId(mount)].parentJoint
    support = set(model.supports[parent])
    return [
        j
        for j in range(1, model.njoints)
        if j in support and not any(w in model.names[j].lower() for w in GRIPPER_WORDS)
    ]


def _arm_only(robot: RobotModel, mount: str, home: np.ndarray | None) -> RobotModel:
    """Return ``robot`` with every joint but the arm's locked at its neutral value."""
    model = robot.model
    keep = arm_joints(model, mount)
    lock = [j for j in range(1, model.njoints) if j not in keep]
    if not lock:
        return (
            robot
            if home is None
            else RobotModel(model, robot.name, robot.visual_model, robot.collision_model, home)
        )
    q_ref = np.clip(pin.neutral(model), model.lowerPositionLimit, model.upperPositionLimit)
    geometries = [g for g in (robot.visual_model, robot.collision_model) if g is not None]
    reduced, reduced_geometries = pin.buildReducedModel(model, geometries, lock, q_ref)
    visual = reduced_geometries[0] if robot.visual_model is not None else None
    collision = reduced_geometries[-1] if robot.collision_model is not None else None
    arm = RobotModel(reduced, robot.name, visual, collision, home)
    arm.locked_joints = {str(model.names[j]): float(q_ref[model.idx_qs[j]]) for j in lock}
    return arm


def load_robot(
    name_or_path: str | Path,
    tool: bool = True,
    tool_offset: float = DEFAULT_TOOL_OFFSET,
    tool_mass: float = DEFAULT_TOOL_MASS,
    tool_parent: str | None = None,
    home: np.ndarray | None = None,
) -> RobotModel:
    """Load ``"fr5"``, a ``.urdf`` file, or an example-robot-data arm (e.g. ``"ur5"``).

    With ``tool`` the polishing tool is mounted on ``tool_parent`` (default: the arm's flange,
    see :data:`MOUNT_FRAMES`, else the model's last frame), so downstream code can always use
    the ``tool_tip`` and ``ft_sensor`` frames. Non-arm joints are locked (module doc); the
    locked ones and their values are in the model's ``locked_joints``.

    Args:
        name_or_path: ``"fr5"``, an example-robot-data name, or a URDF path.
        tool: mount the polishing tool.
        tool_offset: flange -> tool tip [m].
        tool_mass: tool mass [kg].
        tool_parent: frame to mount the tool on.
        home: start configuration [rad], one value per arm joint (default: the FR5's tool-down
            home, or mid-range for other arms).

    Raises:
        ModelError: unknown robot or frame, or a home of the wrong size or outside the limits.
    """
    name = str(name_or_path)
    spec = PolishingTool(tool_offset, tool_mass) if tool else None
    if name.lower() == "fr5":
        robot = load_fr5(tool=False, home=home)
        mount = tool_parent or FLANGE_FRAME
    else:
        if name.lower().endswith(".urdf") and not Path(name).is_file():
            raise ModelError(
                f"robot.name = {name!r}: the URDF file does not exist; expected 'fr5', a .urdf "
                "file or an example-robot-data robot"
            )
        robot = load_urdf(name) if name.lower().endswith(".urdf") else load_example_robot(name)
        mount = tool_parent or MOUNT_FRAMES.get(name.lower(), robot.frame_names[-1])
        robot = _arm_only(robot, mount, home)
    _check_mount(robot.model, mount, robot.name)
    if spec is not None:
        attach_tool(robot, spec, mount)
    return robot
