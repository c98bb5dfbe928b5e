"""The polishing tool: a force/torque sensor disk, a spindle and a pad on the flange.

The tool is attached programmatically (not as a second URDF) so its length and mass are
ordinary arguments: :func:`attach_tool` adds the ``ft_sensor`` and ``tool_tip`` frames, adds
the tool's inertia to the link that carries the mounting frame, and adds a cylinder per part
to the visual and collision geometry. It works on any :class:`RobotModel`, not only the FR5.

Default dimensions are plausible stand-ins, not a data sheet: a six-axis sensor disk 0.04 m
thick (as in the FR5 notes), a spindle of 0.03 m radius and a 0.02 m pad, with the tool tip
0.18 m beyond the flange (the notes give 0.15-0.2 m). The 1.2 kg total mass is typical of a
compact F/T sensor (~0.3 kg) plus a small electric polishing spindle and pad (~0.9 kg); it is
spread over the parts in proportion to their volume (one uniform density).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from .. import _checks
from ..errors import ModelError
from .model import RobotModel

__all__ = [
    "DEFAULT_TOOL_MASS",
    "DEFAULT_TOOL_OFFSET",
    "FT_SENSOR_FRAME",
    "MAX_TOOL_OFFSET",
    "TOOL_TIP_FRAME",
    "PolishingTool",
    "ToolPart",
    "attach_tool",
]

FT_SENSOR_FRAME = "ft_sensor"
TOOL_TIP_FRAME = "tool_tip"

DEFAULT_TOOL_OFFSET = 0.18  # flange -> tool tip along the flange z axis [m] (FR5 notes)
MAX_TOOL_OFFSET = 0.5  # longest tool accepted [m]; beyond this it is not a polishing tool
DEFAULT_TOOL_MASS = 1.2  # sensor + spindle + pad [kg] (plausible total, see module doc)

SENSOR_THICKNESS = 0.04  # F/T sensor disk thickness [m] (FR5 notes)
SENSOR_RADIUS = 0.04  # F/T sensor disk radius [m]
SPINDLE_RADIUS = 0.03  # spindle body radius [m]
PAD_THICKNESS = 0.02  # polishing pad thickness [m]
PAD_RADIUS = 0.05  # polishing pad radius [m]

_SENSOR_RGBA = np.array([0.15, 0.15, 0.17, 1.0])
_SPINDLE_RGBA = np.array([0.75, 0.45, 0.10, 1.0])
_PAD_RGBA = np.array([0.95, 0.85, 0.20, 1.0])


@dataclass(frozen=True)
class ToolPart:
    """A solid cylinder of the tool, along the mounting frame's z axis.

    Attributes:
        name: part name (``sensor``, ``spindle``, ``pad``).
        z_start: where the part begins along the mounting frame's z [m].
        length: extent along z [m].
        radius: cylinder radius [m].
        mass: part mass [kg].
        rgba: display colour.
    """

    name: str
    z_start: float
    length: float
    radius: float
    mass: float
    rgba: np.ndarray

    @property
    def z_center(self) -> float:
        """Centre of the part along the mounting frame's z [m]."""
        return self.z_start + 0.5 * self.length

    def inertia(self) -> pin.Inertia:
        """Return the part's spatial inertia expressed in the mounting frame."""
        local = pin.Inertia.FromCylinder(self.mass, self.radius, self.length)
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, self.z_center])).act(local)


@dataclass(frozen=True)
class PolishingTool:
    """Sensor disk + spindle + pad stacked along the flange z axis, tip at ``offset``.

    Args:
        offset: mounting frame -> tool tip along its z axis [m], in (0, 0.5).
        mass: total tool mass [kg], >= 0.
    """

    offset: float = DEFAULT_TOOL_OFFSET
    mass: float = DEFAULT_TOOL_MASS

    def __post_init__(self) -> None:
        offset = _checks.in_range(
            "tool_offset", self.offset, 0.0, MAX_TOOL_OFFSET, "m", low_open=True, high_open=True
        )
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "mass", _checks.non_negative("tool_mass", self.mass, "kg"))

    def parts(self) -> tuple[ToolPart, ...]:
        """Return the parts from the mounting face outwards; their masses sum to ``mass``.

        A tool shorter than sensor + pad has no spindle and both are scaled to fit.
        """
        scale = min(1.0, self.offset / (SENSOR_THICKNESS + PAD_THICKNESS))
        sensor_length = SENSOR_THICKNESS * scale
        pad_length = PAD_THICKNESS * scale
        spindle_length = self.offset - sensor_length - pad_length
        shapes = [("sensor", sensor_length, SENSOR_RADIUS, _SENSOR_RGBA)]
        if spindle_length > 0.0:
            shapes.append(("spindle", spindle_length, SPINDLE_RADIUS, _SPINDLE_RGBA))
        shapes.append(("pad", pad_length, PAD_RADIUS, _PAD_RGBA))
        volumes = [math.pi * radius**2 * length for _, length, radius, _ in shapes]
        total_volume = sum(volumes)
        parts = []
        z = 0.0
        for (name, length, radius, rgba), volume in zip(shapes, volumes, strict=True):
            mass = self.mass * volume / total_volume
            parts.append(ToolPart(name, z, length, radius, mass, rgba))
            z += length
        return tuple(parts)

    def inertia(self) -> pin.Inertia:
        """Return the whole tool's spatial inertia expressed in the mounting frame."""
        total = pin.Inertia.Zero()
        for part in self.parts():
            total = total + part.inertia()
        return total


def attach_tool(robot: RobotModel, tool: PolishingTool, parent_frame: str) -> RobotModel:
    """Mount ``tool`` on ``parent_frame`` of ``robot`` (in place) and return ``robot``.

    Adds the frames ``ft_sensor`` (at the mounting frame) and ``tool_tip`` (``tool.offset``
    along its z), the tool's inertia to the carrying joint, and one cylinder per part to the
    visual and collision models (when the robot has them).
    """
    for name in (FT_SENSOR_FRAME, TOOL_TIP_FRAME):
        if robot.model.existFrame(name):
            raise ModelError(f"{robot.name} already has a frame {name!r}; a tool is mounted")
    robot.add_body_inertia(parent_frame, tool.inertia())
    robot.add_frame(FT_SENSOR_FRAME, parent_frame, pin.SE3.Identity())
    T_parent_tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, tool.offset]))
    robot.add_frame(TOOL_TIP_FRAME, parent_frame, T_parent_tip)
    parent_id = robot.frame_id(parent_frame)
    frame = robot.model.frames[parent_id]
    for geometry_model in (robot.visual_model, robot.collision_model):
        if geometry_model is None:
            continue
        for part in tool.parts():
            T_parent_part = pin.SE3(np.eye(3), np.array([0.0, 0.0, part.z_center]))
            geometry = pin.GeometryObject(
                f"tool_{part.name}",
                frame.parentJoint,
                parent_id,
                frame.placement * T_parent_part,
                coal.Cylinder(part.radius, part.length),
            )
            geometry.meshColor = part.rgba
            geometry_model.addGeometryObject(geometry)
    return robot
