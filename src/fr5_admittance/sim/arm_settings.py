"""The settings of a whole-arm polishing scenario (``fr5-admittance polish``).

Every key a scenario TOML file or ``--set`` may use is declared here once, with its default,
unit and check. Shipped scenarios live in ``fr5_admittance/scenarios/*.toml``; defaults are
the paper's Section V.A values on the FR5 (see each setting's doc for the source).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import fields
from typing import Any

from ..config import Schema, allows, setting
from ..control.registry import (
    controller_kinds,
    controller_settings,
    kind_settings,
    parse_kind,
)
from ..errors import ConfigError, InvalidParameter
from ..estimation import ESTIMATION_SETTINGS
from ..plants.registry import PLANTS, plant_settings
from ..settings import (
    CONTACT,
    LOG,
    MOTION,
    SENSOR,
    SERVO,
    SETPOINT,
    SIM,
    fraction_check,
    non_negative_check,
    positive_check,
    range_check,
)
from ..stack import supervisor as _safety
from ..stack.tilt import DEFAULT_MAX_ANGLE, DEFAULT_MAX_RATE
from ..world.registry import SURFACES, surface_settings

__all__ = [
    "DEVIATIONS",
    "NO_EFFECT",
    "PATH_KINDS",
    "PAYLOAD_MODES",
    "POLISH_SCHEMA",
    "payload_mode",
    "safety_settings",
    "unused_settings",
]

#: How the real part differs from the planned plane (the paper's 1-D cases, in space).
DEVIATIONS = ("none", "slope", "sine")
#: Path shapes.
PATH_KINDS = ("line", "raster")
#: How the stack takes the tool's weight off the readings.
PAYLOAD_MODES = ("auto", "identify", "stored", "off")


_positive, _non_negative, _fraction = positive_check, non_negative_check, fraction_check
#: The physical ranges of the arm's settings: beyond them a value cannot mean a polishing run
#: on a 922 mm-reach arm (and would plan or allocate without end).
_LENGTH = range_check(0.0, 5.0, low_open=True)  # [m] a pass, a patch, a radius
_SHORT_LENGTH = range_check(0.0, 1.0)  # [m] approach, lead-in/out, retract
_SPEED = range_check(0.0, 2.0, low_open=True)  # [m/s]
_s = setting


def _registered(names, what: str):
    @allows(f"a registered {what} (listed by --help)")
    def check(key: str, value: Any, unit: str) -> Any:
        known = names()
        if value not in known:
            same_case = [k for k in known if str(k).lower() == str(value).lower()]
            close = same_case or difflib.get_close_matches(str(value), list(known), n=1)
            hint = f"did you mean {close[0]!r}?" if close else ""
            raise InvalidParameter(key, value, f"a registered {what}: " + ", ".join(known), hint)
        return value

    return check


@allows("a whole number in [0, 99]")
def _priority(key: str, value: Any, unit: str) -> int:
    if not 0 <= value <= 99:
        raise InvalidParameter(key, value, "a whole number in [0, 99] (0: normal scheduling)")
    return value


_registered_kind = _registered(controller_kinds, "controller")


@allows(
    "a registered controller, TD+ in front of one, registered wrappers after (listed by --help)"
)
def _controller_kind(key: str, value: Any, unit: str) -> Any:
    if "+" in str(value).removeprefix("TD+"):
        try:
            parse_kind(value)
        except ConfigError as error:
            raise InvalidParameter(key, value, str(error).split("expected ", 1)[-1]) from None
        return value
    return _registered_kind(key, value, unit)


_surface_kind = _registered(SURFACES.names, "surface")
_plant_kind = _registered(PLANTS.names, "plant")


POLISH_SCHEMA = Schema(
    [
        *SIM,
        *LOG,
        *SETPOINT,
        *CONTACT,
        *MOTION,
        *SENSOR,
        *SERVO,
        # --- robot --------------------------------------------------------------------------
        _s("robot.name", "fr5", "", "'fr5', a URDF path or an example-robot-data name", kind="str"),
        _s(
            "robot.tool_offset",
            0.18,
            "m",
            "tool tip distance from the flange along its z",
            range_check(0.0, 0.5, low_open=True, high_open=True),
        ),
        _s(
            "robot.tool_mass",
            1.2,
            "kg",
            "mass of sensor, spindle and pad (the FR5 carries 5 kg)",
            range_check(0.0, 5.0),
        ),
        _s(
            "robot.tool_parent",
            "",
            "",
            "frame the tool is mounted on; '' = the arm's flange (FR5 'flange', UR 'tool0', "
            "Panda 'panda_link8', else the last frame of the arm)",
            kind="str",
        ),
        _s(
            "robot.home",
            (),
            "rad",
            "start configuration of the IK that finds the first pose, one value per arm joint; "
            "[] = the robot's own (FR5: tool down in front; others: mid-range)",
            kind="floats",
        ),
        # --- the tool's weight on the sensor (stack/payload.py) -----------------------------
        _s(
            "payload.compensation",
            "auto",
            "",
            "take the tool's weight off the F/T readings: 'identify' it from static poses "
            "before the run, use the 'stored' payload.mass and payload.com, 'off', or 'auto' "
            "(identify when the plant's reading includes the weight and the plant may be "
            "moved to, else off; the real arm: use 'stored')",
            kind="str",
            choices=PAYLOAD_MODES,
        ),
        _s(
            "payload.mass",
            0.0,
            "kg",
            "stored calibration: the tool's mass below the sensor",
            range_check(0.0, 5.0),
        ),
        _s(
            "payload.com",
            (),
            "m",
            "stored calibration: the tool's centre of mass in the sensor frame, 3 values",
            kind="floats",
        ),
        _s(
            "payload.inertia",
            False,
            "",
            "with the weight, take the tool's inertia off the readings: its mass times the "
            "acceleration of its centre of mass (the measured joints' second difference), "
            "delayed and low-passed like the reading (sensor.delay_ticks, sensor.cutoff_hz); "
            "off by default: at a long control period (8 ms) the estimate lags the reading's "
            "own average, the compensated force leads the true one where the acceleration "
            "changes fast (a stepped landing), and the force limit's look-ahead reads that "
            "as a rising force",
            kind="bool",
        ),
        _s(
            "payload.contact_inertia",
            True,
            "",
            "take the tool's inertia (as payload.inertia computes it) off the force the "
            "supervisor judges the contact by: the touch-down, the soft landing's end and "
            "contact loss, even when payload.inertia leaves it in the controller's force; the "
            "tool accelerated in the air is then no touch (with the weight only, measured on "
            "MuJoCo's freeform approach: up to 1.3 N in the air, 0.16 N with it taken off)",
            kind="bool",
        ),
        _s(
            "payload.tilt",
            0.6,
            "rad",
            "wrist tilt of the identification's static poses",
            range_check(0.1, 1.5),
        ),
        _s(
            "payload.lift",
            0.1,
            "m",
            "the identification's poses are this far back along the tool axis from the "
            "path's first point",
            range_check(0.02, 0.5),
        ),
        _s(
            "payload.hold",
            0.5,
            "s",
            "time at rest at each static pose (its second half is averaged)",
            range_check(0.02, 10.0),
        ),
        # --- force controller (its own settings come from the controller registry) -------
        _s(
            "controller.kind",
            "TD+AAC",
            "",
            "force controller: any registered kind, or TD+ in front of one",
            _controller_kind,
            kind="str",
        ),
        # --- contact ------------------------------------------------------------------------
        _s("env.friction", 0.0, "", "Coulomb friction coefficient", range_check(0.0, 10.0)),
        _s(
            "env.hard_spot_factor",
            1.0,
            "",
            "stiffness factor inside the hard spot (1 = none)",
            range_check(0.0, 1e6, low_open=True),
        ),
        _s("env.hard_spot_radius", 0.02, "m", "radius of the hard spot", _LENGTH),
        _s(
            "env.hard_spot_s",
            0.1,
            "m",
            "distance of the hard spot along the first pass",
            range_check(0.0, 5.0),
        ),
        # --- workpiece ----------------------------------------------------------------------
        _s("workpiece.x", 0.45, "m", "part origin in the robot base frame (first pass start)"),
        _s("workpiece.y", -0.25, "m", "part origin y"),
        _s("workpiece.z", 0.2, "m", "part origin z (the nominal surface height there)"),
        _s(
            "workpiece.yaw",
            1.5707963267948966,
            "rad",
            "rotation of the part about world z; passes run along the part's x",
        ),
        _s(
            "surface.kind",
            "plane",
            "",
            "nominal surface the path is planned on: any registered surface",
            _surface_kind,
            kind="str",
        ),
        _s(
            "surface.deviation",
            "none",
            "",
            "how the real part differs from the planned "
            "plane: the paper's slope or sine, laid out along the first pass",
            kind="str",
            choices=DEVIATIONS,
        ),
        _s(
            "surface.offset",
            0.0,
            "m",
            "registration error: real part higher (+) or lower (-) than planned, along its normal",
            range_check(-1.0, 1.0),
        ),
        _s(
            "surface.tilt",
            0.0,
            "rad",
            "registration error: tilt of the real part about its y axis",
            range_check(-math.pi, math.pi),
        ),
        # --- path ---------------------------------------------------------------------------
        _s(
            "path.kind",
            "line",
            "",
            "one straight pass or a zig-zag raster",
            kind="str",
            choices=PATH_KINDS,
        ),
        _s("path.length", 0.5, "m", "length of each pass", _LENGTH),
        _s("path.width", 0.1, "m", "raster patch width across the passes", _LENGTH),
        _s("path.stepover", 0.02, "m", "raster distance between passes", range_check(1e-4, 5.0)),
        _s("path.feed", 0.04, "m/s", "feed speed along the passes", range_check(1e-4, 2.0)),
        _s(
            "path.approach_height",
            0.0,
            "m",
            "approach from and retract to this height above the surface; 0 = start at rest "
            "touching the part, no retract (the paper)",
            _SHORT_LENGTH,
        ),
        _s(
            "path.dwell",
            0.0,
            "s",
            "time at the first point while the force builds up",
            _non_negative,
        ),
        _s("path.lead_in", 0.0, "m", "lead-in length before the first pass", _SHORT_LENGTH),
        _s("path.lead_out", 0.0, "m", "lead-out length after the last pass", _SHORT_LENGTH),
        _s("path.max_accel", 0.5, "m/s^2", "feed acceleration limit", range_check(1e-3, 100.0)),
        # --- plant ---------------------------------------------------------------------
        _s(
            "plant.kind",
            "kinematic",
            "",
            "what the stack drives: any registered plant",
            _plant_kind,
            kind="str",
        ),
        # --- wall-clock pacing (realtime.py) ---------------------------------------------------
        _s(
            "realtime.enabled",
            False,
            "",
            "pace the run in wall-clock time at sim.dt; a plant that needs it (fr5) always is",
            kind="bool",
        ),
        _s(
            "realtime.max_lateness",
            0.0,
            "s",
            "watchdog: a command later than this is a safe stop (deadline_missed); 0 = one "
            "control period",
            range_check(0.0, 1.0),
        ),
        _s(
            "realtime.priority",
            0,
            "",
            "run the paced loop under the real-time scheduler (Linux SCHED_FIFO) at this "
            "priority, 1 to 99, as on a robot PC (needs the right to); 0 = normal scheduling",
            _priority,
            kind="int",
        ),
        # --- IK -----------------------------------------------------------------------------
        _s("ik.solver", "osqp", "", "QP backend (any installed qpsolvers backend)", kind="str"),
        _s(
            "ik.fallback",
            "auto",
            "",
            "second backend tried when the first fails; 'auto' = the first installed of daqp, "
            "proxqp, quadprog, osqp other than ik.solver; '' = none",
            kind="str",
        ),
        _s(
            "ik.position_margin",
            0.02,
            "rad",
            "keep joints this far inside their limits",
            range_check(0.0, 1.0),
        ),
        _s("ik.velocity_scale", 1.0, "", "fraction of the joint velocity limits usable", _fraction),
        _s(
            "ik.acceleration_limit",
            0.0,
            "rad/s^2",
            "joint acceleration limit; 0 = none",
            range_check(0.0, 1e6),
        ),
        _s(
            "ik.posture_cost",
            1e-3,
            "",
            "weight of the posture task (keeps the elbow near home)",
            range_check(0.0, 1e6),
        ),
        # --- online estimation and orientation compliance (the stack) ---------------------
        *ESTIMATION_SETTINGS,
        _s(
            "orientation.enabled",
            False,
            "",
            "orientation compliance: the tool axis follows the estimated surface normal",
            kind="bool",
        ),
        _s(
            "orientation.max_angle",
            DEFAULT_MAX_ANGLE,
            "rad",
            "orientation compliance: largest tilt from the planned orientation",
            range_check(0.0, math.pi / 2.0, low_open=True),
        ),
        _s(
            "orientation.max_rate",
            DEFAULT_MAX_RATE,
            "rad/s",
            "orientation compliance: largest tilt rate",
            range_check(0.0, 10.0, low_open=True),
        ),
        # --- safety supervisor (stack/supervisor.py) -------------------------------------------
        _s("safety.enabled", True, "", "run the safety supervisor", kind="bool"),
        _s(
            "safety.force_limit",
            0.0,
            "N",
            "abort and retract above this force; 0 = FORCE_LIMIT_RATIO (2) x setpoint",
            _non_negative,
        ),
        _s(
            "safety.sensor_range",
            _safety.SENSOR_RANGE,
            "N",
            "readings beyond this force are faults (held), or an over-force if they last",
            range_check(0.0, 1e5, low_open=True),
        ),
        _s(
            "safety.stale_time",
            _safety.STALE_TIME,
            "s",
            "identical non-zero readings this long are a frozen sensor; 0 = no check",
            _non_negative,
        ),
        _s(
            "safety.sensor_timeout",
            _safety.SENSOR_TIMEOUT,
            "s",
            "abort and retract after this long without a good reading",
            _positive,
        ),
        _s(
            "safety.max_correction",
            _safety.MAX_CORRECTION,
            "m",
            "clamp of the admittance correction along the normal",
            range_check(0.0, 1.0, low_open=True),
        ),
        _s(
            "safety.tool_speed",
            _safety.TOOL_SPEED,
            "m/s",
            "tool speed limit per world axis, a QP constraint; 0 = none",
            range_check(0.0, 10.0),
        ),
        _s(
            "safety.contact_force",
            _safety.CONTACT_FORCE,
            "N",
            "below this force the tool is out of contact",
            _positive,
        ),
        _s(
            "safety.contact_loss_time",
            _safety.CONTACT_LOSS_TIME,
            "s",
            "out of contact this long while pressing = contact loss",
            _positive,
        ),
        _s(
            "safety.approach_speed",
            _safety.APPROACH_SPEED,
            "m/s",
            "speed toward the part after contact loss",
            range_check(0.0, 1.0, low_open=True),
        ),
        _s(
            "safety.retract_speed",
            _safety.RETRACT_SPEED,
            "m/s",
            "retract speed after an abort",
            range_check(0.0, 1.0, low_open=True),
        ),
        _s(
            "safety.retract_distance",
            _safety.RETRACT_DISTANCE,
            "m",
            "retract distance after an abort",
            range_check(0.0, 1.0, low_open=True),
        ),
        _s(
            "safety.tracking_limit",
            _safety.TRACKING_LIMIT,
            "m",
            "IK lag behind the commanded tool position that means unreachable",
            _positive,
        ),
        _s(
            "safety.reaction_time",
            _safety.REACTION_TIME,
            "s",
            "look-ahead of the force limit along the force's rise; 0 = the arm's own "
            "reaction (servo delay and lag, sensor delay and filter, one tick)",
            _non_negative,
        ),
        _s("safety.workspace_x_min", _safety.WORKSPACE_MIN[0], "m", "workspace box, lower x"),
        _s("safety.workspace_x_max", _safety.WORKSPACE_MAX[0], "m", "workspace box, upper x"),
        _s("safety.workspace_y_min", _safety.WORKSPACE_MIN[1], "m", "workspace box, lower y"),
        _s("safety.workspace_y_max", _safety.WORKSPACE_MAX[1], "m", "workspace box, upper y"),
        _s("safety.workspace_z_min", _safety.WORKSPACE_MIN[2], "m", "workspace box, lower z"),
        _s("safety.workspace_z_max", _safety.WORKSPACE_MAX[2], "m", "workspace box, upper z"),
    ],
    providers=(controller_settings, surface_settings, plant_settings),
    other=lambda: (
        _paper_schema(),
        "a setting of the 1-D reproduction: fr5-admittance paper takes it",
    ),
)


def _paper_schema() -> Schema:
    from ..paper.settings import PAPER_SCHEMA

    return PAPER_SCHEMA


def safety_settings(config: Any) -> _safety.SafetySettings:
    """Return the checked :class:`~fr5_admittance.stack.supervisor.SafetySettings` of a config."""
    names = [f.name for f in fields(_safety.SafetySettings) if not f.name.startswith("workspace")]
    return _safety.SafetySettings(
        **{name: config[f"safety.{name}"] for name in names},
        workspace_min=tuple(config[f"safety.workspace_{a}_min"] for a in "xyz"),
        workspace_max=tuple(config[f"safety.workspace_{a}_max"] for a in "xyz"),
    )


def _uses(c: Any, key: str) -> bool:
    """True if the chosen controller (its wrappers, and its TD for ``TD+``) reads ``key``."""
    return any(s.key == key for s in kind_settings(c["controller.kind"]))


#: Settings that do nothing under some other settings: ``(keys, applies(config), why(config))``.
#: A key the user sets with ``--set`` while ``applies`` is false gets a warning (the run
#: goes on: the setting is simply unused). The controllers' settings are judged by the chosen
#: controller's own list (see :func:`unused_settings`).
NO_EFFECT: tuple[tuple[tuple[str, ...], Any, Any], ...] = (
    (
        ("controller.sigma",),
        lambda c: not (_uses(c, "controller.ki") and c["controller.ki"]),
        lambda c: f"controller.ki = {c['controller.ki']:g} 1/s is set and takes its place",
    ),
    (("servo.tau",), lambda c: c["servo.kind"] == "lag", lambda c: "servo.kind is 'ideal'"),
    (
        ("payload.mass", "payload.com"),
        lambda c: c["payload.compensation"] == "stored",
        lambda c: f"payload.compensation is {c['payload.compensation']!r}, not 'stored'",
    ),
    (
        ("payload.tilt", "payload.lift", "payload.hold"),
        lambda c: payload_mode(c) == "identify",
        lambda c: _no_identification(c),
    ),
    (
        ("orientation.max_angle", "orientation.max_rate"),
        lambda c: c["orientation.enabled"],
        lambda c: "orientation.enabled is false",
    ),
    (
        ("path.width", "path.stepover"),
        lambda c: c["path.kind"] == "raster",
        lambda c: "path.kind is 'line'",
    ),
    (
        ("surface.slope_rate",),
        lambda c: c["surface.deviation"] == "slope",
        lambda c: f"surface.deviation is {c['surface.deviation']!r}",
    ),
    (
        ("surface.sine_amplitude", "surface.sine_period"),
        lambda c: c["surface.deviation"] == "sine",
        lambda c: f"surface.deviation is {c['surface.deviation']!r}",
    ),
    (
        ("env.hard_spot_radius", "env.hard_spot_s"),
        lambda c: c["env.hard_spot_factor"] != 1.0,
        lambda c: "env.hard_spot_factor is 1 (no hard spot)",
    ),
    (
        ("env.stiffness_period",),
        lambda c: c["env.stiffness_amplitude"] > 0.0,
        lambda c: "env.stiffness_amplitude is 0",
    ),
)


def unused_settings(config: Any) -> list[str]:
    """Return a warning for each ``--set`` key that has no effect with the other settings."""
    warnings = []
    given = {k for k, source in config.sources.items() if source == "--set"}
    kind, surface = config["controller.kind"], config["surface.kind"]
    controllers = {s.key for s in controller_settings()}
    surfaces = {s.key for s in surface_settings()}
    surface_reads = {s.key for s in SURFACES.get(surface).settings}
    plants = {s.key for s in plant_settings()}
    plant_reads = {s.key for s in PLANTS.get(config["plant.kind"]).settings}
    for key in sorted(given):
        if key in plants and key not in plant_reads:
            warnings.append(
                f"--set {key}={config[key]!r} has no effect: plant.kind "
                f"{config['plant.kind']!r} does not read it"
            )
        if key in controllers and not _uses(config, key):
            why = "has no TD" if key.startswith("td.") else "does not read it"
            warnings.append(
                f"--set {key}={config[key]!r} has no effect: controller.kind {kind!r} {why}"
            )
        elif key in surfaces and key not in surface_reads:
            warnings.append(
                f"--set {key}={config[key]!r} has no effect: surface.kind {surface!r} does "
                "not read it"
            )
    for keys, applies, why in NO_EFFECT:
        if applies(config):
            continue
        for key in keys:
            if key in given:
                warnings.append(f"--set {key}={config[key]!r} has no effect: {why(config)}")
    if config["safety.enabled"]:
        return warnings
    for key in sorted(given):
        if key.startswith("safety.") and key != "safety.enabled":
            warnings.append(f"--set {key}={config[key]!r} has no effect: safety.enabled is false")
    return warnings


def payload_mode(config: Any) -> str:
    """How the run takes the tool's weight off: ``"identify"``, ``"stored"`` or ``"off"``.

    ``"auto"`` identifies when the plant's reading includes the tool's weight (its registry
    entry says so: the MuJoCo plant's always does, the kinematic plant's with
    ``sensor.tool_weight``) and the plant may be moved through the identification's poses
    before the run; it is off otherwise (the real arm: its sensor is zeroed at the start
    pose, which takes the weight off at that orientation; ``stored`` takes it off at every
    orientation).
    """
    mode = config["payload.compensation"]
    if mode != "auto":
        return mode
    entry = PLANTS.get(config["plant.kind"])
    return "identify" if entry.weighs_tool(config) and entry.identifies_payload else "off"


def _no_identification(config: Any) -> str:
    """Why the identification's settings have no effect (``payload_mode`` is not identify)."""
    mode = config["payload.compensation"]
    if mode != "auto":
        return f"payload.compensation is {mode!r}"
    entry = PLANTS.get(config["plant.kind"])
    if not entry.weighs_tool(config):
        return "payload.compensation is 'auto' and the plant's reading has no tool weight"
    return f"payload.compensation is 'auto' and plant.kind {entry.name!r} is not moved to identify"
