"""Keep joint velocities within the model's limits (optionally scaled down)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..._checks import in_range
from ...robot import RobotModel
from ..types import Bounds
from .limit import JointLimit

__all__ = ["VelocityLimit"]


class VelocityLimit(JointLimit):
    """Box ``|v| <= scale * v_max`` with ``v_max`` the model's velocity limits [rad/s].

    Args:
        robot: the model; ``limits.velocity`` [rad/s] is used unless ``velocity`` is given.
        scale: fraction of the velocity limit allowed, in (0, 1].
        joints: names of the limited joints; all when ``None``.
        velocity: per-joint (or scalar) velocity limit [rad/s] replacing the model's.
    """

    admits_rest = always_boxed = constant_box = True

    def __init__(
        self,
        robot: RobotModel,
        scale: float = 1.0,
        joints: Sequence[str] | None = None,
        velocity: float | np.ndarray | None = None,
    ) -> None:
        super().__init__(robot, joints)
        self.scale = in_range("scale", scale, 0.0, 1.0, low_open=True)
        limit = robot.limits.velocity[self.indices] if velocity is None else velocity
        self.velocity = self.scale * self._per_joint("velocity", limit, "rad/s")
        self._bounds = self._box(-self.velocity, self.velocity)

    def bounds(self, robot: RobotModel, dt: float) -> Bounds:
        """Return the constant box ``-scale v_max <= v <= scale v_max`` [rad/s]."""
        return self._bounds
