"""Base classes of IK limits: a limit bounds the joint velocity ``v`` [rad/s] for this period.

A limit yields a box ``Bounds(lower, upper)`` on ``v`` and, where a box cannot say it (a
Cartesian tool-speed limit, say), general rows ``Constraint(G, h, lower)``:
``lower <= G v <= h``. :class:`Limit` is just that, plus optional in-place writers the IK's
per-tick path uses (:meth:`Limit.write_bounds`, :meth:`Limit.write_rows`; the defaults go
through :meth:`Limit.bounds` and :meth:`Limit.constraint`, so a new limit needs only those).
:class:`JointLimit` adds, once, the joint-subset bookkeeping every joint-space limit needs.

Boxes are intersected in order of :attr:`Limit.priority` (lower first). Safety limits
(position, velocity) have priority 0 and always admit ``v = 0``, so their intersection is
never empty. When a later box would cross the current one (an acceleration limit asking for
more speed than a position limit allows), it is clamped into it: the joint gets the value of
the earlier box nearest to the later one. See :func:`~fr5_admittance.ik.problem.intersect`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...errors import InvalidParameter
from ...robot import RobotModel
from ..types import Bounds, Constraint

__all__ = ["JointLimit", "Limit", "joint_indices"]

#: Priority of safety limits (position, velocity): they win when boxes cross.
SAFETY_PRIORITY = 0
#: Priority of comfort limits (acceleration): clamped into the safety box when they cross it.
COMFORT_PRIORITY = 1


def joint_indices(robot: RobotModel, joints: Sequence[str] | None) -> np.ndarray:
    """Return the velocity indices of ``joints`` (all joints when ``None``), sorted."""
    if joints is None:
        return np.arange(robot.nv)
    indices: list[int] = []
    for name in joints:
        if not robot.model.existJointName(name):
            raise InvalidParameter(
                "joints", name, "a joint of " + robot.name + ": " + ", ".join(robot.joint_names)
            )
        joint = robot.model.joints[robot.model.getJointId(name)]
        indices.extend(range(joint.idx_v, joint.idx_v + joint.nv))
    return np.array(sorted(set(indices)), dtype=int)


class Limit:
    """A bound on the joint velocity ``v`` [rad/s] for one control period.

    A limit says :meth:`bounds` (a box) and/or :meth:`constraint` (general rows); the two
    writers (:meth:`write_bounds`, :meth:`write_rows`) are optional in-place versions of them
    for the IK's per-tick path, and :meth:`record` / :meth:`reset` serve stateful limits.

    Args:
        robot: the model the limit applies to (its size).

    Attributes:
        priority: boxes are intersected in increasing priority; earlier ones win.
        admits_rest: every box of this limit contains ``v = 0`` (safety limits): two such
            boxes always overlap, so the IK intersects them with a plain max/min.
        always_boxed: :meth:`bounds` never returns ``None``.
        constant_box: :meth:`bounds` returns the same box every period, whatever the
            kinematics and ``dt``; the IK intersects such a box (if it admits rest) into the
            first limit's once it knows it (see :meth:`write_bounds`).
    """

    priority: int = SAFETY_PRIORITY
    admits_rest: bool = False
    always_boxed: bool = False
    constant_box: bool = False

    def __init__(self, robot: RobotModel) -> None:
        self.nv = robot.nv

    @property
    def constraint_rows(self) -> int:
        """Number of rows :meth:`constraint` yields when active (fixed, for persistent QPs)."""
        return 0

    def bounds(self, robot: RobotModel, dt: float) -> Bounds | None:
        """Return the box on ``v`` [rad/s] at the current kinematics, or ``None`` if none.

        Args:
            robot: the model, already updated at the current configuration.
            dt: control period [s].
        """
        return None

    def constraint(self, robot: RobotModel, dt: float) -> Constraint:
        """Return general rows ``lower <= G v <= h``; inactive by default."""
        return Constraint()

    def write_bounds(
        self,
        robot: RobotModel,
        dt: float,
        lower: np.ndarray,
        upper: np.ndarray,
        unbounded: float,
        within: Bounds | None = None,
    ) -> bool:
        """Write this limit's box into ``lower`` and ``upper`` (``nv``), made finite, in place.

        The IK starts its intersection of boxes with the first limit's this way. Returns
        False (and writes nothing) when the limit has no box; ``+-inf`` becomes
        ``+-unbounded``. ``within`` (given only to a limit that is :attr:`admits_rest` and
        :attr:`always_boxed`): a constant box that admits rest too, intersected in with a
        max/min (NaN propagating, as NumPy's). A limit may override it to skip the arrays of
        :meth:`bounds`.
        """
        box = self.bounds(robot, dt)
        if box is None:
            return False
        np.maximum(box.lower, -unbounded, out=lower)
        np.minimum(box.upper, unbounded, out=upper)
        if within is not None:
            np.maximum(lower, within.lower, out=lower)
            np.minimum(upper, within.upper, out=upper)
        return True

    def write_rows(
        self,
        robot: RobotModel,
        dt: float,
        G: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        unbounded: float,
    ) -> None:
        """Write this limit's rows ``lower <= G v <= upper`` into the IK's buffers, in place.

        ``G`` is ``constraint_rows x nv``; a missing bound is written as ``-unbounded`` (or an
        inactive constraint as zero rows that never bind). A limit may override it to skip
        the arrays of :meth:`constraint`.
        """
        block = self.constraint(robot, dt)
        if block.inactive:
            G.fill(0.0)
            lower.fill(-unbounded)
            upper.fill(unbounded)
            return
        G[:] = block.G
        upper[:] = block.h
        if block.lower is None:
            lower.fill(-unbounded)
        else:
            lower[:] = block.lower

    def record(self, v: np.ndarray) -> None:
        """Remember the velocity [rad/s] commanded this period (stateful limits override)."""

    def reset(self) -> None:
        """Forget any state kept between periods."""


class JointLimit(Limit):
    """A limit on a subset of the joints: the bookkeeping every joint-space limit needs.

    Args:
        robot: the model the limit applies to (sizes and joint names).
        joints: names of the joints it limits; all joints when ``None``.

    Attributes:
        indices: velocity indices of the limited joints.
    """

    def __init__(self, robot: RobotModel, joints: Sequence[str] | None = None) -> None:
        super().__init__(robot)
        self.indices = joint_indices(robot, joints)

    @property
    def indices(self) -> np.ndarray:
        """Velocity indices of the limited joints (sorted)."""
        return self._indices

    @indices.setter
    def indices(self, indices: np.ndarray) -> None:
        self._indices = np.asarray(indices, dtype=int)
        self._all = self._indices.size == self.nv  # sorted and unique: then it is 0..nv-1
        self._full_lower = np.full(self.nv, -np.inf)
        self._full_upper = np.full(self.nv, np.inf)

    def _select(self, values: np.ndarray) -> np.ndarray:
        """Return the entries of an ``nv`` vector for the limited joints (no copy if all)."""
        return values if self._all else values[self._indices]

    def _box(self, lower: np.ndarray, upper: np.ndarray) -> Bounds:
        """Expand bounds on the limited joints to a full ``nv`` box (others unbounded).

        With a joint subset the result reuses preallocated arrays: read it before the next
        call (the QP assembly does).
        """
        if self._all:
            return Bounds(lower, upper)
        self._full_lower[self._indices] = lower
        self._full_upper[self._indices] = upper
        return Bounds(self._full_lower, self._full_upper)

    def _per_joint(self, name: str, value: object, unit: str) -> np.ndarray:
        """Return ``value`` (scalar or one per limited joint) as positive per-joint values."""
        array = np.asarray(value, dtype=float)
        if array.ndim == 0:
            array = np.full(self.indices.size, float(array))
        if array.shape != (self.indices.size,):
            raise InvalidParameter(name, value, f"a scalar or {self.indices.size} values [{unit}]")
        if not np.all(np.isfinite(array)) or np.any(array <= 0.0):
            raise InvalidParameter(name, value, f"finite values > 0 [{unit}]")
        return array
