"""Keep joint positions inside their limits (shrunk by a margin), with recovery from outside."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..._checks import in_range, non_negative
from ...errors import LimitDefinitionError
from ...robot import RobotModel
from ..types import Bounds
from .limit import JointLimit

__all__ = ["ConfigurationLimit"]

#: Fraction of the remaining distance to a limit that one period may cover (as in pink).
DEFAULT_POSITION_GAIN = 0.5


class ConfigurationLimit(JointLimit):
    """Box ``gain (lower + margin - q) / dt <= v <= gain (upper - margin - q) / dt``.

    When a joint starts outside the shrunk range (inside the margin, or past the limit), the
    bound on its outward side becomes 0: the joint may stay or move back inside, never further
    out, and the box always contains ``v = 0`` (never infeasible). Joints without finite limits
    are skipped.

    Args:
        robot: the model; its ``limits.lower`` / ``limits.upper`` [rad] are used.
        margin: distance kept from each limit [rad], >= 0 and below half each joint's range.
        gain: fraction of the remaining distance allowed per period, in (0, 1].
        joints: names of the limited joints; all when ``None``.
    """

    admits_rest = always_boxed = True

    def __init__(
        self,
        robot: RobotModel,
        margin: float = 0.0,
        gain: float = DEFAULT_POSITION_GAIN,
        joints: Sequence[str] | None = None,
    ) -> None:
        super().__init__(robot, joints)
        lower = robot.limits.lower[self.indices]
        upper = robot.limits.upper[self.indices]
        finite = np.isfinite(lower) & np.isfinite(upper)
        self.indices = self.indices[finite]
        self.margin = non_negative("margin", margin, "rad")
        self.gain = in_range("gain", gain, 0.0, 1.0, low_open=True)
        self.lower = robot.limits.lower[self.indices] + self.margin
        self.upper = robot.limits.upper[self.indices] - self.margin
        n = self.indices.size
        self._dt = self._scale = 0.0
        self._within: Bounds | None = None
        self._folded: tuple[list[float], list[float]] | None = None  # see _write
        self._lower_out, self._upper_out = np.zeros(n), np.zeros(n)
        bad = np.flatnonzero(self.lower >= self.upper)
        if bad.size:
            joint = robot.joint_names[int(self.indices[bad[0]])]
            raise LimitDefinitionError(
                f"ConfigurationLimit: margin {self.margin:g} rad leaves no range for joint "
                f"{joint!r}; it must be below half the joint's range"
            )

    def bounds(self, robot: RobotModel, dt: float) -> Bounds:
        """Return the position-derived box on ``v`` [rad/s]; 0 on the outward side if outside."""
        lower, upper = self._lower_out, self._upper_out
        self._write(robot.q if self._all else robot.q[self.indices], dt, lower, upper)
        return self._box(lower, upper)

    def write_bounds(self, robot, dt, lower, upper, unbounded, within=None) -> bool:
        """Write :meth:`bounds` into the IK's arrays: directly when every joint is limited."""
        if not self._all:  # some joints unlimited: expand and make finite (the base class)
            return super().write_bounds(robot, dt, lower, upper, unbounded, within)
        self._write(robot.q, dt, lower, upper, within)
        return True

    def _write(
        self,
        q: np.ndarray,
        dt: float,
        lower: np.ndarray,
        upper: np.ndarray,
        within: Bounds | None = None,
    ) -> None:
        if dt != self._dt:  # gain / dt times the limits, kept for the period in use
            scale = self.gain / dt
            self._dt, self._scale = dt, scale
            self._scaled_lower = (scale * self.lower).tolist()
            self._scaled_upper = (scale * self.upper).tolist()
        # on Python floats (the same products, differences, max and min as NumPy's, so the
        # same bounds): for a few joints this costs less than the seven NumPy calls it stands
        # for, the velocity box's two included
        if self._folded is None or within is not self._within:  # the box folded in, as floats
            self._within, n = within, len(self._scaled_lower)
            self._folded = (
                ([-math.inf] * n, [math.inf] * n)
                if within is None
                else (within.lower.tolist(), within.upper.tolist())
            )
        scale, lows, highs = self._scale, [], []
        for low, high, value, floor, ceiling in zip(
            self._scaled_lower, self._scaled_upper, q.tolist(), *self._folded, strict=True
        ):
            scaled = scale * value
            below, above = low - scaled, high - scaled
            # a NaN stays through both, as in np.minimum and np.maximum
            lows.append(0.0 if below >= 0.0 else (floor if below < floor else below))
            highs.append(0.0 if above <= 0.0 else (ceiling if above > ceiling else above))
        lower[:] = lows
        upper[:] = highs
