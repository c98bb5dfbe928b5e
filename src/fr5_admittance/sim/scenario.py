"""Build a whole-arm polishing run from checked settings, and summarise its log.

:func:`build` turns a :class:`~fr5_admittance.config.Config` of
:data:`~fr5_admittance.sim.arm_settings.POLISH_SCHEMA` into a ready :class:`ArmLoop`:
robot with tool, workpiece (nominal and actual surface), contact, path, controller, sensor,
servo and IK. :func:`summarise` computes the metrics ``fr5-admittance polish`` reports.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from ..analysis import force_metrics
from ..config import Config
from ..control import check_stability, make_controller
from ..errors import InvalidParameter, UnstableSettings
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
from ..planning import Phase, plan_line, plan_raster
from ..robot import RobotModel, load_robot
from ..world import CylinderSection, HardSpot, PaperStiffness, Plane, SpringContact, Workpiece
from .arm import ArmLoop
from .arm_settings import safety_settings
from .safety import Supervisor
from .sensor import ForceTorqueSensor
from .servo import JointServo

__all__ = [
    "build",
    "check_scenario_stability",
    "controller_from",
    "initial_configuration",
    "summarise",
    "workpiece_from",
]

#: The tool's spin about its own axis is left free for a round pad (orientation costs about
#: the tool's x, y, z).
TOOL_ORIENTATION_COST = (1.0, 1.0, 0.0)
#: Phases whose force counts in the force metrics: from the first touch to the end of the
#: last pass, i.e. pressing with the set force (the initial overshoot included).
FORCE_METRIC_PHASES = (Phase.CONTACT, Phase.LEAD_IN, Phase.POLISH, Phase.STEPOVER)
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


def _part_frame(config: Config) -> pin.SE3:
    yaw = config["workpiece.yaw"]
    R = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    p = np.array([config["workpiece.x"], config["workpiece.y"], config["workpiece.z"]])
    return pin.SE3(R, p)


def workpiece_from(config: Config) -> Workpiece:
    """Return the nominal and actual surfaces the settings describe."""
    T = _part_frame(config).homogeneous
    feed = config["path.feed"]
    if config["surface.kind"] == "cylinder":
        # axis along the part's x: passes along x run along the cylinder's length
        nominal = CylinderSection(config["surface.radius"], (1.0, 0.0), True, T)
        workpiece = Workpiece.exact(nominal)
        if config["surface.deviation"] != "none":
            raise InvalidParameter(
                "surface.deviation",
                config["surface.deviation"],
                "'none' for a cylinder (the paper's slope and sine deviate from a plane)",
            )
    elif config["surface.deviation"] == "none":
        workpiece = Workpiece.exact(Plane(T))
    else:
        workpiece = Workpiece.paper_case(
            config["surface.deviation"],
            feed,
            (1.0, 0.0),
            T,
            slope_rate=config["surface.slope_rate"],
            amplitude=config["surface.sine_amplitude"],
            period=config["surface.sine_period"],
        )
    if config["surface.offset"] or config["surface.tilt"]:
        shifted = Workpiece.with_registration_error(
            workpiece.actual, config["surface.offset"], config["surface.tilt"]
        )
        workpiece = Workpiece(workpiece.nominal, shifted.actual)
    return workpiece


def _path(config: Config, workpiece: Workpiece):
    common = dict(
        feed_speed=config["path.feed"],
        dt=config["sim.dt"],
        approach_height=config["path.approach_height"],
        contact_dwell=config["path.dwell"],
        lead_in=config["path.lead_in"],
        lead_out=config["path.lead_out"],
        max_accel=config["path.max_accel"],
    )
    if config["path.kind"] == "line":
        return plan_line(workpiece.nominal, (0.0, 0.0), config["path.length"], **common)
    return plan_raster(
        workpiece.nominal,
        (0.0, 0.0),
        (config["path.length"], config["path.width"]),
        config["path.stepover"],
        **common,
    )


def controller_from(config: Config):
    """Return a fresh force controller for the settings' ``controller.*`` and ``td.*``."""
    ki = config["controller.ki"] or None
    dt = config["sim.dt"]
    return make_controller(
        config["controller.kind"],
        m=config["controller.m"],
        b=config["controller.b"],
        k=config["controller.k"],
        dt=dt,
        sigma=None if ki else config["controller.sigma"],
        ki=ki,
        r0=config["td.r0"],
        h0=config["td.h0"] or None,
        r0_unit=config["td.r0_unit"],
    )


def check_scenario_stability(config: Config) -> None:
    """Raise :class:`UnstableSettings` if the AAC loop is unstable over the stiffness range."""
    if "AAC" not in config["controller.kind"]:
        return
    dt = config["sim.dt"]
    k0, amp = config["env.stiffness"], config["env.stiffness_amplitude"]
    sigma = config["controller.ki"] * dt or config["controller.sigma"]
    k_max = k0 + amp
    if config["env.hard_spot_factor"] > 1.0:
        k_max *= config["env.hard_spot_factor"]
    report = check_stability(
        config["controller.m"], config["controller.b"], dt, sigma, max(k0 - amp, 1.0), k_max
    )
    if not report.stable:
        raise UnstableSettings(report.message)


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


