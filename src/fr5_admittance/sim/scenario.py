"""Build a whole-arm polishing run from checked settings, and summarise its log.

:func:`build` turns a :class:`~fr5_admittance.config.Config` of
:data:`~fr5_admittance.sim.arm_settings.POLISH_SCHEMA` into a ready
:class:`~fr5_admittance.runner.Runner`: the controller stack (robot with tool, path,
controller, supervisor, IK) and the plant it drives (``plant.kind``). :func:`summarise`
returns the metrics ``fr5-admittance polish`` reports.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..analysis.run_metrics import FORCE_METRIC_PHASES
from ..config import Config
from ..control.controller import uses_estimate
from ..errors import ConfigError, Fr5AdmittanceError, InvalidParameter
from ..estimation import estimator_from
from ..ik import (
    CartesianSpeedLimit,
    ConfigurationLimit,
    DiffIK,
    FrameTask,
    PostureTask,
    VelocityLimit,
)
from ..ik.backends import available
from ..ik.limits import AccelerationLimit
from ..planning import Phase
from ..plants.registry import PLANTS
from ..robot import RobotModel, load_robot
from ..runner import Runner, true_force_block
from ..stack.payload import Calibration, Payload, ToolInertia, calibration_poses, check_poses
from ..stack.stack import ControllerStack
from ..stack.supervisor import Supervisor
from ..stack.tilt import ToolTilt
from .arm_settings import payload_mode, safety_settings
from .setup import (
    check_scenario_stability,
    controller_from,
    estimate,
    reaction_time,
    stiffness_range,
    validate,
    workpiece_from,
)

__all__ = [
    "FORCE_METRIC_PHASES",
    "TRUE_FORCE_KEYS",
    "build",
    "check_backends",
    "check_reachable",
    "check_scenario_stability",
    "controller_from",
    "estimate",
    "initial_configuration",
    "plan_calibration",
    "reaction_time",
    "stiffness_range",
    "summarise",
    "validate",
    "workpiece_from",
]

#: The tool's spin about its own axis is left free for a round pad (orientation costs about
#: the tool's x, y, z).
TOOL_ORIENTATION_COST = (1.0, 1.0, 0.0)
#: Convergence of the start-up IK that puts the tool on the first path pose [m, rad].
START_TOLERANCE = 1e-9
#: Iterations allowed for that start-up IK, and its step [s] (an offline solve: the step only
#: scales how far the velocity limits let each iteration go).
START_ITERATIONS = 2000
START_STEP = 0.01
#: Kinematic dry run of the path at set-up: waypoints at most this far apart are checked [m],
#: each solved to this tool-position tolerance [m] within this many IK iterations.
REACH_SPACING = 0.005
REACH_TOLERANCE = 1e-4
REACH_ITERATIONS = 200
#: Fallback QP backends tried, in order, for ``ik.fallback = "auto"`` (the first installed
#: one that is not the primary).
AUTO_FALLBACKS = ("daqp", "proxqp", "quadprog", "osqp")


def initial_configuration(
    robot: RobotModel, T_world_tool: pin.SE3, frame: str, q_start: np.ndarray
) -> np.ndarray:
    """Return joints that put ``frame`` on ``T_world_tool`` (tool spin free), from ``q_start``.

    Raises:
        InvalidParameter: the pose is out of reach within the joint limits.
    """
    task = FrameTask(frame, 1.0, TOOL_ORIENTATION_COST)
    task.set_target(T_world_tool)
    limits = [ConfigurationLimit(robot, 0.0), VelocityLimit(robot)]
    ik = DiffIK(robot, [task], limits, START_STEP)
    q = np.array(q_start, dtype=float)
    robot.update(q)
    for _ in range(START_ITERATIONS):
        q = q + ik.step().dq
        robot.update(q)
        if np.linalg.norm(task.error(robot) * task.weight) < START_TOLERANCE:
            return q
    raise InvalidParameter(
        "path start",
        np.round(T_world_tool.translation, 4).tolist(),
        "a tool pose the robot reaches within its joint limits",
    )


def check_backends(config: Config) -> None:
    """Raise :class:`InvalidParameter` unless ``ik.solver`` and ``ik.fallback`` are installed."""
    installed = available()
    for key in ("ik.solver", "ik.fallback"):
        name = config[key]
        if name not in ("", "auto") and name not in installed:
            raise InvalidParameter(key, name, "an installed QP backend: " + ", ".join(installed))


def _fallback(config: Config) -> str | None:
    name = config["ik.fallback"]
    if name == "auto":
        installed = available()
        return next(
            (b for b in AUTO_FALLBACKS if b in installed and b != config["ik.solver"]), None
        )
    return name or None


def check_reachable(robot: RobotModel, path, frame: str, q0: np.ndarray, margin: float) -> None:
    """Kinematic dry run: follow the path through the IK at sampled waypoints, from ``q0``.

    Waypoints are taken at most :data:`REACH_SPACING` apart along the path (and the last
    one); each must be reached to :data:`REACH_TOLERANCE` within the joint limits shrunk by
    ``margin`` [rad], starting from the previous waypoint's solution.

    Raises:
        InvalidParameter: names the first waypoint out of reach (tick, time, position).
    """
    task = FrameTask(frame, 1.0, TOOL_ORIENTATION_COST)
    limits = [ConfigurationLimit(robot, margin), VelocityLimit(robot)]
    ik = DiffIK(robot, [task], limits, START_STEP)
    q = np.array(q0, dtype=float)
    travelled, mark, previous = 0.0, 0.0, None
    for window in path.windows(orient=False):
        p = window.p_world
        points = p if previous is None else np.vstack((previous, p))
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        along = np.cumsum(np.concatenate(([travelled], steps)))
        if previous is not None:
            along = along[1:]
        travelled, previous = float(along[-1]), p[-1:]
        picks = []
        while mark <= along[-1]:  # the first tick at or beyond each REACH_SPACING mark
            picks.append(int(np.searchsorted(along, mark)))
            mark += REACH_SPACING
        if window.stop == path.ticks:
            picks.append(p.shape[0] - 1)
        for local in dict.fromkeys(picks):
            k = window.start + local
            pose = path.window(k, k + 1)
            task.set_target(pin.SE3(pose.R_world_tool[0], pose.p_world[0]))
            robot.update(q)
            for _ in range(REACH_ITERATIONS):
                if np.linalg.norm(task.error(robot)[:3]) < REACH_TOLERANCE:
                    break
                q = q + ik.step().dq
                robot.update(q)
            else:
                raise InvalidParameter(
                    "path",
                    np.round(p[local], 4).tolist(),
                    "waypoints the robot reaches within its joint limits (less ik.position_margin)",
                    f"first unreachable waypoint: tick {k}, t = {window.t[local]:.3f} s",
                )
    robot.update(q0)


def build(
    config: Config,
    allow_unstable: bool = False,
    force: bool = False,
    out: str | Path | None = None,
    validated: tuple | None = None,
) -> Runner:
    """Return a ready-to-run :class:`~fr5_admittance.runner.Runner` for the settings.

    A plant stepped against the wall clock (``wall_clock``, the FR5), or ``realtime.enabled``,
    gets a :class:`~fr5_admittance.realtime.RealtimeRunner`.

    Args:
        config: checked settings of :data:`POLISH_SCHEMA`.
        allow_unstable: build a loop the stability check rejects.
        force: build a run far larger than meant (see :func:`estimate`).
        out: the folder the run will write to (its disk is checked for room).
        validated: what :func:`~.setup.validate` returned for these settings, if it ran
            already (it is not run twice).

    The loop's ``warnings`` list settings that have no effect or a doubtful one.

    Raises:
        UnstableSettings: the force loop is unstable for the scenario's stiffness range
            (unless ``allow_unstable``).
        InvalidParameter: a setting is not allowed, or the path leaves the workspace or is
            out of reach (the first bad waypoint is named).
        ConfigError: the run is too large (unless ``force``).
    """
    workpiece, path, warnings = validated or validate(config, allow_unstable, force, out)
    check_backends(config)
    dt = config["sim.dt"]
    robot = load_robot(
        config["robot.name"],
        tool=True,
        tool_offset=config["robot.tool_offset"],
        tool_mass=config["robot.tool_mass"],
        tool_parent=config["robot.tool_parent"] or None,
        home=config["robot.home"] or None,
    )
    first = path.window(0, 1)
    T_start = pin.SE3(first.R_world_tool[0], first.p_world[0])
    q0 = initial_configuration(robot, T_start, "tool_tip", robot.home)
    check_reachable(robot, path, "tool_tip", q0, config["ik.position_margin"])
    task = FrameTask("tool_tip", 1.0, TOOL_ORIENTATION_COST)
    tasks = [task, PostureTask(config["ik.posture_cost"], q0)]
    limits = [
        ConfigurationLimit(robot, config["ik.position_margin"]),
        VelocityLimit(robot, config["ik.velocity_scale"]),
    ]
    if config["ik.acceleration_limit"] > 0.0:
        limits.append(AccelerationLimit(robot, config["ik.acceleration_limit"]))
    supervisor = None
    if config["safety.enabled"]:
        supervisor = Supervisor(
            safety_settings(config),
            dt,
            config["setpoint.force"],
            touching_at_start=int(first.phase[0]) != int(Phase.APPROACH),
            reaction_time=reaction_time(config),
        )
        if config["safety.tool_speed"] > 0.0:
            limits.append(CartesianSpeedLimit(robot, "tool_tip", config["safety.tool_speed"]))
    ik = DiffIK(robot, tasks, limits, dt, solver=config["ik.solver"], fallback=_fallback(config))
    tilt = None
    if config["orientation.enabled"]:
        tilt = ToolTilt(dt, config["orientation.max_angle"], config["orientation.max_rate"])
    controller = controller_from(config)
    estimating = {"auto": None, "on": True, "off": False}[config["estimation.enabled"]]
    if estimating is False and (uses_estimate(controller) or tilt is not None):
        reader = (
            f"controller.kind {config['controller.kind']!r}"
            if uses_estimate(controller)
            else "orientation.enabled = true"
        )
        raise ConfigError(
            f"estimation.enabled = 'off' is not allowed with {reader}: it reads the contact "
            "estimate; expected 'auto' or 'on'"
        )
    stack = ControllerStack(
        robot,
        path,
        controller,
        ik,
        task,
        config["setpoint.force"],
        q0,
        dt,
        supervisor,
        estimator=estimator_from(config, dt),
        tilt=tilt,
        estimating=estimating,
    )
    mode = payload_mode(config)
    if mode != "off" and config["payload.inertia"]:
        stack.inertia = ToolInertia(
            dt, config["sensor.delay_ticks"], config["sensor.cutoff_hz"] or None
        )
    elif mode != "off" and config["payload.contact_inertia"]:
        stack.contact_inertia = ToolInertia(
            dt, config["sensor.delay_ticks"], config["sensor.cutoff_hz"] or None
        )
    if mode == "stored":
        stack.payload = Payload(config["payload.mass"], tuple(config["payload.com"]))
    calibration = None
    if mode == "identify":
        calibration = plan_calibration(config, robot, T_start, q0, workpiece)
    plant = PLANTS.get(config["plant.kind"]).builder(config, robot, workpiece)
    if getattr(plant, "wall_clock", False) or config["realtime.enabled"]:
        from ..realtime import RealtimeRunner

        runner = RealtimeRunner(
            stack,
            plant,
            config["sim.steady_window"],
            workpiece,
            config["realtime.max_lateness"],
            config["realtime.priority"],
        )
    else:
        runner = Runner(stack, plant, config["sim.steady_window"], workpiece)
    runner.calibration = calibration
    runner.warnings = warnings
    return runner


#: Closest the tool tip may come to the planned part at a payload identification pose [m].
CALIBRATION_CLEARANCE = 0.02


def plan_calibration(
    config: Config, robot: RobotModel, T_start: pin.SE3, q0: np.ndarray, workpiece
) -> Calibration:
    """The static poses of the payload identification, clear of the part.

    From the path's first pose backed off ``payload.lift`` along the tool axis, the wrist
    tilted by ``payload.tilt`` (:func:`~fr5_admittance.stack.payload.calibration_poses`).

    Raises:
        InvalidParameter: the lifted pose is out of reach, or a pose brings the tip within
            :data:`CALIBRATION_CLEARANCE` of the planned part.
    """
    lift = config["payload.lift"]
    T_lift = T_start * pin.SE3(np.eye(3), np.array([0.0, 0.0, -lift]))
    try:
        start = initial_configuration(robot, T_lift, "tool_tip", q0)
    except InvalidParameter:
        raise InvalidParameter(
            "payload.lift",
            lift,
            "a lift the arm reaches from the path's first point (back along the tool axis)",
        ) from None
    limits = robot.limits
    poses = calibration_poses(
        start, limits.lower, limits.upper, config["payload.tilt"], config["ik.position_margin"]
    )
    tip, sensor = robot.frame_id("tool_tip"), robot.frame_id("ft_sensor")
    rotations = []
    for i, pose in enumerate(poses):
        robot.update(pose)
        rotations.append(robot.data.oMf[sensor].rotation.copy())
        clearance = workpiece.nominal.signed_distance(robot.data.oMf[tip].translation)
        if clearance < CALIBRATION_CLEARANCE:
            raise InvalidParameter(
                "payload.lift",
                lift,
                f"a lift that keeps the tool tip {CALIBRATION_CLEARANCE * 1e3:g} mm off the "
                "part at every identification pose",
                f"pose {i + 1} of {len(poses)} brings it to {clearance * 1e3:.0f} mm; raise "
                "payload.lift or lower payload.tilt",
            )
    robot.update(q0)
    try:
        check_poses(rotations)
    except InvalidParameter as error:
        raise InvalidParameter(
            "payload.tilt",
            config["payload.tilt"],
            "a wrist tilt whose poses tell the tool's mass and centre of mass apart",
            error.hint,
        ) from None
    return Calibration(start, poses, max(2, round(config["payload.hold"] / config["sim.dt"])))


def summarise(loop: Runner, steady_window: float | None = None) -> dict[str, Any]:
    """Return the run's metrics: force (pressing phases), path error, joint margins, timing.

    Every key is present; a metric the run did not get to is ``None`` (no steady window
    reached, never settled, never polished; no steady state at all unless the run
    completed). The ``*_true_*`` keys are the force metrics of the plant's true contact force
    along the tool (``None`` for a plant without truth). ``steady_window`` [s], if it differs
    from the loop's, recomputes the metrics from the log in memory with that window.
    """
    metrics, true = loop.metrics, loop.true_metrics
    if metrics is None:
        raise Fr5AdmittanceError("the loop has not run: no metrics yet")
    if steady_window is not None and steady_window != metrics.steady_window:
        metrics = loop.new_metrics(steady_window)
        true = loop.new_metrics(steady_window, forces_only=True)
        for block in loop.log.blocks():
            metrics.add(block)
            if loop.has_truth(block):
                true.add(true_force_block(block))
    held = loop.log.meta.get("status", "completed") == "completed"
    summary = metrics.summary(held=held)
    true_summary = true.summary(held=held)
    for key in TRUE_FORCE_KEYS:
        value = true_summary[key.replace("_true", "")]
        summary[key] = value if value is not None and math.isfinite(value) else None
    return summary


#: The force metrics of the true contact force, by the keys of the measured ones + ``_true``.
TRUE_FORCE_KEYS = (
    "peak_true_N",
    "overshoot_true_N",
    "steady_state_band_true_N",
    "rms_true_N",
    "rise_time_true_s",
)
