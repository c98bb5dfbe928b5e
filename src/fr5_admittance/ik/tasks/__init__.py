"""IK tasks: each yields an ``Objective(H, c)`` on the joint velocity from current kinematics."""

from .damping_task import DampingTask
from .frame_task import FrameTask
from .posture_task import PostureTask
from .task import TargetNotSet, Task

__all__ = ["DampingTask", "FrameTask", "PostureTask", "TargetNotSet", "Task"]