def _fallback(config: Config) -> str | None:
    name = config["ik.fallback"]
    if name == "auto":
        installed = available()
        return next(
            (b for b in AUTO_FALLBACKS if b in installed and b != config["ik.solver"]), None
        )
    return name or None


def validate(config: Config, allow_unstable: bool = False):
    """Check the settings together, before any robot is built; return the planned path.

    Cross-setting checks the schema cannot make one key at a time: the QP backends are
    installed, a lag servo has a time constant, the force loop is stable (unless
    ``allow_unstable``), the safety limits are consistent, and every waypoint of the path
    lies in the workspace box (the first one outside is named with its tick, time and
    position).

    Raises:
        InvalidParameter: a setting, or a combination, is not allowed.
        UnstableSettings: the force loop is unstable for the scenario's stiffness range.
    """
    installed = available()
    for key in ("ik.solver", "ik.fallback"):
        name = config[key]
        if name not in ("", "auto") and name not in installed:
            raise InvalidParameter(key, name, "an installed QP backend: " + ", ".join(installed))
    if config["ik.solver"] == "auto":
        raise InvalidParameter("ik.solver", "auto", "an installed QP backend name")
    if config["servo.kind"] == "lag" and config["servo.tau"] <= 0.0:
        raise InvalidParameter("servo.tau", config["servo.tau"], "> 0 [s] for a lag servo")
    if config["path.kind"] == "raster" and config["path.stepover"] > config["path.width"]:
        raise InvalidParameter(
            "path.stepover",
            config["path.stepover"],
            f"<= path.width = {config['path.width']:g} [m]",
        )
    if not allow_unstable:
        check_scenario_stability(config)
    safety = safety_settings(config)
    if config["safety.force_limit"] and config["safety.force_limit"] <= config["setpoint.force"]:
        raise InvalidParameter(
            "safety.force_limit",
            config["safety.force_limit"],
            f"> setpoint.force = {config['setpoint.force']:g} [N] (or 0 for the default)",
        )
    workpiece = workpiece_from(config)
    path = _path(config, workpiece)
    if config["safety.enabled"]:
        outside = np.flatnonzero(safety.outside(path.p_world))
        if outside.size:
            k = int(outside[0])
            raise InvalidParameter(
                "path",
                np.round(path.p_world[k], 4).tolist(),
                f"waypoints inside the workspace box {list(safety.workspace_min)} .. "
                f"{list(safety.workspace_max)} m (safety.workspace_*)",
                f"first waypoint outside: tick {k}, t = {path.t[k]:.3f} s",
            )
    return workpiece, path


def check_reachable(robot: RobotModel, path, frame: str, q0: np.ndarray, margin: float) -> None:
    """Kinematic dry run: follow the path through the IK at sampled waypoints, from ``q0``.

    Waypoints are taken at most :data:`REACH_SPACING` apart along the path (and the last
    one); each must be reached to :data:`REACH_TOLERANCE` within the joint limits shrunk by
    ``margin`` [rad], starting from the previous waypoint's solution.

    Raises:
        InvalidParameter: names the first waypoint out of reach (tick, time, position).
    """
    step = np.linalg.norm(np.diff(path.p_world, axis=0), axis=1)
    travelled = np.concatenate(([0.0], np.cumsum(step)))
    marks = np.searchsorted(travelled, np.arange(0.0, travelled[-1], REACH_SPACING))
    ticks = np.unique(np.concatenate((marks, [len(path.t) - 1])))
    task = FrameTask(frame, 1.0, TOOL_ORIENTATION_COST)
    limits = [ConfigurationLimit(robot, margin), VelocityLimit(robot)]
    ik = DiffIK(robot, [task], limits, START_STEP)
    q = np.array(q0, dtype=float)
    for k in ticks:
        task.set_target(pin.SE3(path.R_world_tool[k], path.p_world[k]))
        robot.update(q)
        for _ in range(REACH_ITERATIONS):
            if np.linalg.norm(task.error(robot)[:3]) < REACH_TOLERANCE:
                break
            q = q + ik.step().dq
            robot.update(q)
        else:
            raise InvalidParameter(
                "path",
                np.round(path.p_world[k], 4).tolist(),
                "waypoints the robot reaches within its joint limits (less ik.position_margin)",
                f"first unreachable waypoint: tick {int(k)}, t = {path.t[k]:.3f} s",
            )
    robot.update(q0)


def reaction_time(config: Config) -> float:
    """Return how long [s] the arm takes to act on a force reading.

    One tick, the servo's and the sensor's transport delays, the servo lag and the sensor
    filter's time constant.
    """
    dt = config["sim.dt"]
    ticks = 1 + config["servo.delay_ticks"] + config["sensor.delay_ticks"]
    cutoff = config["sensor.cutoff_hz"]
    filter_tau = 1.0 / (2.0 * math.pi * cutoff) if cutoff else 0.0
    return ticks * dt + config["servo.tau"] + filter_tau


