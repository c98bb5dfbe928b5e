"""A cylindrical section: a convex bump or a concave trough with a straight axis."""

from __future__ import annotations

import math

import numpy as np

from .._checks import positive
from ..config import setting
from ..settings import positive_check
from .plane import unit_direction
from .registry import register_surface
from .surface import Surface

__all__ = ["CylinderSection"]

EDGE_FRACTION = 1.0 - 1e-9  # [-] heights clip |s| here: the slope is infinite at |s| = radius


class CylinderSection(Surface):
    """Part of a cylinder of ``radius`` [m] whose axis lies along ``axis`` in the part xy plane.

    The section touches the part's xy plane along the line through the part origin parallel
    to the axis (``h = 0`` there) and is defined for ``|s| < radius``, ``s`` the coordinate
    across the axis. Convex: ``h = sqrt(R^2 - s^2) - R`` (a bump, axis at ``z = -R``);
    concave: ``h = R - sqrt(R^2 - s^2)`` (a trough, axis at ``z = +R``). Signed distance,
    normal and projection are exact (closed form), not the height-field approximation.

    Args:
        radius: cylinder radius [m].
        axis: 2-D direction of the cylinder axis in the part's xy plane.
        convex: ``True`` for a bump, ``False`` for a trough.
        T_world_part: pose of the part frame.
    """

    def __init__(
        self,
        radius: float,
        axis: tuple[float, float] = (0.0, 1.0),
        convex: bool = True,
        T_world_part: object = None,
    ) -> None:
        self.radius = positive("radius", radius, "m")
        self.axis = unit_direction("axis", axis)
        self.convex = bool(convex)
        # across-axis direction b = axis rotated +90 deg about the part z
        self._bx, self._by = float(-self.axis[1]), float(self.axis[0])
        self._sign = 1.0 if self.convex else -1.0
        super().__init__(T_world_part)

    def _s(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        s = self._bx * np.asarray(x, dtype=float) + self._by * np.asarray(y, dtype=float)
        limit = EDGE_FRACTION * self.radius
        return np.clip(s, -limit, limit)

    def height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height [m] at part-frame ``(x, y)`` [m] (``|s|`` clipped just inside the radius)."""
        s = self._s(x, y)
        return self._sign * (np.sqrt(self.radius**2 - s * s) - self.radius)

    def gradient(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Slopes ``(dh/dx, dh/dy)`` [-] at part-frame ``(x, y)`` [m]."""
        s = self._s(x, y)
        ds = -self._sign * s / np.sqrt(self.radius**2 - s * s)
        return ds * self._bx, ds * self._by

    def _height_gradient(self, x: float, y: float) -> tuple[float, float, float]:
        limit = EDGE_FRACTION * self.radius
        s = min(max(self._bx * x + self._by * y, -limit), limit)
        root = math.sqrt(self.radius * self.radius - s * s)
        ds = -self._sign * s / root
        return self._sign * (root - self.radius), ds * self._bx, ds * self._by

    def distance_normal_xyz(self, x: float, y: float, z: float) -> tuple[float, ...]:
        """Exact signed distance [m] to the cylinder and the outward normal, as floats."""
        x, y, z = self._to_part(x, y, z)
        s = self._bx * x + self._by * y
        w = z + self._sign * self.radius  # height above (convex) / below (concave) the axis
        r = math.hypot(s, w)
        if r == 0.0:  # on the axis: any direction is closest; take the part's +z
            return (-self._sign * self.radius, *self._to_world_direction(0.0, 0.0, 1.0))
        f = self._sign / r
        n_world = self._to_world_direction(f * s * self._bx, f * s * self._by, f * w)
        return (self._sign * (r - self.radius), *n_world)

    def project(self, p_world: np.ndarray) -> np.ndarray:
        """Exact closest point (3,) [m] on the cylinder."""
        d, n_world = self.distance_and_normal(np.asarray(p_world, dtype=float))
        return np.asarray(p_world, dtype=float) - d * n_world


def _cylinder(settings, T_world_part: np.ndarray) -> CylinderSection:
    # axis along the part's x: passes along x run along the cylinder's length
    return CylinderSection(settings["surface.radius"], (1.0, 0.0), True, T_world_part)


register_surface(
    "cylinder",
    _cylinder,
    [
        setting(
            "surface.radius",
            0.3,
            "m",
            "radius of a cylinder surface (axis along part x)",
            positive_check,
        )
    ],
    doc="a convex cylinder section, axis along the part's x",
)
