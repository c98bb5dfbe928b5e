"""A position servo model: ideal, or a first-order lag, with a transport delay.

The same model serves the arm (an array of joints) and the paper's 1-D loop (one position, a
float: then it runs on plain floats, without a NumPy call per tick).
"""

from __future__ import annotations

import math

import numpy as np

from .._checks import finite, finite_array, non_negative, one_of, positive
from ..errors import InvalidParameter

__all__ = ["DEFAULT_CONTROL_PERIOD", "FR5_SERVOJ_PERIOD", "JointServo", "SERVO_KINDS"]

DEFAULT_CONTROL_PERIOD = 1e-3  # [s] 1 kHz, the simulation default
FR5_SERVOJ_PERIOD = 8e-3  # [s] 125 Hz ServoJ streaming period of the FR5 (its ROS 2 driver)
SERVO_KINDS = ("ideal", "lag")


class JointServo:
    """How the joints follow a stream of position commands, one per tick.

    ``ideal``: the joints reach the (delayed) command within the tick. ``lag``: each joint
    follows ``tau * q' = q_cmd - q`` with the command held over the tick, discretised exactly:
    ``q += (1 - exp(-dt / tau)) * (q_cmd - q)``. A transport delay of ``delay_ticks`` ticks
    comes first: the command sent at tick k acts at tick k + delay_ticks.

    Args:
        dt: command period [s].
        q0: initial joint positions [rad] (also fills the delay line): an array, or a float
            for a single position (the 1-D loop) [m or rad].
        kind: ``"ideal"`` or ``"lag"``.
        tau: time constant of the lag [s] (required for ``"lag"``).
        delay_ticks: transport delay [ticks].
    """

    def __init__(
        self,
        dt: float,
        q0: np.ndarray,
        kind: str = "ideal",
        tau: float | None = None,
        delay_ticks: int = 0,
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.kind = one_of("kind", kind, SERVO_KINDS)
        if self.kind == "lag":
            if tau is None:
                raise InvalidParameter("tau", tau, "> 0 [s]", "a lag servo needs a time constant")
            self.tau: float | None = positive("tau", tau, "s")
            self._gain = 1.0 - math.exp(-self.dt / self.tau)
        else:
            self.tau = None
            self._gain = 1.0
        delay = non_negative("delay_ticks", delay_ticks, "ticks")
        if delay != int(delay):
            raise InvalidParameter("delay_ticks", delay_ticks, "a whole number of ticks >= 0")
        self.delay_ticks = int(delay)
        self.reset(q0)

    def reset(self, q0: np.ndarray | float) -> None:
        """Put the joints at ``q0`` [rad], at rest, with the delay line holding ``q0``."""
        self._ideal = self.kind == "ideal"
        self._scalar = isinstance(q0, float | int) and not isinstance(q0, bool)
        self._head = 0
        if self._scalar:
            self.q = finite("q0", q0)
            self._line = [self.q] * (self.delay_ticks + 1)
            return
        q0 = finite_array("q0", q0)
        if q0.ndim != 1:
            raise InvalidParameter("q0", q0, "a 1-D array of joint positions [rad]")
        self.q = q0.copy()
        self._line = [q0.copy() for _ in range(self.delay_ticks + 1)]  # ring of commands

    def step(self, q_cmd: np.ndarray | float) -> np.ndarray | float:
        """Send this tick's command ``q_cmd`` [rad]; return the joint positions after it."""
        if self._scalar:  # plain floats: this runs every tick of the 1-D loop
            line = self._line
            line[self._head] = q_cmd
            self._head = head = (self._head + 1) % len(line)
            if self._ideal:
                self.q = line[head]
            else:
                self.q += self._gain * (line[head] - self.q)
            return self.q
        line = self._line
        line[self._head] = np.array(q_cmd, dtype=float)  # a copy: the caller may reuse q_cmd
        self._head = (self._head + 1) % len(line)
        q_target = line[self._head]  # the command sent delay_ticks ticks ago
        if self._ideal:
            self.q = q_target  # the ring's own copy, replaced (never changed) when reused
        else:
            self.q += self._gain * (q_target - self.q)
        return self.q.copy()
