"""QP differential IK on Pinocchio: tasks (``Objective(H, c)``), limits (boxes, ``l <= G v <= h``).

The decision variable is the joint velocity ``v`` [rad/s] over one control period ``dt``:
:class:`DiffIK` assembles and solves it every period with a persistent backend (the control
loops' path); :func:`build_ik` is the QP it solves, for inspection, and :func:`solve_ik` one
step of it, once.
"""

from .limits import AccelerationLimit, CartesianSpeedLimit, ConfigurationLimit, Limit, VelocityLimit
from .problem import UNBOUNDED_VELOCITY, velocity_bounds
from .settings import DEFAULT_SOLVER, VIOLATION_TOLERANCE
from .solve_ik import solve_ik
from .solver import DiffIK, IKResult, build_ik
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
