"""Faults the emulator can be told to inject at a time of the run: ``KIND@T``.

``T`` is the run's time [s]: the emulated arm's time, which advances one control period per
``ServoJ`` it carries out (0 is before the first one). A fault fires at the first call that
arrives at or after ``T`` and stays on, except a spike, which delays one answer:

- ``safety_stop``: a safety-stop input (SI0) becomes active; motion commands are refused;
- ``error14``: the controller faults; motion commands answer error 14 until ``ResetAllError``;
- ``disconnect``: the controller goes away: its connections close, new ones are refused;
- ``hang``: the controller stops answering (connections stay open, nothing comes back);
- ``spike``: the answer to that one call comes ``spike_ms`` later (a latency spike).
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["FAULT_KINDS", "NETWORK_FAULTS", "ScheduledFault", "parse_fault"]

#: Every fault kind, and what it does (see the module doc).
FAULT_KINDS = {
    "safety_stop": "a safety-stop input becomes active (code 99); motion is refused",
    "error14": "the controller faults: motion commands answer error 14",
    "disconnect": "the controller's connections close and new ones are refused",
    "hang": "the controller stops answering, connections stay open",
    "spike": "one answer comes late by --spike-ms",
}
#: The kinds the server acts out (the others change the controller's state).
NETWORK_FAULTS = ("disconnect", "hang", "spike")
#: Latest time a fault may be scheduled at [s] (a day: beyond any polishing run).
MAX_TIME = 86_400.0


class ScheduledFault(NamedTuple):
    """One fault of the schedule.

    Attributes:
        kind: a key of :data:`FAULT_KINDS`.
        at: the run's time it fires at [s].
    """

    kind: str
    at: float


def parse_fault(text: str) -> ScheduledFault:
    """Return the fault of ``KIND@T`` (e.g. ``safety_stop@1.5``).

    Raises:
        ValueError: says what is expected.
    """
    kinds = ", ".join(FAULT_KINDS)
    kind, at, when = str(text).partition("@")
    if not at:
        raise ValueError(f"expected KIND@T with KIND one of {kinds} and T in seconds")
    if kind not in FAULT_KINDS:
        raise ValueError(f"the kind {kind!r} is not one of {kinds}")
    try:
        t = float(when)
    except ValueError:
        raise ValueError(f"the time {when!r} is not a number of seconds") from None
    if not math.isfinite(t) or not 0.0 <= t <= MAX_TIME:
        raise ValueError(f"the time {when!r} is not in [0, {MAX_TIME:g}] s")
    return ScheduledFault(kind, t)
