"""A smooth rest-to-rest feed profile: a trapezoid whose velocity corners are half-cosines."""

from __future__ import annotations

import math

import numpy as np

from .._checks import non_negative, positive

__all__ = ["SmoothTrapezoid"]


class SmoothTrapezoid:
    """Move a distance ``length`` from rest to rest at up to ``v_max`` and ``a_max``.

    The speed ramps up as ``V (1 - cos(pi t / T_a)) / 2``, cruises at ``V``, and ramps down
    symmetrically. Acceleration is continuous (zero at every corner), its peak is
    ``pi V / (2 T_a) = a_max``, and jerk is bounded. A segment too short to reach ``v_max``
    peaks at ``V = sqrt(2 a_max L / pi)`` without cruising.

    Args:
        length: distance to travel [m] (>= 0).
        v_max: speed limit [m/s].
        a_max: acceleration limit [m/s^2].
    """

    def __init__(self, length: float, v_max: float, a_max: float) -> None:
        self.length = non_negative("length", length, "m")
        v_max = positive("v_max", v_max, "m/s")
        self.a_max = positive("a_max", a_max, "m/s^2")
        self.v_peak = min(v_max, math.sqrt(2.0 * self.a_max * self.length / math.pi))
        self.t_ramp = math.pi * self.v_peak / (2.0 * self.a_max)  # [s]
        ramp_distance = 0.5 * self.v_peak * self.t_ramp  # [m] covered by each ramp
        self.t_cruise = (
            max(0.0, (self.length - 2.0 * ramp_distance) / self.v_peak) if self.v_peak else 0.0
        )
        self.duration = 2.0 * self.t_ramp + self.t_cruise  # [s]
        self._s_cruise_end = ramp_distance + self.v_peak * self.t_cruise

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(distance [m], speed [m/s])`` at times ``t`` [s] (clipped to the motion)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        if self.duration == 0.0:
            return np.zeros_like(t), np.zeros_like(t)
        V, Ta = self.v_peak, self.t_ramp
        w = math.pi / Ta
        s = np.empty_like(t)
        v = np.empty_like(t)
        up = t < Ta
        down = t > Ta + self.t_cruise
        cruise = ~(up | down)
        tu = t[up]
        s[up] = 0.5 * V * (tu - np.sin(w * tu) / w)
        v[up] = 0.5 * V * (1.0 - np.cos(w * tu))
        s[cruise] = 0.5 * V * Ta + V * (t[cruise] - Ta)
        v[cruise] = V
        td = t[down] - Ta - self.t_cruise
        s[down] = self._s_cruise_end + 0.5 * V * (td + np.sin(w * td) / w)
        v[down] = 0.5 * V * (1.0 + np.cos(w * td))
        return s, v
