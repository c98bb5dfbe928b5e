"""Flat surfaces: the part's xy plane, and a plane inclined along a direction."""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite, finite_array, in_range
from ..errors import InvalidParameter
from .registry import register_surface
from .surface import Surface

__all__ = ["InclinedPlane", "Plane", "unit_direction"]


def unit_direction(name: str, direction: object) -> np.ndarray:
    """Return a 2-D direction in the part's xy plane as a unit vector (2,)."""
    d = finite_array(name, direction, (2,))
    norm = float(np.hypot(d[0], d[1]))
    if norm == 0.0:
        raise InvalidParameter(name, direction, "a non-zero 2-D direction")
    return d / norm


class _LinearSurface(Surface):
    """``h = gx * x + gy * y``: exact distance, normal and projection in closed form."""

    def __init__(self, gx: float, gy: float, T_world_part: object = None) -> None:
        self._gx, self._gy = float(gx), float(gy)
        super().__init__(T_world_part)

    def _set_frame(self, R_world_part: np.ndarray, p_world_part: np.ndarray) -> None:
        super()._set_frame(R_world_part, p_world_part)
        n_part = np.array((-self._gx, -self._gy, 1.0)) / math.hypot(self._gx, self._gy, 1.0)
        self._n_world = self.R_world_part @ n_part
        self._n_world.flags.writeable = False
        self._offset = float(self._n_world @ self.p_world_part)  # n . p on the plane [m]
        self._n_world_floats = tuple(self._n_world.tolist())

    def height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height [m] at part-frame ``(x, y)`` [m]."""
        return self._gx * np.asarray(x, dtype=float) + self._gy * np.asarray(y, dtype=float)

    def gradient(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Constant slopes ``(dh/dx, dh/dy)`` [-], broadcast to the input shape."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return np.full(x.shape, self._gx), np.full(x.shape, self._gy)

    def _height_gradient(self, x: float, y: float) -> tuple[float, float, float]:
        return self._gx * x + self._gy * y, self._gx, self._gy

    def distance_and_normal(self, p_world: np.ndarray) -> tuple[float, np.ndarray]:
        """Exact signed distance [m] and the (read-only, constant) outward normal."""
        return float(self._n_world @ p_world) - self._offset, self._n_world

    def distance_normal_xyz(self, x: float, y: float, z: float) -> tuple[float, ...]:
        """Exact signed distance [m] and the constant normal, as floats."""
        nx, ny, nz = self._n_world_floats
        return nx * x + ny * y + nz * z - self._offset, nx, ny, nz

    def project(self, p_world: np.ndarray) -> np.ndarray:
        """Exact orthogonal projection (3,) [m] onto the plane."""
        p_world = np.asarray(p_world, dtype=float)
        return p_world - (float(self._n_world @ p_world) - self._offset) * self._n_world


class Plane(_LinearSurface):
    """The part frame's xy plane, facing +z of the part frame.

    Args:
        T_world_part: pose of the part frame (``None``: the world xy plane).
    """

    def __init__(self, T_world_part: object = None) -> None:
        super().__init__(0.0, 0.0, T_world_part)


class InclinedPlane(_LinearSurface):
    """A plane through the part origin rising with ``slope`` [-] (dz/ds) along ``direction``.

    Args:
        slope: rise per unit run along ``direction`` [-] (tan of the slope angle).
        direction: 2-D direction in the part's xy plane along which the plane rises.
        T_world_part: pose of the part frame.
    """

    def __init__(
        self,
        slope: float,
        direction: tuple[float, float] = (1.0, 0.0),
        T_world_part: object = None,
    ) -> None:
        self.slope = finite("slope", slope)
        self.direction = unit_direction("direction", direction)
        gx, gy = (self.slope * self.direction).tolist()
        super().__init__(gx, gy, T_world_part)

    @classmethod
    def from_angle(
        cls,
        angle: float,
        direction: tuple[float, float] = (1.0, 0.0),
        T_world_part: object = None,
    ) -> InclinedPlane:
        """A plane inclined by ``angle`` [rad], in (-pi/2, pi/2), along ``direction``."""
        angle = in_range(
            "angle", angle, -math.pi / 2, math.pi / 2, "rad", low_open=True, high_open=True
        )
        return cls(math.tan(angle), direction, T_world_part)


def _plane(settings, T_world_part: np.ndarray) -> Plane:
    return Plane(T_world_part)


register_surface(
    "plane",
    _plane,
    deviates=True,
    doc="a plane: the part's xy plane (the paper's slope and sine deviate from it)",
)
