"""Pull the joints toward a reference configuration (a regulariser for redundant motion)."""

from __future__ import annotations

import numpy as np

from ..._checks import finite_array
from ...robot import RobotModel
from ..types import Objective, ObjectiveSum
from .task import DEFAULT_GAIN, TargetNotSet, Task, cost_vector

__all__ = ["PostureTask"]


class PostureTask(Task):
    """Drive the configuration toward ``q_target``: error ``e = q - q_target`` [rad], ``J = I``.

    Args:
        cost: cost per radian of joint error [cost/rad]; a scalar or one value per joint.
        q_target: reference configuration [rad]; set it later with :meth:`set_target`.
        gain: fraction of the error removed per control period, in (0, 1].
        name: the task's name; ``"posture"`` by default.
    """

    def __init__(
        self,
        cost: float | np.ndarray,
        q_target: np.ndarray | None = None,
        gain: float = DEFAULT_GAIN,
        name: str | None = None,
    ) -> None:
        super().__init__(gain, name)
        self._cost = cost
        self.q_target: np.ndarray | None = None
        self._squared_weight = np.zeros(0)
        self._dt = 0.0
        if q_target is not None:
            self.set_target(q_target)

    def set_target(self, q_target: np.ndarray) -> None:
        """Set the reference configuration [rad]."""
        q_target = finite_array("q_target", q_target)
        weight = cost_vector("cost", self._cost, q_target.shape[0])
        self._squared_weight = weight * weight
        self._H = np.diag(self._squared_weight)  # constant: built once per target, not per tick
        self._dt = 0.0  # the period _rate_weight was made for (add_to)
        self.q_target = q_target.copy()

    def error(self, robot: RobotModel) -> np.ndarray:
        """Return ``q - q_target`` [rad]."""
        if self.q_target is None:
            raise TargetNotSet("PostureTask: call set_target() first")
        return robot.q - self.q_target

    def objective(self, robot: RobotModel, dt: float) -> Objective:
        """Return the least-squares objective of ``v = -gain (q - q_target) / dt``."""
        e = self.error(robot)
        return Objective(self._H, self._squared_weight * (self.gain / dt) * e)

    def add_to(self, robot: RobotModel, dt: float, total: ObjectiveSum) -> None:
        """Add :meth:`objective` into ``total``: ``H`` is diagonal, so only its diagonal."""
        e = self.error(robot)
        if dt != self._dt:  # squared weight times gain / dt, kept for the period in use
            self._dt, self._rate_weight = dt, self._squared_weight * (self.gain / dt)
        e *= self._rate_weight
        total.materialise()
        total.diagonal += self._squared_weight
        total.c += e

    def __repr__(self) -> str:
        return f"PostureTask(cost={self._cost!r}, gain={self.gain})"
