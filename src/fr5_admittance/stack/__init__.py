"""The controller stack: path, force controller, supervisor and IK, plant-blind.

The names are loaded on first use (the stack needs Pinocchio and the QP solvers; its record
and supervisor do not).
"""

from __future__ import annotations

import importlib

__all__ = [
    "STACK_CHANNELS",
    "WINDUP_TOLERANCE",
    "ControllerStack",
    "PassiveSupervisor",
    "SafetySettings",
    "StackRecord",
    "Supervisor",
    "stack_channels",
]

_HOMES = {
    "STACK_CHANNELS": "record",
    "StackRecord": "record",
    "stack_channels": "record",
    "WINDUP_TOLERANCE": "stack",
    "ControllerStack": "stack",
    "PassiveSupervisor": "supervisor",
    "SafetySettings": "supervisor",
    "Supervisor": "supervisor",
}


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
