"""Robot models on Pinocchio: the FR5 (default) or any URDF / example-robot-data arm."""

from .fr5 import load_fr5
from .model import JointLimits, RobotModel, load_example_robot, load_urdf

__all__ = ["JointLimits", "RobotModel", "load_example_robot", "load_fr5", "load_urdf"]
