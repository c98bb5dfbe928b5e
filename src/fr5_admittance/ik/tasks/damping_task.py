"""Penalise joint velocity itself: ``1/2 ||diag(cost) v||^2`` (Tikhonov regularisation)."""

from __future__ import annotations

import numpy as np

from ...robot import RobotModel
from ..types import Objective, ObjectiveSum
from .task import Task, cost_vector

__all__ = ["DampingTask"]


class DampingTask(Task):
    """Keep joint velocities small: residual ``v`` weighted by ``cost`` [cost s/rad].

    Args:
        cost: a scalar or one value per joint (>= 0).
        name: the task's name; ``"damping"`` by default.
    """

    def __init__(self, cost: float | np.ndarray, name: str | None = None) -> None:
        super().__init__(name=name)
        self._cost = cost
        cost_vector("cost", cost, np.size(cost))  # validate now; sized per robot below
        self._squared = np.zeros(0)

    def _squared_cost(self, nv: int) -> np.ndarray:
        if self._squared.shape != (nv,):
            w = cost_vector("cost", self._cost, nv)
            self._squared = w * w
        return self._squared

    def objective(self, robot: RobotModel, dt: float) -> Objective:
        """Return ``H = diag(cost^2)``, ``c = 0``."""
        return Objective(np.diag(self._squared_cost(robot.nv)), np.zeros(robot.nv))

    def add_to(self, robot: RobotModel, dt: float, total: ObjectiveSum) -> None:
        """Add :meth:`objective` into ``total``: ``cost^2`` on the diagonal, nothing to ``c``."""
        total.materialise()
        total.diagonal += self._squared_cost(robot.nv)

    def __repr__(self) -> str:
        return f"DampingTask(cost={self._cost!r})"
