"""Simulation: the arm scenarios' settings and build, the sensor and servo models, faults.

The names are loaded on first use: a settings check needs none of the robot or QP machinery.
"""

from __future__ import annotations

import importlib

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


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
