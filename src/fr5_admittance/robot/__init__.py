"""Robot models on Pinocchio: the FR5 (default) or any URDF / example-robot-data arm."""

from .fr5 import (
    FLANGE_FRAME,
    FR5_HOME,
    FR5_HOME_FLANGE_POSITION,
    fr5_tool_down_configuration,
    fr5_urdf_path,
    load_fr5,
)
from .load import MOUNT_FRAMES, TESTED_ARMS, arm_joints, load_robot
from .model import JointLimits, RobotModel, load_example_robot, load_urdf
from .tool import FT_SENSOR_FRAME, TOOL_TIP_FRAME, PolishingTool, ToolPart, attach_tool

__all__ = [
    "FLANGE_FRAME",
    "FR5_HOME",
    "FR5_HOME_FLANGE_POSITION",
    "FT_SENSOR_FRAME",
    "TOOL_TIP_FRAME",
    "MOUNT_FRAMES",
    "TESTED_ARMS",
    "JointLimits",
    "PolishingTool",
    "RobotModel",
    "ToolPart",
    "arm_joints",
    "attach_tool",
    "fr5_tool_down_configuration",
    "fr5_urdf_path",
    "load_example_robot",
    "load_fr5",
    "load_robot",
    "load_urdf",
]
