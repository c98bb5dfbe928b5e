"""The pieces of the IK quadratic program, which :class:`~.solver.DiffIK` assembles.

    minimise    1/2 v^T H v + c^T v          (sum of the tasks' objectives)
    subject to  lower <= v <= upper          (intersection of the limits' boxes)
                lower_G <= G v <= h          (stacked general rows, if any)

over the joint velocity ``v`` [rad/s] held for one control period ``dt`` [s]: how boxes are
intersected, two-sided rows made one-sided for qpsolvers, and violations measured.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from ..robot import RobotModel
from .limits import Limit
from .types import Bounds

__all__ = [
    "UNBOUNDED_VELOCITY",
    "intersect",
    "one_sided_rows",
    "ordered",
    "velocity_bounds",
    "violation",
]

#: Stand-in for "no bound" handed to QP backends, some of which reject infinities [rad/s].
#: No joint reaches it; it only keeps every backend's arithmetic finite.
UNBOUNDED_VELOCITY = 1e6


def intersect(lower: np.ndarray, upper: np.ndarray, box: Bounds) -> None:
    """Intersect the box ``[lower, upper]`` with ``box`` in place; ``[lower, upper]`` wins.

    Where ``box`` does not cross the current box the result is the usual intersection; where
    it lies wholly above (below) it, both bounds collapse to the current upper (lower) bound,
    the point of the current box nearest to ``box``. So the result is never empty if the
    current box is not, and intersecting in priority order is deterministic.
    """
    # In place, no temporary: new upper = clamp(box.upper) = max(min(box.upper, upper), lower)
    # (lower <= upper holds), and clamping box.lower into [lower, old upper] equals clamping
    # it into [lower, new upper]. min/max, not np.clip: np.clip costs 4x more here.
    np.minimum(box.upper, upper, out=upper)
    np.maximum(upper, lower, out=upper)
    np.maximum(box.lower, lower, out=lower)
    np.minimum(lower, upper, out=lower)


def ordered(limits: Iterable[Limit]) -> list[Limit]:
    """Return ``limits`` sorted by priority (stable: equal priorities keep their order)."""
    return sorted(limits, key=lambda limit: limit.priority)


def velocity_bounds(robot: RobotModel, limits: Iterable[Limit], dt: float) -> Bounds:
    """Return the intersection of the limits' boxes, finite (see :data:`UNBOUNDED_VELOCITY`)."""
    lower = np.full(robot.nv, -UNBOUNDED_VELOCITY)
    upper = np.full(robot.nv, UNBOUNDED_VELOCITY)
    for limit in ordered(limits):
        box = limit.bounds(robot, dt)
        if box is not None:
            intersect(lower, upper, box)
    return Bounds(lower, upper)


def one_sided_rows(
    G: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Return rows ``lower <= G v <= upper`` as ``G' v <= h'`` (``None, None`` if none bind).

    A bound at or beyond :data:`UNBOUNDED_VELOCITY` is no bound and gives no row.
    """
    up = upper < UNBOUNDED_VELOCITY
    down = lower > -UNBOUNDED_VELOCITY
    if not (up.any() or down.any()):
        return None, None
    return np.vstack((G[up], -G[down])), np.concatenate((upper[up], -lower[down]))


def violation(
    v: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    G: np.ndarray | None = None,
    h: np.ndarray | None = None,
) -> float:
    """Return the largest constraint violation of ``v`` (0 if feasible; inf if not finite)."""
    if not math.isfinite(float(v @ v)):  # one cheap test for NaN or inf anywhere
        return math.inf
    worst = max(float((lower - v).max()), float((v - upper).max()), 0.0)
    if G is not None and h is not None and G.shape[0]:
        worst = max(worst, float((G @ v - h).max()))
    return worst
