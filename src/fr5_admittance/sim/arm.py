"""The whole-arm polishing loop: path -> TD -> AC/AAC -> tool pose -> QP IK -> servo -> contact.

One tick (period ``dt``), in the order the data flows (design.md, "One control tick"):

1. kinematics of the ACTUAL joints (servo output) -> tool tip pose and velocity;
2. contact spring on the real surface -> wrench on the tool -> F/T sensor -> pressing force;
3. force controller (the TD shapes the setpoint inside TD+AAC) -> correction ``e`` along the
   planned surface's outward normal; only the tool axis is force-controlled;
4. commanded tool pose = next path pose shifted by ``e`` along the outward normal;
5. QP differential IK from the COMMANDED joints -> joint velocity -> new joint command;
6. anti-windup: the correction the IK actually realised is read back from the kinematics of
   the new command; if a limit kept the IK from realising the commanded correction, the
   controller is told (see :meth:`ForceController.realised`), so its integrator does not run
   away while the arm is held back;
7. the servo model turns the command into the actual joints of the next tick.

IK runs on the commanded joints, as a real ServoJ stream does: the servo lag is part of the
plant that the force loop sees, not an IK error.

A :class:`~fr5_admittance.sim.safety.Supervisor`, when given, checks each tick: bad sensor
readings are replaced by the last good one (step 2), the force limit and the workspace box
are checked, the correction is clamped (step 3; the clamp is fed back like a limit in step 6)
and the IK's tracking is checked (step 5). When it trips, the loop retracts the tool along the
normal (force limit, sensor fault) or stops (workspace, unreachable, solver failure) and the
run ends with its status in ``log.meta``. While nothing trips it changes no number.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..analysis.run_metrics import RunMetrics
from ..control.controller import ForceController
from ..errors import NoSolutionFound
from ..ik import DiffIK, FrameTask
from ..planning import IN_CONTACT_PHASES, Phase
from ..planning.path import WINDOW_TICKS
from ..robot import RobotModel
from ..world import SpringContact, wrench_about
from .channels import (
    DEFAULT_STEADY_WINDOW,
    FORCE_METRIC_PHASES,
    LOG_CHANNELS,
    SAFETY_CLAMPED,
    SAFETY_HELD_READING,
    SAFETY_REAPPROACH,
    SAFETY_RETRACT,
    log_channels,
)
from .log import MEMORY_TICKS, TickLog
from .safety import RETRACT_STATUSES, Supervisor
from .sensor import ForceTorqueSensor, pressing_force
from .servo import JointServo

__all__ = ["FORCE_METRIC_PHASES", "LOG_CHANNELS", "WINDUP_TOLERANCE", "ArmLoop", "log_channels"]

#: A commanded correction that the IK realises to within this distance [m] is taken as
#: realised; beyond it a limit is holding the arm back and the controller is told (step 6).
WINDUP_TOLERANCE = 1e-4


@dataclass
class ArmLoop:
    """Everything one polishing run needs, built once (see ``sim.scenario.build``).

    Attributes:
        dt: control period [s].
        robot: kinematics of the commanded joints (the IK's model).
        path: the planned tool path (arrays per tick).
        contact: the spring contact on the real surface.
        controller: the force controller.
        sensor: the F/T sensor model.
        servo: the joint servo model.
        ik: the differential IK (persistent QP).
        frame_task: the IK's tool task whose target the loop moves.
        force: the desired pressing force in the pressing phases [N].
        q0: the joints at the start [rad].
        tool_frame: the frame the tool task and the contact use.
        sensor_frame: the frame the F/T sensor sits in.
        supervisor: the safety supervisor; ``None`` runs without one.
    """

    dt: float
    robot: RobotModel
    path: object
    contact: SpringContact
    controller: ForceController
    sensor: ForceTorqueSensor
    servo: JointServo
    ik: DiffIK
    frame_task: FrameTask
    force: float
    q0: np.ndarray
    tool_frame: str = "tool_tip"
    sensor_frame: str = "ft_sensor"
    supervisor: Supervisor | None = None
    steady_window: float = DEFAULT_STEADY_WINDOW
    log: TickLog | None = field(init=False)

    def __post_init__(self) -> None:
        self.ticks = len(self.path)
        self.channels = log_channels(self.robot.nv)
        model = self.robot.model
        self._actual = model.createData()  # FK of the actual joints, separate from the IK's
        self._tool_id = self.robot.frame_id(self.tool_frame)
        self._sensor_id = self.robot.frame_id(self.sensor_frame)
        self.metrics: RunMetrics | None = None
        self.log = None
        if self.ticks <= MEMORY_TICKS:
            self.open_log()

    def open_log(
        self,
        spool_dir: str | Path | None = None,
        every: int = 1,
        memory_ticks: int = MEMORY_TICKS,
    ) -> TickLog:
        """Start a fresh log (and metrics) for the next run; return it.

        Args:
            spool_dir: folder for the chunks of a log too long for memory.
            every: keep one tick in ``every`` in the log (the metrics see every tick).
            memory_ticks: rows the log holds in memory before it streams to ``spool_dir``.
        """
        spans = self.path.phase_spans()
        pressing = [(a, b) for phase, a, b in spans if phase in FORCE_METRIC_PHASES]
        end = pressing[-1][1] - 1 if pressing else 0
        limits = self.robot.limits
        self.metrics = RunMetrics(
            self.force,
            tuple(int(p) for p in FORCE_METRIC_PHASES),
            int(Phase.POLISH),
            end * self.dt,
            self.steady_window,
            limits.lower,
            limits.upper,
            limits.velocity,
        )
        self.log = TickLog(
            self.ticks,
            self.channels,
            every=every,
            memory_ticks=memory_ticks,
            spool_dir=spool_dir,
            on_block=self.metrics.add,
        )
        return self.log

    def _actual_frames(self, q: np.ndarray) -> None:
        """FK of the actual joints: refreshes the tool and sensor poses (and their views)."""
        model, data = self.robot.model, self._actual
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, self._tool_id)
        pin.updateFramePlacement(model, data, self._sensor_id)

    def _targets(self, start: int) -> tuple[list, ...]:
        """Per-tick lookups of the path from tick ``start``, one window and one tick more.

        A list index costs a fraction of an array index: the desired force (the set force in
        the in-contact phases, else 0 N), the phase codes, the planned orientations, points
        and outward normals (minus the tool z axis).
        """
        window = self.path.window(start, start + WINDOW_TICKS + 1)
        pressing = np.isin(window.phase, [int(p) for p in IN_CONTACT_PHASES])
        return (
            np.where(pressing, self.force, 0.0).tolist(),
            window.phase.tolist(),
            list(window.R_world_tool),  # (3, 3) views
            window.p_world.tolist(),
            (-window.R_world_tool[:, :, 2]).tolist(),
        )

    def run(
        self,
        progress: Callable[[int, int], None] | None = None,
        on_tick: Callable[[int, TickLog], None] | None = None,
    ) -> TickLog:
        """Run every tick of the path; return the log (ticks run so far if interrupted).

        Args:
            progress: called as ``progress(tick, ticks)`` about every 1 % of the run.
            on_tick: called as ``on_tick(tick, log)`` after each tick (live view; the tick's
                values are ``log.latest()``).
        """
        if self.log is None or self.log.ticks:
            self.open_log()
        dt, log = self.dt, self.log
        ticks = self.ticks
        controller, sensor, servo, ik, task = (
            self.controller,
            self.sensor,
            self.servo,
            self.ik,
            self.frame_task,
        )
        contact, sup = self.contact, self.supervisor
        robot = self.robot
        controller.reset()
        if sup is not None:
            sup.reset()
        q_cmd = self.q0.copy()
        servo.reset(q_cmd)
        q = q_cmd.copy()
        robot.update(q_cmd)
        # Live views into the kinematics data (pinocchio hands out its own memory): every
        # FK below refreshes them, so they are read, never kept. The data objects outlive
        # the run (self._actual; the IK's robot.data is not rebuilt while it runs).
        self._actual_frames(q)
        tool_pose = self._actual.oMf[self._tool_id]
        sensor_pose = self._actual.oMf[self._sensor_id]
        p_tip, R_tool_actual = tool_pose.translation, tool_pose.rotation
        p_sensor, R_sensor = sensor_pose.translation, sensor_pose.rotation
        p_cmd = robot.data.oMf[self._tool_id].translation
        x_prev, y_prev, z_prev = p_tip.tolist()
        inv_dt = 1.0 / dt
        every = max(1, ticks // 100)
        base, refill = 0, WINDOW_TICKS  # the path lookups hold ticks base .. base + window
        f_desired_at, phase_at, R_world_tool, p_world_floats, n_out_floats = self._targets(0)
        task.set_target(pin.SE3(R_world_tool[0], np.array(p_world_floats[0])))
        e_prev = 0.0
        retract = None  # (point, outward normal, orientation, correction) held while retracting
        lift = 0.0
        retract_step = 0.0 if sup is None else sup.settings.retract_speed * dt
        log.meta.update(status="completed")
        v_zero = np.zeros(robot.nv)
        for k in range(ticks):
            if k == refill:
                base, refill = k, k + WINDOW_TICKS
                f_desired_at, phase_at, R_world_tool, p_world_floats, n_out_floats = self._targets(
                    k
                )
            i = k - base
            t = k * dt
            flags = 0
            # 1-2. actual tool (FK refreshes the live views p_tip, R_sensor, ...), contact, sensor
            self._actual_frames(q)
            x, y, z = tip = p_tip.tolist()
            v_tip = ((x - x_prev) * inv_dt, (y - y_prev) * inv_dt, (z - z_prev) * inv_dt)
            x_prev, y_prev, z_prev = tip
            state = contact.wrench(t, p_tip, v_tip)
            f_world = state.force_world
            wrench = wrench_about(f_world, tip, p_sensor)
            reading = sensor.measure(wrench, R_sensor)
            f_raw = f_measured = pressing_force(reading)
            f_desired = f_desired_at[i]
            j = min(k + 1, ticks - 1) - base  # the next tick's target
            if sup is not None:
                f_measured = sup.reading(k, reading, f_raw)
                if f_measured is not f_raw:
                    flags |= SAFETY_HELD_READING
                if retract is None:
                    sup.force(k, f_measured)
                    sup.workspace(k, tip)
                    if sup.status in RETRACT_STATUSES:
                        retract = (p_world_floats[j], n_out_floats[j], R_world_tool[j], e_prev)
            if retract is None:
                # 3. force controller along the tool axis
                e = controller.step(f_desired, f_measured)
                if sup is not None:
                    if sup.contact(f_measured, f_desired, controller.setpoint):
                        # touch-down: the TD (if any) shapes the setpoint from the force now
                        # felt, so the contact is made with a ramp, not a step
                        shaper = getattr(controller, "shaper", None)
                        if shaper is not None:
                            shaper.reset(value=f_measured)
                    if sup.reapproach:
                        flags |= SAFETY_REAPPROACH
                    e_safe = sup.correction(e, e_prev)
                    if e_safe != e:
                        flags |= SAFETY_CLAMPED
                        e = e_safe
                phase = phase_at[i]
                p_target, n_target, R_target = p_world_floats[j], n_out_floats[j], R_world_tool[j]
            else:  # retracting along the held normal after an abort
                flags |= SAFETY_RETRACT
                p_target, n_target, R_target, e_hold = retract
                lift = min(lift + retract_step, sup.settings.retract_distance)
                e = e_hold + lift
                f_desired = 0.0
                phase = int(Phase.RETRACT)
            # 4. commanded tool pose for the next tick: the path point shifted by e along the
            # planned surface's outward normal (while retracting: the held point and normal)
            px, py, pz = p_target
            nx, ny, nz = n_target
            tx, ty, tz = px + e * nx, py + e * ny, pz + e * nz
            task.move_target(R_target, np.array((tx, ty, tz)))
            # 5. IK from the commanded joints (kinematics updated at the end of last tick)
            start = time.perf_counter()
            try:
                result = ik.step()
            except NoSolutionFound as error:
                if sup is None:
                    raise
                sup.trip("solver_failure", k, str(error))
                result = None  # safe stop: hold the last command
            ik_us = 1e6 * (time.perf_counter() - start)
            if result is not None:
                q_cmd = q_cmd + result.dq
                robot.update(q_cmd)
            # 6. anti-windup on the realised correction (scalar arithmetic on 3-vectors)
            cx, cy, cz = p_cmd.tolist()
            e_realised = (cx - px) * nx + (cy - py) * ny + (cz - pz) * nz
            # against the controller's own correction, not the (maybe clamped) command: a
            # safety clamp holds the arm back just like a joint limit does, and is fed back on
            # every tick it acts (its per-tick shortfall can be far below the tolerance, which
            # only keeps the IK's own tiny residuals from disturbing the controller)
            if retract is None and (
                flags & SAFETY_CLAMPED or abs(e_realised - controller.e) > WINDUP_TOLERANCE
            ):
                controller.realised(e_realised)
            if retract is None:
                e_prev = e_realised
                if sup is not None and result is not None:
                    gx, gy, gz = cx - tx, cy - ty, cz - tz
                    sup.tracking(k, math.sqrt(gx * gx + gy * gy + gz * gz))
            # log (the state this tick acted on, and the command it sent)
            (_, _, zx), (_, _, zy), (_, _, zz) = R_tool_actual.tolist()
            log.append(  # one value per LOG_CHANNELS entry, in its order
                (
                    t,
                    phase,
                    f_desired,
                    controller.setpoint,
                    f_measured,
                    f_raw,
                    -(wrench[0] * zx + wrench[1] * zy + wrench[2] * zz),  # along the tool z
                    state.normal_force,
                    f_world,
                    state.stiffness,
                    e,
                    e_realised,
                    tip,
                    p_world_floats[i],
                    n_out_floats[i],
                    q,
                    q_cmd,
                    v_zero if result is None else result.v,
                    ik_us,
                    flags,
                )
            )
            tripped = sup is not None and sup.tripped
            if tripped:
                self._record_status()
            if on_tick is not None:
                on_tick(k, log)
            # 7. servo: the actual joints of the next tick
            q = servo.step(q_cmd)
            if progress is not None and k % every == 0:
                progress(k, ticks)
            if tripped:
                if retract is None and sup.status in RETRACT_STATUSES and result is not None:
                    # tripped after the force stage (a search that found no part): retract
                    # from the next tick on
                    retract = (p_target, n_target, R_target, e_prev)
                elif retract is None or lift >= sup.settings.retract_distance or result is None:
                    break
        else:
            if sup is not None:  # every tick ran: judge the contact itself
                sup.verdict(ticks - 1, self.force)
                self._record_status()
        log.flush()  # the metrics see every tick run
        return log

    def _record_status(self) -> None:
        sup = self.supervisor
        if sup is not None and sup.tripped:
            self.log.meta.update(
                status=sup.status,
                status_tick=sup.tick,
                status_time_s=sup.tick * self.dt,
                reason=sup.reason,
            )
