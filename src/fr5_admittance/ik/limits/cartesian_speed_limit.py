"""Keep the tool's linear speed under a limit: general rows ``G v <= h`` from its Jacobian."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..._checks import positive
from ...robot import RobotModel
from ..types import Constraint
from .limit import Limit

__all__ = ["CartesianSpeedLimit"]

#: Rows per limited frame: +-x, +-y, +-z of the world-aligned linear velocity.
ROWS = 6


class CartesianSpeedLimit(Limit):
    """``|J_lin v|_i <= max_speed`` for each world axis i: the frame's linear velocity.

    A box in world axes (the polyhedron inside which the speed norm is at most
    ``sqrt(3) max_speed``); six rows ``[J; -J] v <= max_speed``, so a persistent QP keeps its
    shape. The rows always admit ``v = 0``.

    Args:
        robot: the model.
        frame: the frame whose origin is limited (e.g. ``"tool_tip"``).
        max_speed: speed limit per world axis [m/s].
    """

    def __init__(self, robot: RobotModel, frame: str, max_speed: float) -> None:
        super().__init__(robot)
        self.frame = frame
        self.frame_id = robot.frame_id(frame)
        self.max_speed = positive("max_speed", max_speed, "m/s")
        self._G = np.zeros((ROWS, robot.nv))
        self._h = np.full(ROWS, self.max_speed)

    @property
    def constraint_rows(self) -> int:
        """Six rows: both signs of the three world axes."""
        return ROWS

    def constraint(self, robot: RobotModel, dt: float) -> Constraint:
        """Return ``[J_lin; -J_lin] v <= max_speed`` at the current kinematics."""
        J = robot.frame_jacobian(self.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        self._G[:3] = J
        np.negative(J, out=self._G[3:])
        return Constraint(self._G, self._h)
