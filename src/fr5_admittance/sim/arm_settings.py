"""The settings of a whole-arm polishing scenario (``fr5-admittance polish``).

Every key a scenario TOML file or ``--set`` may use is declared here once, with its default,
unit and check. Shipped scenarios live in ``fr5_admittance/scenarios/*.toml``; defaults are
the paper's Section V.A values on the FR5 (see each setting's doc for the source).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from .._checks import count, in_range, non_negative, positive
from ..config import Schema, Setting
from ..control import CONTROLLER_KINDS
from ..control.td import R0_UNITS
from ..errors import InvalidParameter
from . import safety as _safety

__all__ = [
    "DEVIATIONS",
    "NO_EFFECT",
    "PATH_KINDS",
    "POLISH_SCHEMA",
    "SURFACE_KINDS",
    "safety_settings",
    "unused_settings",
]

#: Nominal surface shapes a scenario can plan on.
SURFACE_KINDS = ("plane", "cylinder")
#: How the real part differs from the planned plane (the paper's 1-D cases, in space).
DEVIATIONS = ("none", "slope", "sine")
#: Path shapes.
PATH_KINDS = ("line", "raster")


def _count(key: str, value: Any, unit: str) -> Any:
    return int(non_negative(key, value, unit))


def _at_least_one(key: str, value: Any, unit: str) -> Any:
    return count(key, value, 1)


#: Largest noise seed (numpy's generators take any non-negative integer; 32 bits is plenty).
MAX_SEED = 2**32 - 1


def _seed(key: str, value: Any, unit: str) -> Any:
    if not 0 <= value <= MAX_SEED:
        raise InvalidParameter(key, value, f"an integer in [0, {MAX_SEED}]")
    return value


def _fraction(key: str, value: Any, unit: str) -> Any:
    return in_range(key, value, 0.0, 1.0, unit, low_open=True)


_positive, _non_negative = positive, non_negative


def _s(key, default, unit="", doc="", check=None, kind="float", choices=()):
    """Declare one setting; ``check(key, value, unit)`` is given the setting's unit."""
    bound = None if check is None else (lambda k, v: check(k, v, unit))
    return Setting(key, default, kind, unit, doc, bound, tuple(choices))


