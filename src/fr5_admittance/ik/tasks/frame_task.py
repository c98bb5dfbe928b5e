"""Track the pose of one robot frame (e.g. the tool tip) toward a target pose.

Error convention: with ``T_target_frame = T_world_target^-1 T_world_frame``, the error is the
twist ``e = log6(T_target_frame)`` (linear part first), expressed in the TARGET frame. It is
zero on target, and its Jacobian is ``J = Jlog6(T_target_frame) J_frame`` with ``J_frame`` the
frame Jacobian in the frame itself (``pin.LOCAL``). Because ``e`` lives in the target frame,
per-axis costs act along the target's axes: ``orientation_cost=[1, 1, 0]`` leaves the tool's
spin about the target z axis free (what a polishing pad needs).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..._checks import finite_array, non_negative
from ...robot import RobotModel
from ..types import Objective, ObjectiveSum
from .task import DEFAULT_GAIN, TargetNotSet, Task, cost_vector

__all__ = ["FrameTask"]

#: Levenberg-Marquardt damping scale [unitless]: mu = lm_damping * ||W e||^2 grows with the
#: squared weighted error, bounding velocities toward far or unreachable targets.
DEFAULT_LM_DAMPING = 1.0
#: Constant Tikhonov damping on v, always present, so the Hessian stays invertible at exact
#: singularities even on target.
DEFAULT_DAMPING = 1e-6


class FrameTask(Task):
    """Drive frame ``frame`` to a target pose ``T_world_target``.

    Args:
        frame: frame name in the robot model (e.g. ``"tool_tip"``).
        position_cost: cost per metre of error [cost/m]; a scalar or 3 values along the target
            frame's x, y, z.
        orientation_cost: cost per radian of error [cost/rad]; a scalar or 3 values about the
            target frame's x, y, z.
        gain: fraction of the error removed per control period, in (0, 1].
        lm_damping: Levenberg-Marquardt scale (>= 0): damping ``lm_damping * ||W e||^2``.
        damping: constant damping on ``v`` (>= 0) added to the LM term.
        name: the task's name; ``"frame:" + frame`` by default.
    """

    def __init__(
        self,
        frame: str,
        position_cost: float | np.ndarray = 1.0,
        orientation_cost: float | np.ndarray = 1.0,
        gain: float = DEFAULT_GAIN,
        lm_damping: float = DEFAULT_LM_DAMPING,
        damping: float = DEFAULT_DAMPING,
        name: str | None = None,
    ) -> None:
        self.frame = str(frame)
        super().__init__(gain, name)
        self.weight = np.concatenate(
            [
                cost_vector("position_cost", position_cost, 3),
                cost_vector("orientation_cost", orientation_cost, 3),
            ]
        )
        # diag(weight) @ A as an elementwise product with a same-shape array: for a 6 x 6 A
        # that costs a quarter of the broadcast ``weight[:, None] * A``
        self._weight_rows = np.repeat(self.weight[:, None], 6, axis=1)
        self.lm_damping = non_negative("lm_damping", lm_damping)
        self.damping = non_negative("damping", damping)
        self.T_world_target: pin.SE3 | None = None
        self.twist_target: np.ndarray | None = None
        self._data = None  # the model data the frame was last looked up in (add_to)
        self._dt = 0.0  # the period _rate_weight was made for (add_to)
        self._Wr = np.zeros(6)

    def default_name(self) -> str:
        """``"frame:" + frame``, e.g. ``"frame:tool_tip"``."""
        return f"frame:{self.frame}"

    def set_target(self, T_world_target: pin.SE3, twist_target: np.ndarray | None = None) -> None:
        """Set the target pose and, optionally, its velocity for feed-forward.

        Args:
            T_world_target: target pose of the frame in the world.
            twist_target: target's own body twist, in the target frame, linear first
                [m/s, rad/s]; ``None`` for a target at rest.
        """
        self.T_world_target = pin.SE3(T_world_target)
        self.twist_target = (
            None if twist_target is None else finite_array("twist_target", twist_target, (6,))
        )

    def move_target(self, R_world_target: np.ndarray, p_world_target: np.ndarray) -> None:
        """Set the target pose in place from a rotation (3, 3) and a position (3,) [m].

        The per-tick path of a control loop: no ``pin.SE3`` is built or copied, and the
        target's twist (if any) is kept. The first target must come from :meth:`set_target`.
        """
        if self.T_world_target is None:
            raise TargetNotSet(f"FrameTask({self.frame!r}): call set_target() first")
        self.T_world_target.rotation = R_world_target
        self.T_world_target.translation = p_world_target

    def set_target_from_robot(self, robot: RobotModel) -> None:
        """Set the target to the frame's current pose (the task is then satisfied)."""
        self.set_target(robot.frame_pose(self.frame))

    def _T_target_frame(self, robot: RobotModel) -> pin.SE3:
        if self.T_world_target is None:
            raise TargetNotSet(f"FrameTask({self.frame!r}): call set_target() first")
        return self.T_world_target.actInv(robot.data.oMf[robot.frame_id(self.frame)])

    def error(self, robot: RobotModel) -> np.ndarray:
        """Return ``e = log6(T_target_frame)`` in the target frame [m, rad] (linear first)."""
        return pin.log6(self._T_target_frame(robot)).vector

    def jacobian(self, robot: RobotModel) -> np.ndarray:
        """Return ``de/dv = Jlog6(T_target_frame) J_frame_local``, a 6 x nv matrix."""
        T_target_frame = self._T_target_frame(robot)
        return pin.Jlog6(T_target_frame) @ robot.frame_jacobian(self.frame, pin.LOCAL)

    def objective(self, robot: RobotModel, dt: float) -> Objective:
        """Return the least-squares objective of ``J v = -gain e / dt (+ feed-forward)``.

        With ``W = diag(weight)``: ``H = (W J)^T (W J) + mu I`` and
        ``c = -(W J)^T W r`` where ``r = -gain e / dt (+ feed-forward)``.
        """
        total = ObjectiveSum(robot.nv)
        self.add_to(robot, dt, total)
        return total.objective()

    def add_to(self, robot: RobotModel, dt: float, total: ObjectiveSum) -> None:
        """Add :meth:`objective` into ``total`` (``ndarray.dot``, not ``@``: ~2x faster here)."""
        if self.T_world_target is None:
            raise TargetNotSet(f"FrameTask({self.frame!r}): call set_target() first")
        data = robot.data
        if data is not self._data:  # a new model data: look the frame up again
            self._data, self._fid = data, robot.frame_id(self.frame)
            self._pose = data.oMf[self._fid]  # a reference: FK updates it in place
        if dt != self._dt:  # W s with s = gain / dt, kept for the period in use
            self._dt, self._rate_weight = dt, self.weight * (self.gain / dt)
        T_target_frame = self.T_world_target.actInv(self._pose)
        Jlog = pin.Jlog6(T_target_frame)
        WJ = np.multiply(Jlog, self._weight_rows).dot(
            pin.getFrameJacobian(robot.model, data, self._fid, pin.LOCAL)
        )
        WJt = WJ.T
        # r = -gain e / dt, so c = -(W J)^T W r = (W J)^T (W s e)
        e = pin.log6(T_target_frame).vector
        Wr = np.multiply(e, self._rate_weight, out=self._Wr)
        rate = self.gain / dt
        We_sq = float(Wr.dot(Wr)) / (rate * rate)  # ||W e||^2 for the damping below
        if self.twist_target is not None:
            # The target moving with body twist nu_t changes e by -Jlog6 Ad(T_frame_target) nu_t.
            feed_forward = Jlog.dot(T_target_frame.inverse().action.dot(self.twist_target))
            Wr -= self.weight * feed_forward
        if total.empty:  # the first term: written, not added (``dot(b, out)``: ~1,600 fewer
            WJt.dot(WJ, total.H)  # instructions than ``np.dot(a, b, out=out)``)
            WJt.dot(Wr, total.c)
            total.empty = False
        else:
            total.H += WJt.dot(WJ)
            total.c += WJt.dot(Wr)
        total.diagonal += self.damping + self.lm_damping * We_sq  # mu I

    def __repr__(self) -> str:
        return (
            f"FrameTask(frame={self.frame!r}, position_cost={self.weight[:3].tolist()}, "
            f"orientation_cost={self.weight[3:].tolist()}, gain={self.gain}, "
            f"lm_damping={self.lm_damping}, damping={self.damping})"
        )
