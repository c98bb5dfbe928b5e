"""A sinusoidal (wavy) surface: ``h = A sin(2 pi s / wavelength + phase)`` along a direction."""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite, non_negative, positive
from .plane import unit_direction
from .surface import Surface

__all__ = ["SineSurface"]


class SineSurface(Surface):
    """Waves of ``amplitude`` [m] and ``wavelength`` [m] along ``direction`` (part frame).

    ``s = direction . (x, y)`` is the coordinate along the waves; the crests run across it.

    Args:
        amplitude: wave amplitude [m] (peak, not peak-to-peak).
        wavelength: distance between crests [m].
        direction: 2-D direction in the part's xy plane along which the height varies.
        phase: phase at ``s = 0`` [rad]; 0 puts a rising zero crossing at the part origin.
        T_world_part: pose of the part frame.
    """

    def __init__(
        self,
        amplitude: float,
        wavelength: float,
        direction: tuple[float, float] = (1.0, 0.0),
        phase: float = 0.0,
        T_world_part: object = None,
    ) -> None:
        self.amplitude = non_negative("amplitude", amplitude, "m")
        self.wavelength = positive("wavelength", wavelength, "m")
        self.direction = unit_direction("direction", direction)
        self.phase = finite("phase", phase, "rad")
        self._k = 2.0 * math.pi / self.wavelength  # wavenumber [rad/m]
        self._dx, self._dy = self.direction.tolist()
        super().__init__(T_world_part)

    def _s(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        return self._dx * np.asarray(x, dtype=float) + self._dy * np.asarray(y, dtype=float)

    def height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height [m] at part-frame ``(x, y)`` [m]."""
        return self.amplitude * np.sin(self._k * self._s(x, y) + self.phase)

    def gradient(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Slopes ``(dh/dx, dh/dy)`` [-] at part-frame ``(x, y)`` [m]."""
        ds = self.amplitude * self._k * np.cos(self._k * self._s(x, y) + self.phase)
        return ds * self._dx, ds * self._dy

    def _height_gradient(self, x: float, y: float) -> tuple[float, float, float]:
        arg = self._k * (self._dx * x + self._dy * y) + self.phase
        ds = self.amplitude * self._k * math.cos(arg)
        return self.amplitude * math.sin(arg), ds * self._dx, ds * self._dy
