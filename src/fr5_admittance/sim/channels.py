"""The whole-arm run's log channels, the safety flags it records, and its metric phases.

Kept apart from the loop so that settings checks and size estimates read them without
loading the robot or the QP solvers.
"""

from __future__ import annotations

from ..planning.phases import Phase

__all__ = [
    "DEFAULT_STEADY_WINDOW",
    "FORCE_METRIC_PHASES",
    "LOG_CHANNELS",
    "SAFETY_CLAMPED",
    "SAFETY_HELD_READING",
    "SAFETY_REAPPROACH",
    "SAFETY_RETRACT",
    "log_channels",
]

#: Phases whose force counts in the force metrics: from the first touch to the end of the
#: last pass, i.e. pressing with the set force (the initial overshoot included).
FORCE_METRIC_PHASES = (Phase.CONTACT, Phase.LEAD_IN, Phase.POLISH, Phase.STEPOVER)
#: Final window [s] of the pressing phases for the steady-state band and RMS, by default.
DEFAULT_STEADY_WINDOW = 5.0

#: Per-tick channels of the log: name -> (shape per tick, unit); the joint channels ("q",
#: "q_cmd", "v_cmd") get the robot's number of joints (see :func:`log_channels`).
LOG_CHANNELS: dict[str, tuple[tuple[int, ...], str]] = {
    "t": ((), "s"),
    "phase": ((), ""),
    "force_desired": ((), "N"),
    "force_setpoint": ((), "N"),
    "force_measured": ((), "N"),
    "force_raw": ((), "N"),
    "force_tool": ((), "N"),
    "force_normal": ((), "N"),
    "force_world": ((3,), "N"),
    "stiffness": ((), "N/m"),
    "correction": ((), "m"),
    "correction_realised": ((), "m"),
    "p_tip": ((3,), "m"),
    "p_tip_planned": ((3,), "m"),
    "n_planned": ((3,), ""),
    "q": ((6,), "rad"),
    "q_cmd": ((6,), "rad"),
    "v_cmd": ((6,), "rad/s"),
    "ik_us": ((), "us"),
    "safety": ((), ""),
}

_JOINT_CHANNELS = ("q", "q_cmd", "v_cmd")


def log_channels(nv: int) -> dict[str, tuple[tuple[int, ...], str]]:
    """Return :data:`LOG_CHANNELS` with the joint channels sized for ``nv`` joints."""
    return {
        name: ((nv,), unit) if name in _JOINT_CHANNELS else (shape, unit)
        for name, (shape, unit) in LOG_CHANNELS.items()
    }


#: Bits of the ``safety`` channel: what the supervisor did at a tick.
SAFETY_HELD_READING = 1  # a bad sensor reading was replaced by the last good one
SAFETY_CLAMPED = 2  # the correction was clamped (limit or re-approach speed)
SAFETY_REAPPROACH = 4  # out of contact (before the first touch, or lost): approach limited
SAFETY_RETRACT = 8  # retracting after an abort
