"""Limit the change of joint velocity between periods: ``|v - v_prev| <= a_max dt``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..._checks import finite_array
from ...robot import RobotModel
from ..types import Bounds
from .limit import COMFORT_PRIORITY, JointLimit

__all__ = ["AccelerationLimit"]


class AccelerationLimit(JointLimit):
    """Box ``v_prev - a_max dt <= v <= v_prev + a_max dt``, stateful.

    ``v_prev`` is the velocity commanded in the previous period; the solve step records it
    (:meth:`record`), so it updates together with everything else. This limit has comfort
    priority: where its box crosses a position or velocity box, it is clamped into that box
    (safety wins; the joint decelerates as fast as safety requires).

    Args:
        robot: the model (sizes and joint names).
        acceleration: maximum joint acceleration [rad/s^2], a scalar or one per limited joint.
        joints: names of the limited joints; all when ``None``.
        v_prev: velocity before the first period [rad/s]; zeros (at rest) when ``None``.
    """

    priority = COMFORT_PRIORITY

    def __init__(
        self,
        robot: RobotModel,
        acceleration: float | np.ndarray,
        joints: Sequence[str] | None = None,
        v_prev: np.ndarray | None = None,
    ) -> None:
        super().__init__(robot, joints)
        self.acceleration = self._per_joint("acceleration", acceleration, "rad/s^2")
        self.v_prev = np.zeros(robot.nv)
        if v_prev is not None:
            self.v_prev[:] = finite_array("v_prev", v_prev, (robot.nv,))

    def bounds(self, robot: RobotModel, dt: float) -> Bounds:
        """Return the box around the previous velocity [rad/s]."""
        v = self._select(self.v_prev)
        step = self.acceleration * dt
        return self._box(v - step, v + step)

    def record(self, v: np.ndarray) -> None:
        """Remember the velocity [rad/s] commanded this period."""
        self.v_prev[:] = v

    def reset(self, v_prev: np.ndarray | None = None) -> None:
        """Restart from rest, or from ``v_prev`` [rad/s]."""
        self.v_prev[:] = 0.0 if v_prev is None else finite_array("v_prev", v_prev, (self.nv,))
