"""A six-axis force/torque sensor model: frame change, bias and drift, noise, delay, low-pass.

Sign convention: the sensor reports the wrench the environment exerts ON THE TOOL, expressed
in the sensor frame (moments about the sensor origin). The tool's z axis points into the
surface, so a pressing contact pushes the tool back along -z and reads ``F_z < 0`` (the
paper's ``F_d = -10 N``). :func:`pressing_force` returns ``-F_z``, positive when pressing; the
controllers work with that, so this module owns the sign change.

Pipeline per tick: rotate into the sensor frame -> transport delay (``delay_ticks``) -> add
bias (+ drift) and white noise -> first-order low-pass (the sensor's own filter) -> optional
``corrupt`` hook (fault injection).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._checks import finite_array, non_negative, positive
from ..errors import InvalidParameter

__all__ = ["ForceTorqueSensor", "pressing_force"]

NOISE_BLOCK_TICKS = 4096  # [-] noise drawn in blocks: one RNG call per block, not per tick

Corruption = Callable[[int, np.ndarray], np.ndarray]


def pressing_force(wrench_sensor: np.ndarray) -> float:
    """Return the pressing force [N] along the tool z axis: ``-F_z``, positive when pressing."""
    return -wrench_sensor.item(2)


def _six(name: str, value: object) -> np.ndarray:
    array = finite_array(name, value)
    if array.shape == ():
        return np.full(6, float(array))
    if array.shape != (6,):
        raise InvalidParameter(name, value, "a number or an array of shape (6,)")
    return array.copy()


class ForceTorqueSensor:
    """A six-axis F/T sensor sampled once per control tick.

    Args:
        dt: sampling (control) period [s].
        noise_std_force: standard deviation of the force noise [N] per axis.
        noise_std_torque: standard deviation of the torque noise [N m] per axis.
        bias: constant offset (6,) [N, N m] added to the reading (a number: all axes).
        delay_ticks: transport delay [ticks]; the reading at tick k shows tick k - delay.
        cutoff_hz: cut-off [Hz] of the first-order low-pass, ``None`` for none.
        bias_drift_rate: drift (6,) [N/s, N m/s] of the bias (a number: all axes).
        seed: seed of the noise generator.

    Attributes:
        corrupt: ``None`` or ``corrupt(tick, wrench_sensor) -> wrench_sensor``, applied last
            (fault injection: spikes, saturation, a stuck channel, ...).
    """

    def __init__(
        self,
        dt: float,
        noise_std_force: float = 0.0,
        noise_std_torque: float = 0.0,
        bias: object = 0.0,
        delay_ticks: int = 0,
        cutoff_hz: float | None = None,
        bias_drift_rate: object = 0.0,
        seed: int | None = None,
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.noise_std = np.array(
            [non_negative("noise_std_force", noise_std_force, "N")] * 3
            + [non_negative("noise_std_torque", noise_std_torque, "N m")] * 3
        )
        self.bias = _six("bias", bias)
        self.bias_drift_rate = bias_drift_rate
        delay = non_negative("delay_ticks", delay_ticks, "ticks")
        if delay != int(delay):
            raise InvalidParameter("delay_ticks", delay_ticks, "a whole number of ticks >= 0")
        self.delay_ticks = int(delay)
        self.cutoff_hz = None if cutoff_hz is None else positive("cutoff_hz", cutoff_hz, "Hz")
        # exact discretisation of y' = (x - y) / tau for x held over a tick
        self._alpha = (
            1.0
            if self.cutoff_hz is None
            else 1.0 - math.exp(-2.0 * math.pi * self.cutoff_hz * self.dt)
        )
        self._noisy = bool(np.any(self.noise_std > 0.0))
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        self.corrupt: Corruption | None = None
        self.reset()

    @property
    def bias(self) -> np.ndarray:
        """Constant offset (6,) [N, N m] added to the reading (a copy; set it to change it)."""
        return np.array(self._bias)

    @bias.setter
    def bias(self, value: object) -> None:
        self._bias = tuple(_six("bias", value).tolist())

    @property
    def bias_drift_rate(self) -> np.ndarray:
        """Drift (6,) [N/s, N m/s] of the bias since it was set (settable: a fault injection).

        Setting it folds the drift so far into :attr:`bias`, so the reading does not jump.
        """
        return self._bias_drift_rate.copy()

    @bias_drift_rate.setter
    def bias_drift_rate(self, rate: object) -> None:
        rate = _six("bias_drift_rate", rate)
        if getattr(self, "_drifting", False):
            self.bias = (
                self.bias + (self.tick - self._drift_start) * self.dt * self._bias_drift_rate
            )
        self._bias_drift_rate = rate
        self._drift_rate = tuple(rate.tolist())
        self._drift_start = getattr(self, "tick", 0)
        self._drifting = bool(np.any(rate))

    @property
    def time_constant(self) -> float | None:
        """Time constant [s] of the low-pass, ``1 / (2 pi cutoff_hz)``, or ``None``."""
        return None if self.cutoff_hz is None else 1.0 / (2.0 * math.pi * self.cutoff_hz)

    def reset(self, wrench_sensor: object = None) -> None:
        """Restart at tick 0 with the delay line and filter holding ``wrench_sensor`` (6,).

        A seeded sensor restarts its noise too: every run from a reset sees the same noise,
        whatever the sensor read before (a payload identification, an earlier run).
        """
        if self.seed is not None:
            self._rng = np.random.default_rng(self.seed)
        start = np.zeros(6) if wrench_sensor is None else _six("wrench_sensor", wrench_sensor)
        self.tick = 0
        self._drift_start = 0
        # Per-tick state as Python floats: on six numbers, float arithmetic costs a fraction
        # of one NumPy call, and this runs every control tick.
        self._line = [tuple(start.tolist())] * (self.delay_ticks + 1)  # ring of readings
        self._head = 0
        self._filtered = tuple(start.tolist())
        self._noise: list[list[float]] = []
        self._noise_index = 0

    def add_bias(self, delta: object) -> None:
        """Step the bias by ``delta`` (6,) [N, N m] from now on (fault injection)."""
        self.bias = self.bias + _six("delta", delta)

    def _next_noise(self) -> list[float]:
        if self._noise_index >= len(self._noise):
            block = self._rng.standard_normal((NOISE_BLOCK_TICKS, 6)) * self.noise_std
            self._noise = block.tolist()
            self._noise_index = 0
        noise = self._noise[self._noise_index]
        self._noise_index += 1
        return noise

    def measure(self, wrench_world: object, R_world_sensor: np.ndarray) -> np.ndarray:
        """Return this tick's reading (6,) ``[F, M]`` [N, N m] in the sensor frame.

        Args:
            wrench_world: the wrench on the tool (6,) (an array or six floats), world-aligned
                axes, moments about the sensor origin.
            R_world_sensor: orientation (3, 3) of the sensor frame in the world.
        """
        w = wrench_world  # an array as floats, inline: a helper's call costs more than this
        fx, fy, fz, mx, my, mz = w.tolist() if isinstance(w, np.ndarray) else w
        (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = R_world_sensor.tolist()
        # [R^T f, R^T m]: the wrench in sensor axes
        line = self._line
        line[self._head] = (
            xx * fx + yx * fy + zx * fz,
            xy * fx + yy * fy + zy * fz,
            xz * fx + yz * fy + zz * fz,
            xx * mx + yx * my + zx * mz,
            xy * mx + yy * my + zy * mz,
            xz * mx + yz * my + zz * mz,
        )
        head = self._head = (self._head + 1) % len(line)
        # line[head]: the oldest entry, delay_ticks ticks ago. Written out channel by channel:
        # six float additions cost a fraction of one NumPy call or comprehension.
        r0, r1, r2, r3, r4, r5 = line[head]
        b0, b1, b2, b3, b4, b5 = self._bias
        r0, r1, r2, r3, r4, r5 = r0 + b0, r1 + b1, r2 + b2, r3 + b3, r4 + b4, r5 + b5
        if self._drifting:
            elapsed = (self.tick - self._drift_start) * self.dt
            d0, d1, d2, d3, d4, d5 = self._drift_rate
            r0, r1, r2 = r0 + elapsed * d0, r1 + elapsed * d1, r2 + elapsed * d2
            r3, r4, r5 = r3 + elapsed * d3, r4 + elapsed * d4, r5 + elapsed * d5
        if self._noisy:
            n0, n1, n2, n3, n4, n5 = self._next_noise()
            r0, r1, r2, r3, r4, r5 = r0 + n0, r1 + n1, r2 + n2, r3 + n3, r4 + n4, r5 + n5
        if self._alpha < 1.0:
            a = self._alpha
            f0, f1, f2, f3, f4, f5 = self._filtered
            r0, r1, r2 = f0 + a * (r0 - f0), f1 + a * (r1 - f1), f2 + a * (r2 - f2)
            r3, r4, r5 = f3 + a * (r3 - f3), f4 + a * (r4 - f4), f5 + a * (r5 - f5)
        raw = self._filtered = (r0, r1, r2, r3, r4, r5)
        reading = np.array(raw)
        self.tick += 1
        if self.corrupt is not None:
            reading = np.asarray(self.corrupt(self.tick - 1, reading), dtype=float)
        return reading
