"""The MuJoCo physics plant: the FR5's rigid-body dynamics under joint position servos.

``plant.kind = "mujoco"`` (or ``--plant mujoco``) drives :class:`~.plant.MujocoPlant`, built
from the scenario's settings by :func:`build_plant`. This module only registers the plant and
declares its settings: MuJoCo itself is imported when a MuJoCo plant is built (it comes in the
optional extra ``mujoco``), so listing plants or checking settings never needs it.
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Mapping
from typing import Any

from ..._checks import count
from ...config import allows, setting
from ...errors import ConfigError, InvalidParameter, UnstableSettings
from ...settings import range_check
from ..registry import register_plant

__all__ = [
    "MUJOCO_SETTINGS",
    "plant_options",
    "MujocoPlant",
    "MujocoSettings",
    "build_plant",
    "part_region",
    "physics_steps",
    "tick_seconds",
]

#: Margin of the part's geometry around the path's extent [m].
REGION_MARGIN = 0.05
#: Seconds one physics step of the FR5 model takes, at most, on a 2-core machine (measured
#: 40-90 us with the sprung tip in contact, on a shared 2-core VM), for run estimates.
STEP_SECONDS = 1e-4


@allows("a whole number in [0, 1000]")
def _substeps(key: str, value: Any, unit: str) -> int:
    value = count(key, value, 0)
    if value > 1000:
        raise InvalidParameter(key, value, "a whole number in [0, 1000]")
    return value


#: The settings only the MuJoCo plant reads (the contact, sensor and servo ones are shared).
MUJOCO_SETTINGS = (
    setting(
        "mujoco.timestep",
        0.0,
        "s",
        "physics timestep; 0 = sim.dt / mujoco.substeps, or the longest step of at most 1 ms "
        "that divides sim.dt when both are 0",
        range_check(0.0, 0.01),
    ),
    setting(
        "mujoco.substeps",
        0,
        "",
        "physics steps per control period; 0 = from mujoco.timestep",
        _substeps,
        kind="int",
    ),
    setting(
        "robot.inertia",
        "urdf",
        "",
        "link masses of the dynamic arm: the URDF's (complete and self-consistent, the "
        "vendor's own description) or the manual's (masses only, tensors scaled)",
        kind="str",
        choices=("urdf", "manual"),
    ),
    setting(
        "mujoco.tip_mass",
        0.05,
        "kg",
        "mass of the sprung tip (part of robot.tool_mass) that carries the contact spring",
        range_check(1e-4, 1.0),
    ),
    setting(
        "mujoco.tip_radius",
        0.002,
        "m",
        "radius of the contact sphere at the tool tip",
        range_check(1e-4, 0.05),
    ),
    setting(
        "mujoco.torque_limits",
        False,
        "",
        "clamp the servo torques at the URDF's effort limits",
        kind="bool",
    ),
)

_LAZY = {
    "MujocoPlant": ".plant",
    "MujocoSettings": ".plant",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(module, __name__), name)


def part_region(settings: Mapping[str, Any]) -> tuple[float, float, float, float]:
    """The part-frame rectangle ``(x0, x1, y0, y1)`` [m] the part is built over.

    The path's extent (lead-in, passes, lead-out along x; the raster's width on either side
    of the first pass along y) plus :data:`REGION_MARGIN` all round.
    """
    margin = REGION_MARGIN
    x0 = -settings["path.lead_in"] - margin
    x1 = settings["path.length"] + settings["path.lead_out"] + margin
    width = settings["path.width"] if settings["path.kind"] == "raster" else 0.0
    return (x0, x1, -width - margin, width + margin)


def _servo_tau(settings: Mapping[str, Any]) -> float:
    """The joint loop's time constant: the scenario's lag, or the stiffest loop (0)."""
    if settings["servo.kind"] == "lag":
        return settings["servo.tau"]
    return 0.0


def build_plant(settings: Mapping[str, Any], robot, workpiece):
    """Return the :class:`~.plant.MujocoPlant` of the scenario's settings.

    The arm is the FR5's URDF (the plant builds its own dynamic model from it); contact
    stiffness, damping and friction, servo lag and delay, and the F/T sensor model (noise,
    bias, filter, delay) are the scenario's, exactly as the kinematic plant reads them.

    Raises:
        ConfigError: the robot is not the FR5, or MuJoCo is not installed.
    """
    robot_name, parent = settings["robot.name"], settings["robot.tool_parent"]
    if robot_name != "fr5" or parent:
        what = f"robot.tool_parent = {parent!r}" if parent else f"robot.name = {robot_name!r}"
        raise ConfigError(
            f"plant.kind = 'mujoco' is not allowed with {what}: the MuJoCo plant models the "
            "FR5 with the tool on its flange (robot.name = 'fr5', robot.tool_parent = '')"
        )
    try:
        from .plant import MujocoPlant
    except ImportError as error:
        raise ConfigError(
            "plant.kind = 'mujoco' needs the 'mujoco' package: pip install -e '.[mujoco]' "
            f"({error})"
        ) from None
    from ..kinematic import sensor_from

    try:
        options = plant_options(settings, workpiece)
        plant = MujocoPlant(
            workpiece.actual, part_region(settings), options, sensor=sensor_from(settings)
        )
    except InvalidParameter as error:
        key = _KEYS.get(error.name)
        if key is None:
            raise
        raise InvalidParameter(key, error.value, error.allowed, error.hint) from None
    except UnstableSettings as error:  # the plant names its arguments: say the settings
        raise UnstableSettings(_ARGUMENT.sub(lambda m: _KEYS[m.group(0)], str(error))) from None
    plant.metadata["stiffness_measured_N_per_m"] = _press_test(plant, workpiece)
    return plant


#: The MuJoCo plant's argument names -> the settings they come from (for messages).
_KEYS = {
    "dt": "sim.dt",
    "timestep": "mujoco.timestep",
    "substeps": "mujoco.substeps",
    "servo_tau": "servo.tau",
    "contact_stiffness": "env.stiffness",
    "contact_damping": "env.damping",
    "friction": "env.friction",
    "tool_offset": "robot.tool_offset",
    "tool_mass": "robot.tool_mass",
    "tip_radius": "mujoco.tip_radius",
    "tip_mass": "mujoco.tip_mass",
}
_ARGUMENT = re.compile(r"\b(" + "|".join(sorted(_KEYS, key=len, reverse=True)) + r")\b")


def plant_options(settings: Mapping[str, Any], workpiece):
    """Return the :class:`~.plant.MujocoSettings` of the scenario's settings."""
    from ..kinematic import stiffness_from
    from .plant import MujocoSettings

    return MujocoSettings(
        dt=settings["sim.dt"],
        timestep=settings["mujoco.timestep"] or None,
        substeps=settings["mujoco.substeps"] or None,
        inertia=settings["robot.inertia"],
        servo_tau=_servo_tau(settings),
        servo_delay_ticks=settings["servo.delay_ticks"],
        torque_limits=settings["mujoco.torque_limits"],
        contact_stiffness=stiffness_from(settings, workpiece),
        contact_damping=settings["env.damping"],
        friction=settings["env.friction"],
        tool_offset=settings["robot.tool_offset"],
        tool_mass=settings["robot.tool_mass"],
        tip_radius=settings["mujoco.tip_radius"],
        tip_mass=settings["mujoco.tip_mass"],
    )


