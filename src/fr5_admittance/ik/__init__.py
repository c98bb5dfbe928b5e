"""QP differential IK on Pinocchio: tasks (``Objective(H, c)``), limits (boxes, ``l <= G v <= h``).

The decision variable is the joint velocity ``v`` [rad/s] over one control period ``dt``:
:func:`build_ik` assembles the QP (inspectable), :func:`solve_ik` solves it through qpsolvers
by backend name, and :class:`DiffIK` is the persistent fast path for control loops.
"""

from .limits import AccelerationLimit, CartesianSpeedLimit, ConfigurationLimit, Limit, VelocityLimit
from .problem import UNBOUNDED_VELOCITY, build_ik, velocity_bounds
from .settings import DEFAULT_SOLVER, VIOLATION_TOLERANCE
from .solve_ik import solve_ik
from .solver import DiffIK, IKResult
from .tasks import DampingTask, FrameTask, PostureTask, TargetNotSet, Task
from .types import Bounds, Constraint, Objective

__all__ = [
    "DEFAULT_SOLVER",
    "UNBOUNDED_VELOCITY",
    "VIOLATION_TOLERANCE",
    "AccelerationLimit",
    "Bounds",
    "CartesianSpeedLimit",
    "ConfigurationLimit",
    "Constraint",
    "DampingTask",
    "DiffIK",
    "FrameTask",
    "IKResult",
    "Limit",
    "Objective",
    "PostureTask",
    "TargetNotSet",
    "Task",
    "VelocityLimit",
    "build_ik",
    "solve_ik",
    "velocity_bounds",
]
