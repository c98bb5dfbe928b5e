"""What the controller stack records at each tick: its log channels, as one named record.

:data:`STACK_CHANNELS` is the table (name -> shape per tick, unit); :class:`StackRecord` is
a named tuple of exactly those fields, which the stack fills by name each tick and the
runner appends to the log beside the plant's truth. The joint channels get the robot's number
of joints (:func:`stack_channels`).
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = [
    "JOINT_CHANNELS",
    "SAFETY_CLAMPED",
    "SAFETY_HELD_READING",
    "SAFETY_REAPPROACH",
    "SAFETY_RETRACT",
    "STACK_CHANNELS",
    "StackRecord",
    "stack_channels",
]

#: The stack's channels: name -> (shape per tick, unit), in :class:`StackRecord`'s order.
STACK_CHANNELS: dict[str, tuple[tuple[int, ...], str]] = {
    "t": ((), "s"),
    "phase": ((), ""),
    "force_desired": ((), "N"),
    "force_setpoint": ((), "N"),
    "force_measured": ((), "N"),
    "force_raw": ((), "N"),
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
    "position_normal": ((), "m"),
    "stiffness_est": ((), "N/m"),
    "surface_est": ((), "m"),
    "surface_rate_est": ((), "m/s"),
    "normal_est": ((3,), ""),
    "tool_axis": ((3,), ""),
}
#: Channels sized by the robot's joints.
JOINT_CHANNELS = ("q", "q_cmd", "v_cmd")

#: Bits of the ``safety`` channel: what the supervisor did at a tick.
SAFETY_HELD_READING = 1  # a bad sensor reading was replaced by the last good one
SAFETY_CLAMPED = 2  # the correction was clamped (limit or re-approach speed)
SAFETY_REAPPROACH = 4  # out of contact (before the first touch, or lost): approach limited
SAFETY_RETRACT = 8  # retracting after an abort


class StackRecord(NamedTuple):
    """One tick of the stack, one field per :data:`STACK_CHANNELS` entry (units there).

    ``p_tip`` is the tool tip of the measured joints (the stack's own kinematics), ``q`` the
    measured joints, ``q_cmd`` / ``v_cmd`` the command sent, ``force_raw`` the sensor's
    pressing force and ``force_measured`` the one the controller used (the last good one
    while the supervisor holds a bad reading). The estimate channels are the stack's online
    estimate of the contact (:class:`~fr5_admittance.estimation.ContactEstimate`): the tool's
    position along the planned outward normal (``position_normal``, from the planned point),
    the contact stiffness, the real surface's position and rate along that normal, and the
    surface normal from the F/T reading; ``tool_axis`` is the measured tool's outward axis
    (minus its z), world axes.
    """

    t: float
    phase: int
    force_desired: float
    force_setpoint: float
    force_measured: float
    force_raw: float
    correction: float
    correction_realised: float
    p_tip: object
    p_tip_planned: object
    n_planned: object
    q: object
    q_cmd: object
    v_cmd: object
    ik_us: float
    safety: int
    position_normal: float
    stiffness_est: float
    surface_est: float
    surface_rate_est: float
    normal_est: object
    tool_axis: object


def stack_channels(nv: int) -> dict[str, tuple[tuple[int, ...], str]]:
    """Return :data:`STACK_CHANNELS` with the joint channels sized for ``nv`` joints."""
    return {
        name: ((nv,), unit) if name in JOINT_CHANNELS else (shape, unit)
        for name, (shape, unit) in STACK_CHANNELS.items()
    }