POLISH_SCHEMA = Schema(
    [
        # --- loop ---------------------------------------------------------------------------
        _s("sim.dt", 0.001, "s", "control period (1 ms; the FR5's ServoJ is 8 ms)", _positive),
        _s(
            "sim.steady_window",
            5.0,
            "s",
            "final window of the polishing phase for the steady-state band and RMS",
            _positive,
        ),
        _s("sim.seed", 0, "", "seed of the sensor noise, in [0, 2^32 - 1]", _seed, kind="int"),
        # --- log ----------------------------------------------------------------------------
        _s(
            "log.every",
            1,
            "ticks",
            "keep one tick in this many in the log (the metrics still see every tick)",
            _at_least_one,
            kind="int",
        ),
        _s("log.csv", True, "", "also write the log as CSV (log.csv)", kind="bool"),
        # --- robot --------------------------------------------------------------------------
        _s("robot.name", "fr5", "", "'fr5', a URDF path or an example-robot-data name", kind="str"),
        _s(
            "robot.tool_offset",
            0.18,
            "m",
            "tool tip distance from the flange along its z",
            _positive,
        ),
        _s("robot.tool_mass", 1.2, "kg", "mass of sensor, spindle and pad", _non_negative),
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
        # --- force controller ---------------------------------------------------------------
        _s(
            "controller.kind",
            "TD+AAC",
            "",
            "force controller",
            kind="str",
            choices=CONTROLLER_KINDS,
        ),
        _s("controller.m", 1.0, "kg", "virtual mass (paper V.A)", _positive),
        _s("controller.b", 125.0, "N s/m", "virtual damping (paper V.A)", _positive),
        _s("controller.k", 0.0, "N/m", "virtual stiffness (paper V.A: 0)", _non_negative),
        _s("controller.sigma", 0.002, "", "AAC adaptation rate per tick (paper V.A)", _positive),
        _s("controller.ki", 0.0, "1/s", "AAC integral gain sigma/dt; 0 = use sigma", _non_negative),
        _s("td.r0", 500.0, "", "TD speed factor, in td.r0_unit", _positive),
        _s("td.r0_unit", "N/s^2", "", "unit of td.r0", kind="str", choices=R0_UNITS),
        _s("td.h0", 0.0, "s", "TD filter factor; 0 = the control period", _non_negative),
        _s("setpoint.force", 50.0, "N", "desired pressing force (paper V.A: 50 N)", _positive),
        # --- contact ------------------------------------------------------------------------
        _s("env.stiffness", 6000.0, "N/m", "mean contact stiffness (paper V.A)", _positive),
        _s(
            "env.stiffness_amplitude",
            200.0,
            "N/m",
            "its sinusoidal variation (paper V.A)",
            _non_negative,
        ),
        _s(
            "env.stiffness_period",
            8.0,
            "s",
            "period of the variation (paper: sin(pi t/4))",
            _positive,
        ),
        _s("env.damping", 0.0, "N s/m", "contact damping along the normal", _non_negative),
        _s("env.friction", 0.0, "", "Coulomb friction coefficient", _non_negative),
        _s(
            "env.hard_spot_factor",
            1.0,
            "",
            "stiffness factor inside the hard spot (1 = none)",
            _positive,
        ),
        _s("env.hard_spot_radius", 0.02, "m", "radius of the hard spot", _positive),
        _s(
            "env.hard_spot_s",
            0.1,
            "m",
            "distance of the hard spot along the first pass",
            _non_negative,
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
            "nominal surface the path is planned on",
            kind="str",
            choices=SURFACE_KINDS,
        ),
        _s(
            "surface.radius",
            0.3,
            "m",
            "radius of a cylinder surface (axis along part x)",
            _positive,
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
            "surface.slope_rate",
            0.01,
            "m/s",
            "rise rate under the tool at the feed speed (paper 1-D slope)",
        ),
        _s("surface.sine_amplitude", 0.01, "m", "sine amplitude (paper 1-D sine)", _non_negative),
        _s(
            "surface.sine_period",
            2.0,
            "s",
            "sine period under the tool at the feed speed",
            _positive,
        ),
        _s(
            "surface.offset",
            0.0,
            "m",
            "registration error: real part higher (+) or lower (-) than planned, along its normal",
        ),
        _s(
            "surface.tilt", 0.0, "rad", "registration error: tilt of the real part about its y axis"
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
        _s("path.length", 0.5, "m", "length of each pass", _positive),
        _s("path.width", 0.1, "m", "raster patch width across the passes", _positive),
        _s("path.stepover", 0.02, "m", "raster distance between passes", _positive),
        _s("path.feed", 0.04, "m/s", "feed speed along the passes", _positive),
        _s(
            "path.approach_height",
            0.0,
            "m",
            "approach from and retract to this height above the surface; 0 = start at rest "
            "touching the part, no retract (the paper)",
            _non_negative,
        ),
        _s(
            "path.dwell",
            0.0,
            "s",
            "time at the first point while the force builds up",
            _non_negative,
        ),
        _s("path.lead_in", 0.0, "m", "lead-in length before the first pass", _non_negative),
        _s("path.lead_out", 0.0, "m", "lead-out length after the last pass", _non_negative),
        _s("path.max_accel", 0.5, "m/s^2", "feed acceleration limit", _positive),
        # --- sensor and servo ---------------------------------------------------------------
        _s("sensor.noise_std", 0.0, "N", "white noise on each force axis", _non_negative),
        _s("sensor.bias", 0.0, "N", "constant bias on the force along the tool axis"),
        _s("sensor.delay_ticks", 0, "ticks", "transport delay of the readings", _count, kind="int"),
        _s("sensor.cutoff_hz", 0.0, "Hz", "first-order low-pass cut-off; 0 = none", _non_negative),
        _s("servo.kind", "ideal", "", "joint servo model", kind="str", choices=("ideal", "lag")),
        _s("servo.tau", 0.0, "s", "first-order lag time constant", _non_negative),
        _s(
            "servo.delay_ticks",
            0,
            "ticks",
            "transport delay of the joint command",
            _count,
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
            _non_negative,
        ),
        _s("ik.velocity_scale", 1.0, "", "fraction of the joint velocity limits usable", _fraction),
        _s(
            "ik.acceleration_limit",
            0.0,
            "rad/s^2",
            "joint acceleration limit; 0 = none",
            _non_negative,
        ),
        _s(
            "ik.posture_cost",
            1e-3,
            "",
            "weight of the posture task (keeps the elbow near home)",
            _non_negative,
        ),
        # --- safety supervisor (sim/safety.py) ----------------------------------------------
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
            "readings beyond this force are sensor faults (held, not used)",
            _positive,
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
            _positive,
        ),
        _s(
            "safety.tool_speed",
            _safety.TOOL_SPEED,
            "m/s",
            "tool speed limit per world axis, a QP constraint; 0 = none",
            _non_negative,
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
            _positive,
        ),
        _s(
            "safety.retract_speed",
            _safety.RETRACT_SPEED,
            "m/s",
            "retract speed after an abort",
            _positive,
        ),
        _s(
            "safety.retract_distance",
            _safety.RETRACT_DISTANCE,
            "m",
            "retract distance after an abort",
            _positive,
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
    ]
)


def safety_settings(config: Any) -> _safety.SafetySettings:
    """Return the checked :class:`~fr5_admittance.sim.safety.SafetySettings` of a config."""
    names = [f.name for f in fields(_safety.SafetySettings) if not f.name.startswith("workspace")]
    return _safety.SafetySettings(
        **{name: config[f"safety.{name}"] for name in names},
        workspace_min=tuple(config[f"safety.workspace_{a}_min"] for a in "xyz"),
        workspace_max=tuple(config[f"safety.workspace_{a}_max"] for a in "xyz"),
    )


def _has_td(c: Any) -> bool:
    return c["controller.kind"].startswith("TD+")


def _adapts(c: Any) -> bool:
    return "AAC" in c["controller.kind"]


#: Settings that do nothing under some other settings: ``(keys, applies(config), why(config))``.
#: A key the user sets with ``--set`` while ``applies`` is false gets a warning (the run
#: goes on: the setting is simply unused).
NO_EFFECT: tuple[tuple[tuple[str, ...], Any, Any], ...] = (
    (
        ("td.r0", "td.r0_unit", "td.h0"),
        _has_td,
        lambda c: f"controller.kind {c['controller.kind']!r} has no TD",
    ),
    (
        ("controller.sigma", "controller.ki"),
        _adapts,
        lambda c: f"controller.kind {c['controller.kind']!r} does not adapt",
    ),
    (
        ("controller.sigma",),
        lambda c: not c["controller.ki"],
        lambda c: f"controller.ki = {c['controller.ki']:g} 1/s is set and takes its place",
    ),
    (("servo.tau",), lambda c: c["servo.kind"] == "lag", lambda c: "servo.kind is 'ideal'"),
    (
        ("path.width", "path.stepover"),
        lambda c: c["path.kind"] == "raster",
        lambda c: "path.kind is 'line'",
    ),
    (
        ("surface.radius",),
        lambda c: c["surface.kind"] == "cylinder",
        lambda c: "surface.kind is 'plane'",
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