def _press_test(plant, workpiece) -> float | None:
    """The contact stiffness a static press measures at the part's origin [N/m].

    ``None`` where the test cannot press (the part does not face up there).
    """
    from .measure import measure_stiffness

    try:
        found = measure_stiffness(plant, workpiece.actual.point_world(0.0, 0.0))
    except InvalidParameter:
        return None
    return found.stiffness if math.isfinite(found.stiffness) else None


def physics_steps(settings: Mapping[str, Any]) -> int:
    """Physics steps per control period of the settings (as :class:`MujocoSettings` derives)."""
    dt, timestep, substeps = (
        settings["sim.dt"],
        settings["mujoco.timestep"],
        settings["mujoco.substeps"],
    )
    if substeps:
        return int(substeps)
    if timestep:
        return max(1, round(dt / timestep))
    return max(1, math.ceil(dt / 1e-3 - 1e-9))  # the longest step of at most 1 ms


def tick_seconds(settings: Mapping[str, Any]) -> float:
    """What the physics of one control tick costs, at most [s] (for run estimates)."""
    return physics_steps(settings) * STEP_SECONDS


register_plant(
    "mujoco",
    build_plant,
    MUJOCO_SETTINGS,
    doc="the FR5's rigid-body dynamics in MuJoCo: position servos, sprung tip, real F/T sensor",
    reads_tool_weight=True,
    tick_seconds=tick_seconds,
)
