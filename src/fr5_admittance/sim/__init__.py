"""Simulation: the arm scenarios' settings and build, the sensor and servo models, faults.

The names are loaded on first use: a settings check needs none of the robot or QP machinery.
"""

from __future__ import annotations

from .._lazy import lazy_getattr

__all__ = [
    "POLISH_SCHEMA",
    "ForceTorqueSensor",
    "JointServo",
    "TickLog",
    "build",
    "load_log",
    "pressing_force",
    "summarise",
]

_HOMES = {
    "POLISH_SCHEMA": "arm_settings",
    "ForceTorqueSensor": "sensor",
    "JointServo": "servo",
    "TickLog": "log",
    "build": "scenario",
    "load_log": "log",
    "pressing_force": "sensor",
    "summarise": "scenario",
}


__getattr__ = lazy_getattr(__name__, _HOMES)
