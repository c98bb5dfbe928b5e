"""Base class of IK tasks: a task turns the robot's current kinematics into a cost on ``v``.

Every task here is a weighted least-squares residual on the joint velocity ``v`` [rad/s]:

    1/2 || W (J v - r) ||^2 + 1/2 mu ||v||^2  =  1/2 v^T H v + c^T v  (+ const)

with ``J`` the task Jacobian, ``r`` the desired rate of the task coordinates (for a task with
error ``e``: ``r = -gain * e / dt``, so that one period of ``v`` removes the fraction ``gain``
of the error), ``W = diag(cost)`` and ``mu`` a Tikhonov damping. Tasks read kinematics from
the :class:`~fr5_admittance.robot.RobotModel` as last updated; they never run FK themselves.
"""

from __future__ import annotations

import abc

import numpy as np

from ..._checks import in_range
from ...errors import Fr5AdmittanceError, InvalidParameter
from ...robot import RobotModel
from ..types import Objective, ObjectiveSum

__all__ = ["Task", "TargetNotSet"]

#: Default task gain: dead-beat, the whole error is commanded away in one period.
DEFAULT_GAIN = 1.0


class TargetNotSet(Fr5AdmittanceError):
    """A task was asked for its objective before its target was set."""


class Task(abc.ABC):
    """A contribution ``Objective(H, c)`` to the IK cost, from the current kinematics.

    Args:
        gain: fraction of the error removed per control period, in (0, 1].
        name: what the IK calls it (:meth:`DiffIK.task <fr5_admittance.ik.DiffIK.task>`);
            each task class has a default.

    Attributes:
        name: the task's name.
    """

    def __init__(self, gain: float = DEFAULT_GAIN, name: str | None = None) -> None:
        self.gain = in_range("gain", gain, 0.0, 1.0, low_open=True)
        self.name = name or self.default_name()

    def default_name(self) -> str:
        """The name of a task of this class when none is given (the class's, lower case)."""
        return type(self).__name__.removesuffix("Task").lower()

    @abc.abstractmethod
    def objective(self, robot: RobotModel, dt: float) -> Objective:
        """Return this task's ``Objective(H, c)`` at the robot's current kinematics.

        Args:
            robot: the model, already updated at the current configuration.
            dt: control period [s].
        """

    def add_to(self, robot: RobotModel, dt: float, total: ObjectiveSum) -> None:
        """Add this task's objective into ``total`` in place (the per-tick path of the IK).

        The same numbers as :meth:`objective`; tasks override it to skip the intermediate
        arrays.
        """
        term = self.objective(robot, dt)
        total.add(term.H, term.c)


def cost_vector(name: str, cost: object, size: int) -> np.ndarray:
    """Return ``cost`` (a scalar or ``size`` values) as a vector of ``size`` costs >= 0."""
    try:
        array = np.asarray(cost, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(name, cost, "a number or a sequence of numbers") from None
    if array.ndim == 0:
        array = np.full(size, float(array))
    if array.shape != (size,):
        raise InvalidParameter(name, cost, f"a scalar or {size} values", f"got shape {array.shape}")
    if not np.all(np.isfinite(array)) or np.any(array < 0.0):
        raise InvalidParameter(name, cost, "finite values >= 0")
    return array
