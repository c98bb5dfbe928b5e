"""IK limits: each yields a box on the joint velocity (and optionally ``G v <= h`` rows)."""

from .acceleration_limit import AccelerationLimit
from .configuration_limit import ConfigurationLimit
from .limit import Limit, joint_indices
from .velocity_limit import VelocityLimit

__all__ = ["AccelerationLimit", "ConfigurationLimit", "Limit", "VelocityLimit", "joint_indices"]
