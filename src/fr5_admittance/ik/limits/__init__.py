"""IK limits: each yields a box on the joint velocity (and optionally ``l <= G v <= h`` rows)."""

from .acceleration_limit import AccelerationLimit
from .cartesian_speed_limit import CartesianSpeedLimit
from .configuration_limit import ConfigurationLimit
from .limit import JointLimit, Limit, joint_indices
from .velocity_limit import VelocityLimit

__all__ = [
    "AccelerationLimit",
    "CartesianSpeedLimit",
    "ConfigurationLimit",
    "JointLimit",
    "Limit",
    "VelocityLimit",
    "joint_indices",
]
