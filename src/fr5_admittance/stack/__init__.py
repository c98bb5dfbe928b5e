"""The controller stack: path, force controller, supervisor and IK, plant-blind.

The names are loaded on first use (the stack needs Pinocchio and the QP solvers; its record
and supervisor do not).
"""

from __future__ import annotations

from .._lazy import lazy_getattr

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


__getattr__ = lazy_getattr(__name__, _HOMES)