def build(config: Config, allow_unstable: bool = False) -> ArmLoop:
    """Return a ready-to-run :class:`ArmLoop` for the settings.

    Raises:
        UnstableSettings: the force loop is unstable for the scenario's stiffness range
            (unless ``allow_unstable``).
        InvalidParameter: a setting is not allowed, or the path leaves the workspace or is
            out of reach (the first bad waypoint is named).
    """
    workpiece, path = validate(config, allow_unstable)
    dt = config["sim.dt"]
    robot = load_robot(
        config["robot.name"],
        tool=True,
        tool_offset=config["robot.tool_offset"],
        tool_mass=config["robot.tool_mass"],
    )
    stiffness = PaperStiffness(
        config["env.stiffness"], config["env.stiffness_amplitude"], config["env.stiffness_period"]
    )
    if config["env.hard_spot_factor"] != 1.0:
        stiffness = HardSpot(
            stiffness,
            (config["env.hard_spot_s"], 0.0),
            config["env.hard_spot_radius"],
            config["env.hard_spot_factor"],
            workpiece.nominal.T_world_part,
        )
    contact = SpringContact(
        workpiece.actual, stiffness, config["env.damping"], config["env.friction"]
    )
    T_start = pin.SE3(path.R_world_tool[0], path.p_world[0])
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
            touching_at_start=not np.any(path.phase == int(Phase.APPROACH)),
            reaction_time=reaction_time(config),
        )
        if config["safety.tool_speed"] > 0.0:
            limits.append(CartesianSpeedLimit(robot, "tool_tip", config["safety.tool_speed"]))
    ik = DiffIK(robot, tasks, limits, dt, solver=config["ik.solver"], fallback=_fallback(config))
    bias = np.zeros(6)
    bias[2] = -config["sensor.bias"]  # a positive bias reads as extra pressing force (-F_z)
    sensor = ForceTorqueSensor(
        dt,
        noise_std_force=config["sensor.noise_std"],
        bias=bias,
        delay_ticks=config["sensor.delay_ticks"],
        cutoff_hz=config["sensor.cutoff_hz"] or None,
        seed=config["sim.seed"],
    )
    servo = JointServo(
        dt,
        q0,
        config["servo.kind"],
        config["servo.tau"] or None,
        config["servo.delay_ticks"],
    )
    return ArmLoop(
        dt=dt,
        robot=robot,
        path=path,
        contact=contact,
        controller=controller_from(config),
        sensor=sensor,
        servo=servo,
        ik=ik,
        frame_task=task,
        force=config["setpoint.force"],
        q0=q0,
        supervisor=supervisor,
    )


def summarise(loop: ArmLoop, steady_window: float) -> dict[str, Any]:
    """Return the run's metrics: force (polishing phase), path error, joint margins, timing."""
    data = loop.log.view()
    phase = data["phase"]
    polish = phase == int(Phase.POLISH)
    pressing = np.isin(phase, [int(p) for p in FORCE_METRIC_PHASES])
    summary: dict[str, Any] = {}
    if np.count_nonzero(polish) >= 2:
        metrics = force_metrics(
            data["t"][pressing],
            data["force_measured"][pressing],
            loop.force,
            steady_window=min(steady_window, float(np.ptp(data["t"][pressing]))),
        )
        summary.update(
            peak_N=metrics.peak,
            overshoot_N=metrics.overshoot,
            steady_state_band_N=metrics.steady_state_band,
            rms_N=metrics.rms,
            settling_time_s=metrics.settling_time,
        )
        # tangential path error: the tip's offset from the plan, less its part along the
        # tool axis (which the force loop moves on purpose)
        offset = data["p_tip"][polish] - data["p_tip_planned"][polish]
        axis = loop.path.R_world_tool[: len(polish)][polish][:, :, 2]
        tangential = offset - np.sum(offset * axis, axis=1, keepdims=True) * axis
        error = np.linalg.norm(tangential, axis=1)
        summary.update(
            path_error_rms_mm=1e3 * float(np.sqrt(np.mean(error**2))),
            path_error_max_mm=1e3 * float(np.max(error)),
        )
    limits = loop.robot.limits
    q = data["q"]
    margin = np.minimum(q - limits.lower, limits.upper - q)
    speed = np.abs(data["v_cmd"]) / limits.velocity
    summary.update(
        min_joint_margin_rad=float(np.min(margin)) if len(q) else math.nan,
        max_joint_speed_ratio=float(np.max(speed)) if len(q) else math.nan,
        ik_median_us=float(np.median(data["ik_us"])) if len(q) else math.nan,
        ik_p99_us=float(np.percentile(data["ik_us"], 99)) if len(q) else math.nan,
    )
    return summary
