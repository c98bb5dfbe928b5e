"""The servo and sensor between a correction and the force it makes: a model, and loop checks.

Between the correction ``e`` a controller commands and the force reading it gets back lie the
position servo (a transport delay of ``servo_delay`` ticks, then a first-order lag of time
constant ``servo_tau``) and the F/T sensor (a transport delay of ``sensor_delay`` ticks, then
its first-order low-pass); on the arm, 2-4 control periods at 8 ms. :class:`ServoSensorModel`
runs that chain on a controller's own commands (the position the reading will reflect, for a
Smith predictor), discretised exactly as the simulated plant is.

:func:`loop_radius` is the exact stability test of a linear controller closed through that
chain and a spring of stiffness ``k`` on a still surface: the spectral radius of the sampled
loop's transition matrix, built column by column from one tick of the loop (which is linear,
so this is exact). The loop is stable iff the radius is < 1.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import non_negative, positive

__all__ = ["DelayChain", "ServoSensorModel", "chain_from", "loop_radius"]


@dataclass(frozen=True)
class DelayChain:
    """The servo and sensor chain (see the module doc).

    Attributes:
        dt: control period [s].
        servo_delay: servo transport delay [ticks].
        servo_tau: servo lag time constant [s] (0: ideal).
        sensor_delay: sensor transport delay [ticks].
        sensor_cutoff_hz: sensor low-pass cut-off [Hz] (0: none).
    """

    dt: float
    servo_delay: int = 0
    servo_tau: float = 0.0
    sensor_delay: int = 0
    sensor_cutoff_hz: float = 0.0

    def __post_init__(self) -> None:
        positive("dt", self.dt, "s")
        for name in ("servo_delay", "sensor_delay"):
            value = getattr(self, name)
            if non_negative(name, value, "ticks") != int(value):
                raise ValueError(f"{name} must be a whole number of ticks")
        non_negative("servo_tau", self.servo_tau, "s")
        non_negative("sensor_cutoff_hz", self.sensor_cutoff_hz, "Hz")

    @property
    def servo_gain(self) -> float:
        """The lag's gain per tick, ``1 - exp(-dt / tau)`` (1 for an ideal servo)."""
        return 1.0 - math.exp(-self.dt / self.servo_tau) if self.servo_tau > 0.0 else 1.0

    @property
    def sensor_gain(self) -> float:
        """The low-pass's gain per tick (1 without one)."""
        c = self.sensor_cutoff_hz
        return 1.0 - math.exp(-2.0 * math.pi * c * self.dt) if c > 0.0 else 1.0

    @property
    def ticks(self) -> float:
        """The chain's lag in ticks: both delays, the lag's and the filter's time constants."""
        filter_tau = 1.0 / (2.0 * math.pi * self.sensor_cutoff_hz) if self.sensor_cutoff_hz else 0.0
        return 1 + self.servo_delay + self.sensor_delay + (self.servo_tau + filter_tau) / self.dt


def chain_from(settings: Mapping[str, Any], dt: float) -> DelayChain:
    """Return the chain of a scenario's settings (``servo.*``, ``sensor.*``)."""
    lag = settings["servo.kind"] == "lag"
    return DelayChain(
        dt,
        int(settings["servo.delay_ticks"]),
        float(settings["servo.tau"]) if lag else 0.0,
        int(settings["sensor.delay_ticks"]),
        float(settings["sensor.cutoff_hz"]),
    )


