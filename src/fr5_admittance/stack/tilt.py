"""Orientation compliance: the tool axis follows the estimated surface normal, within bounds.

On a curved or mis-registered part the planned tool axis is not the real surface's normal, so
the pad meets the part at an angle. :class:`ToolTilt` turns the IK's orientation target: the
planned orientation is rotated by a tilt ``r`` (a rotation vector, world axes), which moves
toward the rotation that takes the planned outward normal onto the estimated one, bounded in
angle (``max_angle`` from the planned orientation) and in rate (``max_rate``). Out of contact
the target tilt is zero: the tool returns to the plan at the same rate. The tool's spin about
its axis stays free (the tool task costs nothing about it), and the position target is the
stack's, so the tilt is about the tool tip.
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import positive

__all__ = ["DEFAULT_MAX_ANGLE", "DEFAULT_MAX_RATE", "ToolTilt", "rotation_vector_matrix"]

#: Largest tilt from the planned orientation [rad]: 15 degrees, more than a 5 degree
#: registration error plus a curved part's deviation, well inside the FR5 wrist's range.
DEFAULT_MAX_ANGLE = math.radians(15.0)
#: Largest tilt rate [rad/s]: a sixth of the FR5 wrist's 3.2 rad/s.
DEFAULT_MAX_RATE = 0.5
#: Below this angle [rad] a rotation is taken as none (the axis is undefined).
_TINY_ANGLE = 1e-12


def rotation_vector_matrix(rx: float, ry: float, rz: float) -> list[list[float]]:
    """Return the rotation matrix (rows of floats) of the rotation vector ``r`` [rad]."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < _TINY_ANGLE:
        return [[1.0, -rz, ry], [rz, 1.0, -rx], [-ry, rx, 1.0]]
    kx, ky, kz = rx / angle, ry / angle, rz / angle
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return [
        [c + kx * kx * v, kx * ky * v - kz * s, kx * kz * v + ky * s],
        [ky * kx * v + kz * s, c + ky * ky * v, ky * kz * v - kx * s],
        [kz * kx * v - ky * s, kz * ky * v + kx * s, c + kz * kz * v],
    ]


class ToolTilt:
    """The bounded tilt of the tool's orientation target (see the module doc).

    Args:
        dt: control period [s].
        max_angle: largest tilt from the planned orientation [rad], > 0.
        max_rate: largest tilt rate [rad/s], > 0.

    Attributes:
        tilt: the present tilt, a rotation vector [rad] (three floats, world axes).
    """

    def __init__(
        self, dt: float, max_angle: float = DEFAULT_MAX_ANGLE, max_rate: float = DEFAULT_MAX_RATE
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.max_angle = positive("max_angle", max_angle, "rad")
        self.max_rate = positive("max_rate", max_rate, "rad/s")
        self._step = self.max_rate * self.dt
        self.reset()

    def reset(self) -> None:
        """No tilt."""
        self.tilt = (0.0, 0.0, 0.0)

    def update(
        self,
        n_planned: tuple[float, float, float],
        n_estimated: tuple[float, float, float],
        in_contact: bool,
    ) -> tuple[float, float, float]:
        """Move the tilt one tick toward the estimated normal; return it (rotation vector).

        Args:
            n_planned: the planned outward normal (unit, world axes).
            n_estimated: the estimated outward normal (unit, world axes).
            in_contact: the estimate is of a contact (else the tilt goes back to zero).
        """
        wx = wy = wz = 0.0
        if in_contact:
            px, py, pz = n_planned
            qx, qy, qz = n_estimated
            cx, cy, cz = py * qz - pz * qy, pz * qx - px * qz, px * qy - py * qx
            sine = math.sqrt(cx * cx + cy * cy + cz * cz)
            if sine > _TINY_ANGLE:
                angle = min(math.atan2(sine, px * qx + py * qy + pz * qz), self.max_angle)
                wx, wy, wz = cx * angle / sine, cy * angle / sine, cz * angle / sine
        tx, ty, tz = self.tilt
        dx, dy, dz = wx - tx, wy - ty, wz - tz
        size = math.sqrt(dx * dx + dy * dy + dz * dz)
        if size > self._step:
            scale = self._step / size
            dx, dy, dz = dx * scale, dy * scale, dz * scale
        self.tilt = (tx + dx, ty + dy, tz + dz)
        return self.tilt

    def apply(self, R_world_tool: np.ndarray) -> np.ndarray:
        """Return the planned orientation ``R_world_tool`` (3, 3) turned by the tilt."""
        if self.tilt == (0.0, 0.0, 0.0):
            return R_world_tool
        return np.array(rotation_vector_matrix(*self.tilt)) @ R_world_tool
