"""Simulation: the paper's 1-D loop, the whole-arm loop, and the sensor and servo models.

The names are loaded on first use: a settings check needs none of the robot or QP machinery.
"""

from __future__ import annotations

import importlib

__all__ = [
    "LOG_CHANNELS",
    "POLISH_SCHEMA",
    "WINDUP_TOLERANCE",
    "ArmLoop",
    "ForceTorqueSensor",
    "JointServo",
    "TickLog",
    "build",
    "load_log",
    "paper1d",
    "pressing_force",
    "summarise",
]

_HOMES = {
    "LOG_CHANNELS": "channels",
    "POLISH_SCHEMA": "arm_settings",
    "WINDUP_TOLERANCE": "arm",
    "ArmLoop": "arm",
    "ForceTorqueSensor": "sensor",
    "JointServo": "servo",
    "TickLog": "log",
    "build": "scenario",
    "load_log": "log",
    "pressing_force": "sensor",
    "summarise": "scenario",
}


def __getattr__(name: str):
    if name == "paper1d":
        return importlib.import_module(f"{__name__}.paper1d")
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