class ServoSensorModel:
    """The chain run on commands: the position the force reading will next reflect.

    Each tick, :meth:`step` takes the correction just commanded and returns the position [m]
    that the NEXT tick's force reading will see (servo, then the sensor's delay and filter):
    exactly the simulated plant's timing, on a correction instead of joints.
    """

    def __init__(self, chain: DelayChain) -> None:
        self.chain = chain
        self._a, self._alpha = chain.servo_gain, chain.sensor_gain
        self.reset()

    def reset(self, position: float = 0.0) -> None:
        """Hold ``position`` [m] everywhere in the chain."""
        self._servo = [position] * (self.chain.servo_delay + 1)
        self._sensor = [position] * (self.chain.sensor_delay + 1)
        self._servo_head = self._sensor_head = 0
        self._x = self._x_prev = position
        self.seen = self._seen_prev = position  # the position the present reading reflects

    def step(self, e: float) -> float:
        """Command ``e`` [m]; return the position the next reading will reflect [m]."""
        self._x_prev, self._seen_prev = self._x, self.seen
        line = self._servo
        line[self._servo_head] = e
        self._servo_head = (self._servo_head + 1) % len(line)
        line = self._sensor
        self._sensor_head = (self._sensor_head + 1) % len(line)
        return self._advance()

    def replace_last(self, e: float) -> float:
        """Redo the last :meth:`step` as if ``e`` [m] had been commanded; return as it does."""
        line = self._servo
        line[(self._servo_head - 1) % len(line)] = e
        return self._advance()

    def _advance(self) -> float:
        """The tick after the last command was queued: the servo moves, the sensor reads."""
        line = self._servo
        self._x = self._x_prev + self._a * (line[self._servo_head] - self._x_prev)
        line = self._sensor
        line[(self._sensor_head - 1) % len(line)] = self._x
        self.seen = self._seen_prev + self._alpha * (line[self._sensor_head] - self._seen_prev)
        return self.seen


#: Distance from 1 [-] within which an eigenvalue is a conserved quantity's.
_CONSERVED_TOLERANCE = 1e-9

#: One tick of a linear controller: ``step(state, reading) -> (state', e)``, the reading the
#: pressing force [N] (setpoint 0, surface at 0: the loop's deviations), ``e`` the correction.
ControllerStep = Callable[[np.ndarray, float], tuple[np.ndarray, float]]


def loop_radius(
    step: ControllerStep, states: int, chain: DelayChain, k: float, conserved: int = 0
) -> float:
    """Return the spectral radius of ``step`` closed through ``chain`` and a spring ``k`` [N/m].

    The loop's state: the controller's ``states`` numbers, the servo's queued commands and
    its position, the sensor's queued forces and its filtered reading. Per tick (the plant's
    order): the force of the present position is read through the sensor, the controller
    steps on the reading, the servo moves on the command of ``servo_delay`` ticks ago.

    ``conserved``: how many eigenvalues at exactly 1 belong to quantities the controller
    conserves by construction (two of its states that correct the same offset, whose
    weighted sum never changes: a line of equilibria, not a growing mode); that many
    eigenvalues within 1e-9 of 1 are left out.
    """
    dv, ds = chain.servo_delay, chain.sensor_delay
    a, alpha = chain.servo_gain, chain.sensor_gain
    n = states + dv + 1 + ds + 1

    def tick(s: np.ndarray) -> np.ndarray:
        c = s[:states]
        servo = s[states : states + dv]
        x = s[states + dv]
        sensor = s[states + dv + 1 : states + dv + 1 + ds]
        y = s[-1]
        force = -k * x  # pressing force of the tool at x, the surface at 0
        delayed = sensor[-1] if ds else force
        y = y + alpha * (delayed - y)
        c, e = step(c, y)
        used = servo[-1] if dv else e
        x = x + a * (used - x)
        parts = [c]
        if dv:
            parts.append(np.concatenate(([e], servo[:-1])))
        parts.append([x])
        if ds:
            parts.append(np.concatenate(([force], sensor[:-1])))
        parts.append([y])
        return np.concatenate(parts)

    A = np.column_stack([tick(np.eye(n)[i]) for i in range(n)])
    eigenvalues = list(np.linalg.eigvals(A))
    for _ in range(conserved):
        nearest = min(range(len(eigenvalues)), key=lambda i: abs(eigenvalues[i] - 1.0))
        if abs(eigenvalues[nearest] - 1.0) < _CONSERVED_TOLERANCE:
            eigenvalues.pop(nearest)
    return float(np.max(np.abs(eigenvalues)))
