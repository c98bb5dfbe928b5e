"""The controller stack: one object, one tick ``step(observation) -> joint command``.

It never knows what it drives: it reads an :class:`~fr5_admittance.plants.plant.Observation`
(time, measured joints, F/T wrench in the sensor frame) and returns the joints to command,
whether a kinematic model, a physics engine or the real FR5 answers. A tick is these stages,
in the order the data flows:

1. :meth:`~ControllerStack.sense`: the tool tip of the measured joints (for the supervisor
   and the log) and the pressing force along the tool axis, the tool's weight (and, with a
   :class:`~.payload.ToolInertia`, its inertia) taken off when the stack knows its
   :class:`~.payload.Payload`;
2. :meth:`~ControllerStack.supervise`: the supervisor (a policy object) judges the reading
   (a bad one is replaced by the last good one), the force limit and the workspace box;
3. :meth:`~ControllerStack.estimate`: the online estimate of the contact (stiffness, the
   real surface's position and rate along the planned normal, the surface normal from the
   F/T reading), logged every tick and handed to a controller that uses one (``observe``);
4. :meth:`~ControllerStack.control_force`: the force controller's correction ``e`` along the
   planned surface's outward normal (the supervisor clamps it and, at touch-down, the
   controller restarts its setpoint shaping); while retracting after an abort, the lift;
5. :meth:`~ControllerStack.orient` (orientation compliance, when switched on): the target's
   orientation tilted toward the estimated normal, bounded in angle and rate;
6. :meth:`~ControllerStack.target`: the commanded tool pose, the next path pose shifted by
   ``e`` along the outward normal;
7. :meth:`~ControllerStack.solve`: QP differential IK from the commanded joints;
8. :meth:`~ControllerStack.realise`: anti-windup, the correction the command really realises
   is read back from its kinematics and, when a limit or a clamp held the arm back, the
   controller is told; the IK's tracking is checked.

IK runs on the commanded joints, as a real ServoJ stream does: the servo lag belongs to the
plant the force loop sees, not to the IK. Each tick leaves its :class:`~.record.StackRecord`
in :attr:`ControllerStack.record`; :attr:`ControllerStack.done` says the run should stop
(after an abort and its retract, or every backend failing).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from ..control.controller import ForceController
from ..errors import NoSolutionFound
from ..estimation import ContactEstimate, ContactEstimator, ContactRLS, NormalEstimator
from ..ik import DiffIK, FrameTask
from ..planning import Phase
from ..planning.path import PolishingPath
from ..robot import RobotModel
from .payload import Payload, ToolInertia
from .record import (
    SAFETY_CLAMPED,
    SAFETY_HELD_READING,
    SAFETY_REAPPROACH,
    SAFETY_RETRACT,
    StackRecord,
)
from .supervisor import RETRACT_STATUSES, PassiveSupervisor, Supervisor
from .targets import PathTargets
from .tilt import ToolTilt

__all__ = ["WINDUP_TOLERANCE", "ControllerStack"]

#: A commanded correction that the IK realises to within this distance [m] is taken as
#: realised; beyond it a limit is holding the arm back and the controller is told.
WINDUP_TOLERANCE = 1e-4


#: The estimate logged by a stack that does not estimate (NaN throughout).
NO_ESTIMATE = ContactEstimate(
    *(math.nan,) * 3, False, *(math.nan,) * 5, (math.nan,) * 3, math.nan, math.nan, -1, 0
)


class ControllerStack:
    """Path, force controller, supervisor and IK as one tick (see the module doc).

    Args:
        robot: the kinematics of the commanded joints (the IK's model).
        path: the planned tool path.
        controller: the force controller.
        ik: the differential IK (its tasks include ``frame_task``).
        frame_task: the IK's tool task, whose target the stack moves.
        force: the set pressing force of the in-contact phases [N].
        q0: the joints at the start [rad].
        dt: control period [s].
        supervisor: the safety supervisor; ``None`` runs with a passive one.
        tool_frame: the frame of the tool tip.
        estimator: the online contact estimator; ``None`` for one with default settings.
        tilt: the orientation compliance; ``None`` follows the planned orientation.
        sensor_frame: the frame of the F/T sensor.
        estimating: run the estimator each tick; ``None``: when the controller (it has an
            ``observe`` hook) or the orientation stage reads the estimate. A stack that does
            not estimate logs NaN estimates (the estimator costs about a quarter of a tick).
        inertia: the tool's inertia on the sensor, which :meth:`sense` takes off with the
            weight (needs a :attr:`payload`); ``None``: the weight only.
        contact_inertia: the tool's inertia taken off only the force the supervisor judges
            the contact by (touch-down, soft landing, contact loss), not the controller's
            (needs a :attr:`payload`; unused when ``inertia`` is given, which takes it off
            both): the tool accelerated in the air is no touch.

    Attributes:
        payload: the tool on the sensor, whose weight :meth:`sense` takes off each reading
            (``None``: the readings are used as they come).
    """

    def __init__(
        self,
        robot: RobotModel,
        path: PolishingPath,
        controller: ForceController,
        ik: DiffIK,
        frame_task: FrameTask,
        force: float,
        q0: np.ndarray,
        dt: float,
        supervisor: Supervisor | None = None,
        tool_frame: str = "tool_tip",
        estimator: ContactEstimator | None = None,
        tilt: ToolTilt | None = None,
        sensor_frame: str = "ft_sensor",
        estimating: bool | None = None,
        inertia: ToolInertia | None = None,
        contact_inertia: ToolInertia | None = None,
    ) -> None:
        self.robot, self.path, self.controller = robot, path, controller
        self.ik, self.frame_task, self.force = ik, frame_task, force
        self.q0, self.dt = np.array(q0, dtype=float), dt
        self.supervised = supervisor is not None
        self.supervisor = supervisor if supervisor is not None else PassiveSupervisor()
        self.tool_frame = tool_frame
        self._tool_id = robot.frame_id(tool_frame)
        self._sensor_id = robot.frame_id(sensor_frame)
        self.payload: Payload | None = None
        self.inertia = inertia
        self.contact_inertia = contact_inertia
        self._measured = robot.model.createData()  # kinematics of the measured joints
        self.estimator = estimator or ContactEstimator(dt, ContactRLS(dt), NormalEstimator(dt))
        self.tilt = tilt
        observe = getattr(controller, "observe", None)
        self._observe = observe if callable(observe) else None
        needed = self._observe is not None or tilt is not None
        if estimating is False and needed:
            raise ValueError("the controller or the orientation stage reads the estimate")
        self.estimating = needed if estimating is None else estimating
        self._inv_dt = 1.0 / dt
        self.reset()

    def reset(self) -> None:
        """Start a run at ``q0``: controller, supervisor and IK at rest, the first target.

        The IK's backends start cold and its step count at 0, as on a fresh build.
        """
        self.controller.reset()
        self.supervisor.reset()
        self.ik.reset()
        self.tick = 0
        self.q_cmd = self.q0.copy()
        self.robot.update(self.q_cmd)
        # a live view into the IK's kinematics (pinocchio hands out its own memory): every
        # robot.update() refreshes it; re-fetched here, as update() may rebuild the data
        self._p_cmd = self.robot.data.oMf[self._tool_id].translation
        self._q_cmd_floats = self.q_cmd.tolist()
        self._q_floats = self._q_cmd_floats  # the measured joints, as floats (sense)
        self.targets = PathTargets(self.path, self.force)
        T = self.targets
        self.frame_task.set_target(pin.SE3(T.R_world_tool[0], np.array(T.p_world[0])))
        self.estimator.reset(tuple(T.n_out[0]), 0.0)
        if self.tilt is not None:
            self.tilt.reset()
        if self.inertia is not None:
            self.inertia.reset()
        # live views of the tool's orientation in both kinematics sense() reads it from (a
        # lookup through pinocchio's frames costs ~6,000 instructions, 1.5 % of a tick);
        # _sensed_R is the one of the kinematics the last sense() read the tool from
        self._R_cmd = self.robot.data.oMf[self._tool_id].rotation
        self._R_measured = self._measured.oMf[self._tool_id].rotation
        self._sensed_R = self._R_cmd
        if self.contact_inertia is not None:
            self.contact_inertia.reset()
        self._contact_offset = 0.0  # the contact force less the controller's [N]
        self._tip_prev: list[float] | None = None
        self.e_prev = 0.0
        self.retract: tuple | None = None  # (point, normal, orientation, correction) held
        self.lift = 0.0
        self._retract_step = self.supervisor.settings.retract_speed * self.dt
        self._v_zero = np.zeros(self.robot.nv)
        self.done = False
        self._retract_asked = False  # a safe stop from outside asked for a retract
        self.record: StackRecord | None = None

    # --- the tick ------------------------------------------------------------------------

    def step(self, observation) -> np.ndarray:
        """Run one tick on ``observation``; return the joint command [rad] to send."""
        k = self.tick
        if k == self.targets.next_refill:
            self.targets.refill(k)
        tip, f_raw, wrench = self.sense(observation)
        f, flags = self.supervise(k, wrench, f_raw, tip)
        if self.estimating:
            estimate, axis = self.estimate(k, self._compensated, tip, f, flags)
        else:  # nobody reads it: not worth a quarter of the tick
            R = self._sensed_R.tolist()
            estimate, axis = NO_ESTIMATE, (-R[0][2], -R[1][2], -R[2][2])
        e, f_desired, phase, target, flags = self.control_force(k, f, flags)
        if self.tilt is not None:
            target = self.orient(target, estimate)
        command = self.target(e, target)
        result, ik_us = self.solve(k)
        e_realised = self.realise(k, e, target, command, result, flags)
        T, i = self.targets, k - self.targets.base
        # by position, in STACK_CHANNELS order (a test holds the record to the table): a
        # 22-field named tuple built by keyword costs five times as much, 3 % of a tick
        self.record = tuple.__new__(  # StackRecord._make without its Python-level call
            StackRecord,
            (
                k * self.dt,  # t
                phase,
                f_desired,  # force_desired
                self.controller.setpoint,  # force_setpoint
                f,  # force_measured
                f_raw,  # force_raw
                e,  # correction
                e_realised,  # correction_realised
                tip,  # p_tip
                T.p_world[i],  # p_tip_planned
                T.n_out[i],  # n_planned
                self._q_floats,  # q (as floats: the log converts a list a third cheaper)
                self._q_cmd_floats,  # q_cmd
                self._v_zero if result is None else result.v,  # v_cmd
                ik_us,
                flags,  # safety
                estimate.position,  # position_normal
                estimate.stiffness,  # stiffness_est
                estimate.surface,  # surface_est
                estimate.surface_rate,  # surface_rate_est
                estimate.normal,  # normal_est
                axis,  # tool_axis
            ),
        )
        if self.supervisor.tripped:  # (asked here: a call every tick costs 0.4 % of it)
            self._decide(result, target)
        self.tick = k + 1
        return self.q_cmd

    def sense(self, observation) -> tuple[list[float], float, np.ndarray]:
        """Return the measured tool tip [m], the pressing force [N] and the raw reading.

        The tip comes from the IK's own kinematics when the measured joints are the last
        command (an ideal servo: no second FK), else from an FK of its own. The pressing
        force is ``-Fz`` in the sensor frame, whose z is the tool's, after the tool's weight
        at the measured orientation is taken off (with a :attr:`payload`), and its inertia
        (with an :attr:`inertia` too). The raw reading is what the supervisor checks against
        the sensor's range.
        """
        q, wrench = observation.q, observation.wrench
        self._q_floats = q.tolist()
        if self._q_floats == self._q_cmd_floats:
            tip, data, self._sensed_R = self._p_cmd.tolist(), self.robot.data, self._R_cmd
        else:
            model, data = self.robot.model, self._measured
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, self._tool_id)
            if self.payload is not None:
                pin.updateFramePlacement(model, data, self._sensor_id)
            tip = data.oMf[self._tool_id].translation.tolist()
            self._sensed_R = self._R_measured
        if self.payload is None:
            self._compensated = wrench
            return tip, -wrench.item(2), wrench
        sensor = data.oMf[self._sensor_id]
        tool = self.payload.wrench(sensor.rotation)
        if self.inertia is not None:  # the reading is contact + weight - m a
            dq = observation.dq
            twist = None if dq is None else self._sensor_twist(q, dq)
            inertial = self.inertia.wrench(self.payload, sensor, twist)
            tool = tuple(w - i for w, i in zip(tool, inertial, strict=True))
        elif self.contact_inertia is not None:  # for the contact's judgement only
            dq = observation.dq
            twist = None if dq is None else self._sensor_twist(q, dq)
            inertial = self.contact_inertia.wrench(self.payload, sensor, twist)
            self._contact_offset = -inertial[2]
        self._compensated = wrench - np.asarray(tool)
        return tip, tool[2] - wrench.item(2), wrench

    def _sensor_twist(self, q: np.ndarray, dq: np.ndarray) -> tuple:
        """The sensor's ``(v, omega)`` (world axes, ``v`` of its origin) at ``q``, ``dq``."""
        model, data = self.robot.model, self._measured
        pin.forwardKinematics(model, data, q, dq)
        twist = pin.getFrameVelocity(model, data, self._sensor_id, pin.LOCAL_WORLD_ALIGNED)
        return twist.linear.tolist(), twist.angular.tolist()

    def sensor_rotation(self, q: np.ndarray) -> np.ndarray:
        """The F/T sensor's orientation in the world at joints ``q`` (3, 3)."""
        model, data = self.robot.model, self._measured
        pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
        pin.updateFramePlacement(model, data, self._sensor_id)
        return data.oMf[self._sensor_id].rotation.copy()

    def supervise(
        self, k: int, wrench: np.ndarray, f_raw: float, tip: list[float]
    ) -> tuple[float, int]:
        """Ask the supervisor about the reading, the force limit and the workspace.

        Returns the force the controller is to use and the tick's safety flags; an abort that
        calls for a retract starts it here (from the next target, along its normal).
        """
        sup = self.supervisor
        flags = 0
        f = sup.reading(k, wrench, f_raw)
        if f is not f_raw:
            flags |= SAFETY_HELD_READING
        if self.retract is None:
            sup.force(k, f)
            sup.workspace(k, tip)
            if sup.status in RETRACT_STATUSES or self._retract_asked:
                self._begin_retract(k, self.e_prev)
        return f, flags

    def estimate(
        self, k: int, wrench: np.ndarray, tip: list[float], f: float, flags: int
    ) -> tuple[ContactEstimate, tuple[float, float, float]]:
        """Update the contact estimate; return it and the measured tool's outward axis.

        The estimator gets the tool tip's position along this tick's planned outward normal
        (from its planned point), the pressing force the controller will use, the F/T force
        in world axes (the measured tool's orientation: the sensor's axes are the tool's),
        the tip's velocity and where the tick is on the strip of passes; a reading the
        supervisor held is not learnt from. A controller with ``observe`` is handed the
        estimate before it steps.
        """
        T, i = self.targets, k - self.targets.base
        px, py, pz = T.p_world[i]
        nx, ny, nz = T.n_out[i]
        tx, ty, tz = tip
        x = (tx - px) * nx + (ty - py) * ny + (tz - pz) * nz
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = self._sensed_R.tolist()
        w0, w1, w2 = wrench.item(0), wrench.item(1), wrench.item(2)
        force_world = (
            r00 * w0 + r01 * w1 + r02 * w2,
            r10 * w0 + r11 * w1 + r12 * w2,
            r20 * w0 + r21 * w1 + r22 * w2,
        )
        ux, uy, uz = self._tip_prev or tip
        s = self._inv_dt
        velocity = ((tx - ux) * s, (ty - uy) * s, (tz - uz) * s)
        self._tip_prev = tip
        axis = (-r02, -r12, -r22)
        estimate = self.estimator.update(
            k * self.dt,
            x,
            f,
            force_world,
            velocity,
            (nx, ny, nz),
            axis,
            not flags & SAFETY_HELD_READING,
            (T.arc[i], T.pass_index[i], T.pass_direction[i]),
        )
        if self._observe is not None:
            self._observe(estimate)
        return estimate, axis

    def control_force(self, k: int, f: float, flags: int) -> tuple:
        """Return ``(e, f_desired, phase, target, flags)``: the correction [m] and its target.

        The target is the next tick's path point, outward normal and orientation; while
        retracting, the held ones and a correction growing at the retract speed.
        """
        T, i = self.targets, k - self.targets.base
        j = min(k + 1, self.path.ticks - 1) - T.base  # the next tick's target
        if self.retract is not None:
            point, normal, R, e_hold = self.retract
            limit = self.supervisor.settings.retract_distance
            self.lift = min(self.lift + self._retract_step, limit)
            flags |= SAFETY_RETRACT
            return e_hold + self.lift, 0.0, int(Phase.RETRACT), (point, normal, R), flags
        sup, controller = self.supervisor, self.controller
        f_desired = T.force_desired[i]
        e = controller.step(f_desired, f)
        # the contact is judged without the tool's inertia (a held reading: as it is held)
        f_contact = f if flags & SAFETY_HELD_READING else f + self._contact_offset
        if sup.contact(f_contact, f_desired, controller.setpoint):
            controller.restart(f)  # touch-down: the contact builds along a ramp, not a step
        if sup.reapproach:
            flags |= SAFETY_REAPPROACH
        e_safe = sup.correction(e, self.e_prev)
        if e_safe != e:
            flags |= SAFETY_CLAMPED
            e = e_safe
        return e, f_desired, T.phase[i], (T.p_world[j], T.n_out[j], T.R_world_tool[j]), flags

    def orient(self, target: tuple, estimate: ContactEstimate) -> tuple:
        """Orientation compliance: return the target with its orientation tilted.

        The tilt moves toward the estimated normal (bounded in angle and rate, see
        :class:`~.tilt.ToolTilt`); while retracting it is held.
        """
        point, normal, R = target
        if self.retract is None:
            self.tilt.update(tuple(normal), estimate.normal, estimate.in_contact)
        return point, normal, self.tilt.apply(R)

    def target(self, e: float, target: tuple) -> tuple[float, float, float]:
        """Move the tool task's target: the point shifted by ``e`` along the normal; return it."""
        (px, py, pz), (nx, ny, nz), R = target
        command = (px + e * nx, py + e * ny, pz + e * nz)
        self.frame_task.move_target(R, np.array(command))
        return command

    def solve(self, k: int):
        """Run the IK from the commanded joints; return ``(result or None, time [us])``.

        Every backend failing is a ``solver_failure`` (the last command is held, a safe
        stop); without a supervisor the error is raised.
        """
        start = time.perf_counter()
        try:
            result = self.ik.step()
        except NoSolutionFound as error:
            if not self.supervised:
                raise
            self.supervisor.trip("solver_failure", k, str(error))
            result = None
        ik_us = 1e6 * (time.perf_counter() - start)
        if result is not None:
            self.q_cmd = self.q_cmd + result.dq
            self.robot.update(self.q_cmd)
            self._q_cmd_floats = self.q_cmd.tolist()
        return result, ik_us

    def realise(self, k: int, e: float, target: tuple, command: tuple, result, flags: int):
        """Anti-windup on the correction realised; return it [m].

        Against the controller's own correction, not the (maybe clamped) command: a safety
        clamp holds the arm back just as a joint limit does, and is fed back on every tick it
        acts (its per-tick shortfall can be far below the tolerance, which only keeps the
        IK's own tiny residuals from disturbing the controller).
        """
        (px, py, pz), (nx, ny, nz), _ = target
        cx, cy, cz = self._p_cmd.tolist()
        e_realised = (cx - px) * nx + (cy - py) * ny + (cz - pz) * nz
        if self.retract is not None:
            return e_realised
        controller = self.controller
        if flags & SAFETY_CLAMPED or abs(e_realised - controller.e) > WINDUP_TOLERANCE:
            controller.realised(e_realised)
        self.e_prev = e_realised
        if result is not None:
            gx, gy, gz = cx - command[0], cy - command[1], cz - command[2]
            self.supervisor.tracking(k, math.sqrt(gx * gx + gy * gy + gz * gz))
        return e_realised

    # --- how a run ends ------------------------------------------------------------------

    def _begin_retract(self, k: int, e_hold: float) -> None:
        T = self.targets
        j = min(k + 1, self.path.ticks - 1) - T.base
        self.retract = (T.p_world[j], T.n_out[j], T.R_world_tool[j], e_hold)

    def _decide(self, result, target: tuple) -> None:
        """After a trip: retract (the statuses that call for it), then stop."""
        sup = self.supervisor
        if self.retract is None and sup.status in RETRACT_STATUSES and result is not None:
            # tripped after the force stage (a search that found no part): retract from the
            # next tick on, from this tick's target
            self.retract = (*target, self.e_prev)
        elif self.retract is None or self.lift >= sup.settings.retract_distance or result is None:
            self.done = True

    def safe_stop(self, status: str, reason: str) -> None:
        """Stop the run from outside the tick (a watchdog): hold, then retract if in contact.

        The supervisor takes ``status`` at the coming tick (a status set already stays). If
        the last measured force was at least ``safety.contact_force`` the tool retracts along
        the normal from the coming tick on, as after a force-limit abort; otherwise the run
        ends after the coming tick, whose command is not to be sent (the last one sent is
        held). Without a supervisor the stop is an error (see ``PassiveSupervisor.trip``).
        """
        sup = self.supervisor
        if sup.tripped or self.done:
            return
        sup.trip(status, self.tick, reason)
        force = self.record.force_measured if self.record is not None else 0.0
        self._retract_asked = force >= sup.settings.contact_force

    def finish(self) -> str:
        """Judge a run that ran every tick of its path (the contact itself); return its status."""
        return self.supervisor.verdict(self.path.ticks - 1, self.force)
