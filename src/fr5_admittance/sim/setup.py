"""A whole-arm scenario's settings turned into its parts, checked together, before the robot.

Everything here needs only NumPy: the workpiece, the path, the controller, the stability of
the force loop, the run's size estimate and the cross-setting checks, so bad input is refused
in the first second of a command. :mod:`.scenario` builds the robot, the IK and the loop.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis.run_metrics import FORCE_METRIC_PHASES
from ..config import Config
from ..control.registry import build_controller, check_controller
from ..errors import InvalidParameter, UnstableSettings
from ..planning import plan_line, plan_raster
from ..plants.registry import PLANTS
from ..runner import log_channels
from ..stack.supervisor import FORCE_LIMIT_RATIO, LANDING_FRACTION
from ..world import Workpiece
from ..world.registry import SURFACES
from .arm_settings import safety_settings, unused_settings
from .log import MEMORY_TICKS, log_bytes_per_row
from .resources import ARM_TICK_SECONDS, Estimate, check_estimate

__all__ = [
    "CSV_BYTES_PER_VALUE",
    "check_scenario_stability",
    "controller_from",
    "estimate",
    "part_frame",
    "plan_path",
    "reaction_time",
    "stiffness_range",
    "validate",
    "workpiece_from",
]

#: Farthest a stored payload's centre of mass may be from the sensor [m] (the longest tool).
MAX_PAYLOAD_COM = 0.5
#: Bytes one value takes in the CSV log ("%.9g" and a comma), for the estimate.
CSV_BYTES_PER_VALUE = 14


def part_frame(config: Config) -> np.ndarray:
    """Return ``T_world_part`` (4x4): the part origin, turned by ``workpiece.yaw`` about z."""
    yaw = config["workpiece.yaw"]
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))
    T[:3, 3] = (config["workpiece.x"], config["workpiece.y"], config["workpiece.z"])
    return T


def workpiece_from(config: Config) -> Workpiece:
    """Return the nominal and actual surfaces the settings describe.

    The nominal surface is the registered ``surface.kind``; the paper's deviations
    (``surface.deviation``) lay a rising or wavy real part under a planned flat one; a
    registration error (``surface.offset``, ``surface.tilt``) moves the real part.
    """
    T = part_frame(config)
    entry = SURFACES.get(config["surface.kind"])
    deviation = config["surface.deviation"]
    if deviation != "none" and not entry.deviates:
        raise InvalidParameter(
            "surface.deviation",
            deviation,
            f"'none' for a {entry.name} (the paper's slope and sine deviate from a plane)",
        )
    if deviation == "none":
        workpiece = Workpiece.exact(entry.builder(config, T))
    else:
        workpiece = Workpiece.paper_case(
            deviation,
            config["path.feed"],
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


def plan_path(config: Config, workpiece: Workpiece):
    """Return the polishing path the settings describe, on the nominal surface."""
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
    """Return a fresh force controller of ``controller.kind`` for the settings."""
    return build_controller(config["controller.kind"], config, config["sim.dt"])


def stiffness_range(config: Config) -> tuple[float, float]:
    """Return the smallest and largest contact stiffness [N/m] the run can meet."""
    k0, amp = config["env.stiffness"], config["env.stiffness_amplitude"]
    k_max = k0 + amp
    if config["env.hard_spot_factor"] > 1.0:
        k_max *= config["env.hard_spot_factor"]
    return max(k0 - amp, 1.0), k_max


def check_scenario_stability(config: Config) -> None:
    """Raise :class:`UnstableSettings` if the force loop is unstable over the stiffness range.

    Runs the chosen controller's own stability check (AC and TD+AC as the admittance loop
    alone, AAC with its adaptation); the message names the setting at fault and its nearest
    stable value, the settings the user changed first.
    """
    kind = config["controller.kind"]
    changed = [k for k, source in config.sources.items() if source == "--set"]
    try:
        check_controller(kind, config, config["sim.dt"], stiffness_range(config), changed)
    except UnstableSettings as error:
        raise UnstableSettings(
            f"{kind}: {error} (pass --allow-unstable to run it anyway)"
        ) from None


#: Joints the log's size is estimated for before the robot is loaded (the FR5's six).
ESTIMATE_JOINTS = 6
#: A control period finer than this is taken as what makes a long run long [s] (the finest
#: shipped scenario runs at 0.1 ms).
FINE_PERIOD = 1e-4


def estimate(config: Config, path) -> Estimate:
    """Return what the run of ``path`` will cost (ticks, seconds, bytes), from settings alone."""
    dt, ticks = config["sim.dt"], len(path)
    rows = -(-ticks // config["log.every"])
    row_bytes = log_bytes_per_row(log_channels(ESTIMATE_JOINTS))
    disk = rows * row_bytes
    if config["log.csv"]:
        disk += rows * (row_bytes // 8) * CSV_BYTES_PER_VALUE
    memory = min(rows, MEMORY_TICKS) * row_bytes
    dwell, total = config["path.dwell"], path.duration
    if dt < FINE_PERIOD:
        cause = f"sim.dt = {dt:g} s"
    elif dwell >= 0.5 * total:
        cause = f"path.dwell = {dwell:g} s (of a {total:.6g} s path)"
    else:
        cause = (
            f"a {total:.4g} s path (path.length, path.width / path.stepover, path.feed) at "
            f"sim.dt = {dt:g} s"
        )
    tick = ARM_TICK_SECONDS + PLANTS.get(config["plant.kind"]).extra_tick_seconds(config)
    return Estimate("polish", ticks, ticks * tick, disk, memory, cause)


def validate(
    config: Config,
    allow_unstable: bool = False,
    force: bool = False,
    out: str | Path | None = None,
) -> tuple[Workpiece, object, list[str]]:
    """Check the settings together, before any robot is built.

    Cross-setting checks the schema cannot make one key at a time: a lag servo has a time
    constant, the plant's own check passes (the FR5 needs the supervisor and a ServoJ
    period), the force loop is stable (unless
    ``allow_unstable``), the safety limits agree with the set force, the run is not far
    larger than meant (:func:`estimate`; unless ``force``), delays and the steady window fit
    the run, and every waypoint of the path lies in the workspace box (the first one outside
    is named with its tick, time and position).

    Returns:
        ``(workpiece, path, warnings)``: the warnings name settings that have no effect
        or a doubtful one (the run goes on; print them).

    Raises:
        InvalidParameter: a setting, or a combination, is not allowed.
        ConfigError: the run is too large (see :func:`~.resources.check_estimate`).
        UnstableSettings: the force loop is unstable for the scenario's stiffness range.
    """
    if config["ik.solver"] == "auto":
        raise InvalidParameter("ik.solver", "auto", "an installed QP backend name")
    if config["servo.kind"] == "lag" and config["servo.tau"] <= 0.0:
        raise InvalidParameter("servo.tau", config["servo.tau"], "> 0 [s] for a lag servo")
    low, high = config["estimation.stiffness_min"], config["estimation.stiffness_max"]
    if high <= low:
        raise InvalidParameter(
            "estimation.stiffness_max", high, f"> estimation.stiffness_min = {low:g} [N/m]"
        )
    first = config["estimation.stiffness_initial"]
    if not low <= first <= high:
        raise InvalidParameter(
            "estimation.stiffness_initial",
            first,
            f"in [estimation.stiffness_min, estimation.stiffness_max] = [{low:g}, {high:g}] [N/m]",
        )
    if config["path.kind"] == "raster" and config["path.stepover"] > config["path.width"]:
        raise InvalidParameter(
            "path.stepover",
            config["path.stepover"],
            f"<= path.width = {config['path.width']:g} [m]",
        )
    _check_payload(config)
    warnings = _check_safety(config) + _check_plant(config)
    if not allow_unstable:
        check_scenario_stability(config)
    safety = safety_settings(config)
    workpiece = workpiece_from(config)
    path = plan_path(config, workpiece)
    check_estimate(estimate(config, path), force, out)
    _check_timing(config, path)
    if config["safety.enabled"]:
        for window in path.windows(orient=False):
            outside = np.flatnonzero(safety.outside(window.p_world))
            if outside.size:
                k = int(outside[0])
                raise InvalidParameter(
                    "path",
                    np.round(window.p_world[k], 4).tolist(),
                    f"waypoints inside the workspace box {list(safety.workspace_min)} .. "
                    f"{list(safety.workspace_max)} m (safety.workspace_*)",
                    f"first waypoint outside: tick {window.start + k}, t = {window.t[k]:.3f} s",
                )
    return workpiece, path, warnings + _doubtful(config) + unused_settings(config)


def _doubtful(config: Config) -> list[str]:
    """Warnings about settings that do something, but hardly what was meant."""
    warnings = []
    reach = config["path.length"] + config["path.lead_in"] + config["path.lead_out"]
    factor, s = config["env.hard_spot_factor"], config["env.hard_spot_s"]
    if factor != 1.0 and s - config["env.hard_spot_radius"] > reach:
        warnings.append(
            f"env.hard_spot_s = {s:g} m puts the hard spot beyond the first pass "
            f"({reach:g} m long): the tool never meets it"
        )
    return warnings


def _check_payload(config: Config) -> None:
    """Refuse a stored payload calibration that is not one."""
    if config["payload.compensation"] != "stored":
        return
    com = config["payload.com"]
    if len(com) != 3 or max(abs(c) for c in com) > MAX_PAYLOAD_COM:
        raise InvalidParameter(
            "payload.com",
            list(com),
            f"3 values [m], each within +-{MAX_PAYLOAD_COM:g} m (the centre of mass in the "
            "sensor frame) for payload.compensation = 'stored'",
        )


def _check_safety(config: Config) -> list[str]:
    """Refuse safety limits that contradict the set force; return doubtful ones as warnings."""
    force = config["setpoint.force"]
    if not config["safety.enabled"]:
        return []
    if config["safety.force_limit"] and config["safety.force_limit"] <= force:
        raise InvalidParameter(
            "safety.force_limit",
            config["safety.force_limit"],
            f"> setpoint.force = {force:g} [N] (or 0 for the default)",
        )
    sensor_range = config["safety.sensor_range"]
    if force >= sensor_range:
        raise InvalidParameter(
            "setpoint.force",
            force,
            f"< safety.sensor_range = {sensor_range:g} [N] (the sensor cannot read the force "
            "asked for); raise safety.sensor_range if the sensor's range is larger",
        )
    landing = LANDING_FRACTION * force
    if config["safety.contact_force"] >= landing:
        raise InvalidParameter(
            "safety.contact_force",
            config["safety.contact_force"],
            f"< {landing:g} [N], half the set force setpoint.force = {force:g} N (the contact "
            "threshold must be below the force the landing presses to)",
        )
    stale, dt = config["safety.stale_time"], config["sim.dt"]
    if stale and stale < 2.0 * dt:
        raise InvalidParameter(
            "safety.stale_time",
            stale,
            f">= {2.0 * dt:g} [s], two ticks of sim.dt (or 0 for no check): a shorter time "
            "cannot tell a frozen sensor from a steady force",
        )
    warnings = []
    limit = config["safety.force_limit"] or FORCE_LIMIT_RATIO * force
    if limit > sensor_range:
        warnings.append(
            f"the force limit {limit:g} N is above safety.sensor_range = {sensor_range:g} N: "
            "a reading beyond the range for two ticks trips it at the range"
        )
    return warnings


def _check_plant(config: Config) -> list[str]:
    """The chosen plant's own check of the settings, and what wall-clock pacing needs."""
    entry = PLANTS.get(config["plant.kind"])
    warnings = list(entry.check(config)) if entry.check is not None else []
    if config["realtime.priority"]:
        from ..realtime import check_priority

        check_priority(config["realtime.priority"])
    if config["realtime.enabled"] and not config["safety.enabled"]:
        raise InvalidParameter(
            "safety.enabled",
            False,
            "true with realtime.enabled = true (the watchdog stops a run through the supervisor)",
        )
    return warnings


def _check_timing(config: Config, path) -> None:
    """Refuse delays longer than the run and a steady window longer than the pressing."""
    dt, duration = config["sim.dt"], path.duration
    for key in ("sensor.delay_ticks", "servo.delay_ticks"):
        delay = config[key] * dt
        if delay >= duration:
            raise InvalidParameter(
                key,
                config[key],
                f"fewer ticks than the run: a delay of {delay:g} s at sim.dt = {dt:g} s is "
                f"longer than the whole {duration:.4g} s path",
            )
    pressing = path.ticks_in(*FORCE_METRIC_PHASES) * dt
    if config["sim.steady_window"] > pressing:
        raise InvalidParameter(
            "sim.steady_window",
            config["sim.steady_window"],
            f"<= {pressing:.4g} [s], the length of this path's pressing phases (first "
            "touch to the end of the last pass), over whose end the band and RMS are taken",
        )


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
