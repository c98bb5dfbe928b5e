"""Keep the tool's linear speed under a limit: rows ``-s <= J_lin v <= s`` from its Jacobian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..._checks import positive
from ...robot import RobotModel
from ..types import Constraint
from .limit import Limit

__all__ = ["CartesianSpeedLimit"]

#: Rows per limited frame: x, y, z of the world-aligned linear velocity, each two-sided.
ROWS = 3


class CartesianSpeedLimit(Limit):
    """``|J_lin v|_i <= max_speed`` for each world axis i: the frame's linear velocity.

    A box in world axes (the polyhedron inside which the speed norm is at most
    ``sqrt(3) max_speed``); three two-sided rows ``-max_speed <= J_lin v <= max_speed``, so a
    persistent QP keeps its shape. The rows always admit ``v = 0``.

    Args:
        robot: the model.
        frame: the frame whose origin is limited (e.g. ``"tool_tip"``).
        max_speed: speed limit per world axis [m/s].
    """

    admits_rest = True  # no box at all, and its rows admit v = 0

    def __init__(self, robot: RobotModel, frame: str, max_speed: float) -> None:
        super().__init__(robot)
        self.frame = frame
        self.frame_id = robot.frame_id(frame)
        self.max_speed = positive("max_speed", max_speed, "m/s")
        self._h = np.full(ROWS, self.max_speed)
        self._lower = -self._h
        self._bounds_written_to: np.ndarray | None = None

    @property
    def constraint_rows(self) -> int:
        """Three rows: the three world axes, each bounded on both sides."""
        return ROWS

    def _linear_jacobian(self, robot: RobotModel) -> np.ndarray:
        J = pin.getFrameJacobian(robot.model, robot.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        return J[:ROWS]

    def constraint(self, robot: RobotModel, dt: float) -> Constraint:
        """Return ``-max_speed <= J_lin v <= max_speed`` at the current kinematics."""
        return Constraint(self._linear_jacobian(robot).copy(), self._h.copy(), self._lower.copy())

    def write_rows(self, robot, dt, G, lower, upper, unbounded) -> None:
        """Write the rows of :meth:`constraint` into the IK's buffers (constant bounds once)."""
        np.copyto(G, self._linear_jacobian(robot))
        if upper is not self._bounds_written_to:  # the IK hands the same views every period
            np.copyto(lower, self._lower)
            np.copyto(upper, self._h)
            self._bounds_written_to = upper
