"""Polishing paths: raster and single passes, feed profile, phases, tool orientation."""

from .path import PathSample, PolishingPath, angular_velocity
from .phases import IN_CONTACT_PHASES, Phase
from .profile import SmoothTrapezoid
from .raster import (
    DEFAULT_APPROACH_HEIGHT,
    DEFAULT_CONTACT_DWELL,
    DEFAULT_MAX_ACCEL,
    DEFAULT_MAX_TURN_RATE,
    HEADINGS,
    pass_count,
    plan_line,
    plan_raster,
)

__all__ = [
    "DEFAULT_APPROACH_HEIGHT",
    "DEFAULT_CONTACT_DWELL",
    "DEFAULT_MAX_ACCEL",
    "DEFAULT_MAX_TURN_RATE",
    "HEADINGS",
    "IN_CONTACT_PHASES",
    "PathSample",
    "Phase",
    "PolishingPath",
    "SmoothTrapezoid",
    "angular_velocity",
    "pass_count",
    "plan_line",
    "plan_raster",
]
