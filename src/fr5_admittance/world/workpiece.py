"""A workpiece: the nominal surface the path is planned on and the actual surface touched."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import finite, one_of, positive
from .plane import InclinedPlane, Plane, unit_direction
from .sine import SineSurface
from .surface import Surface, as_transform

__all__ = [
    "PAPER_SINE_AMPLITUDE",
    "PAPER_SINE_PERIOD",
    "PAPER_SLOPE_RATE",
    "Workpiece",
]

# The paper's simulated surfaces as the 1-D model sees them in time (not given in the paper:
# these values reproduce its AC errors, b v = 1.25 N ~ +-1.2 N and b A omega = 3.9 N ~ +-4 N
# with b = 125 N s/m).
PAPER_SLOPE_RATE = 0.01  # [m/s] rise rate of the slope surface under the tool
PAPER_SINE_AMPLITUDE = 0.01  # [m] amplitude of the sine surface
PAPER_SINE_PERIOD = 2.0  # [s] period of the sine surface under the tool
PAPER_CASES = ("plane", "slope", "sine")


@dataclass(frozen=True)
class Workpiece:
    """A part as planned (``nominal``) and as it really is (``actual``).

    Attributes:
        nominal: the surface the polishing path is planned on.
        actual: the surface the tool touches (the contact model's surface).
    """

    nominal: Surface
    actual: Surface

    @classmethod
    def exact(cls, surface: Surface) -> Workpiece:
        """A workpiece whose real surface is exactly the planned one."""
        return cls(surface, surface)

    @classmethod
    def with_registration_error(
        cls,
        nominal: Surface,
        offset: float = 0.0,
        tilt: float = 0.0,
        tilt_axis: tuple[float, float] = (0.0, 1.0),
    ) -> Workpiece:
        """The nominal surface misplaced: shifted and tilted in its own part frame.

        Args:
            nominal: the planned surface.
            offset: shift [m] along the part's z axis (the normal of a flat part; > 0 raises
                the real part towards the tool, so contact comes early and deeper).
            tilt: rotation [rad] of the real part about ``tilt_axis`` through the part origin.
            tilt_axis: 2-D direction in the part's xy plane of the tilt axis.
        """
        offset = finite("offset", offset, "m")
        tilt = finite("tilt", tilt, "rad")
        ax, ay = unit_direction("tilt_axis", tilt_axis).tolist()
        c, s = math.cos(tilt), math.sin(tilt)
        K = np.array([[0.0, 0.0, ay], [0.0, 0.0, -ax], [-ay, ax, 0.0]])  # skew of (ax, ay, 0)
        T_part_actual = np.eye(4)
        T_part_actual[:3, :3] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
        T_part_actual[2, 3] = offset
        return cls(nominal, nominal.with_frame(nominal.T_world_part @ T_part_actual))

    @classmethod
    def paper_case(
        cls,
        kind: str,
        feed_speed: float,
        direction: tuple[float, float] = (1.0, 0.0),
        T_world_part: object = None,
        slope_rate: float = PAPER_SLOPE_RATE,
        amplitude: float = PAPER_SINE_AMPLITUDE,
        period: float = PAPER_SINE_PERIOD,
    ) -> Workpiece:
        """The paper's case: planned on a plane, while the real part is flat, sloped or wavy.

        A straight pass from the part origin along ``direction`` at ``feed_speed`` sees the
        real surface rise like the paper's 1-D surfaces in time: ``slope`` rises at
        ``slope_rate`` [m/s] (spatial slope ``slope_rate / feed_speed``), ``sine`` is
        ``amplitude * sin(2 pi t / period)`` (wavelength ``feed_speed * period``). Both are
        zero at the part origin, where such a pass starts.

        Args:
            kind: ``"plane"``, ``"slope"`` or ``"sine"``.
            feed_speed: the pass's feed speed [m/s].
            direction: 2-D pass direction in the part's xy plane.
            T_world_part: pose of the part frame (the nominal plane is its xy plane).
            slope_rate: rise rate [m/s] of the slope case.
            amplitude: amplitude [m] of the sine case.
            period: period [s] of the sine case.
        """
        kind = one_of("kind", kind, PAPER_CASES)
        feed_speed = positive("feed_speed", feed_speed, "m/s")
        R, p = as_transform("T_world_part", T_world_part)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, p
        nominal = Plane(T)
        if kind == "plane":
            return cls(nominal, nominal)
        if kind == "slope":
            rate = finite("slope_rate", slope_rate, "m/s")
            return cls(nominal, InclinedPlane(rate / feed_speed, direction, T))
        wavelength = feed_speed * positive("period", period, "s")
        return cls(nominal, SineSurface(amplitude, wavelength, direction, 0.0, T))
