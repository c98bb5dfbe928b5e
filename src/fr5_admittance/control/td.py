"""Tracking differentiator (TD): Han's time-optimal setpoint shaper (paper section III, eq. 9).

The TD is a discrete double integrator ``v1 -> v2 -> fhan`` whose acceleration is bounded by
``r``; it drives ``v1`` to the target in minimum time without overshoot. From rest, a step of
size ``v`` settles in about ``2*sqrt(|v|/r)`` [s].

Three forms of the synthesis function live here:

- :func:`fhan`: Han's form (Han 1999; Han 2009, IEEE TIE 56(3)). This is the one to use.
- :func:`fhan_branchless`: Han 2009's equivalent branch-free form built from ``fsg``.
- :func:`fhan_printed`: the paper's eq. 10 as printed, with two misprints (``sign(y)`` in the
  saturated branch and ``|a| > d0`` as the switch). Kept only so a regression test can show that
  it does not converge.
"""

from __future__ import annotations

import math

from .._checks import finite, one_of, positive

__all__ = [
    "R0_UNITS",
    "TrackingDifferentiator",
    "fhan",
    "fhan_branchless",
    "fhan_printed",
]

#: Accepted units of the TD's speed factor ``r0``: acceleration in N/s^2 (the paper's simulation),
#: or per control sample, ``r = r0/dt^2`` (what makes the experiment's r0 = 0.05 sensible).
R0_UNITS = ("N/s^2", "per_sample")


def _sign(x: float) -> float:
    """Return -1, 0 or +1 (``math.copysign`` would give +-1 at zero)."""
    return float(int(x > 0.0) - int(x < 0.0))


def _synthesis(x1: float, x2: float, r: float, h: float) -> tuple[float, float, float, float]:
    """Return ``(a, y, d, d0)`` of Han's synthesis, shared by the correct and printed forms."""
    d = r * h
    d0 = h * d
    y = x1 + h * x2
    if abs(y) > d0:
        a0 = math.sqrt(d * d + 8.0 * r * abs(y))
        a = x2 + 0.5 * (a0 - d) * _sign(y)
    else:
        a = x2 + y / h
    return a, y, d, d0


def fhan(x1: float, x2: float, r: float, h: float) -> float:
    """Han's discrete time-optimal synthesis function (the correct form, not the paper's eq. 10).

    Returns the acceleration that brings the double integrator ``(x1, x2)`` to the origin in
    minimum time with ``|acceleration| <= r``, for sampling step ``h``.

    Args:
        x1: position error, e.g. ``v1 - target`` [N].
        x2: rate [N/s].
        r: acceleration bound [N/s^2], > 0.
        h: filter factor (step of the synthesis) [s], > 0.

    Returns:
        The acceleration command [N/s^2], within ``[-r, r]``.
    """
    a, _, d, _ = _synthesis(x1, x2, r, h)
    if abs(a) > d:
        return -r * _sign(a)
    return -r * a / d


def fhan_printed(x1: float, x2: float, r: float, h: float) -> float:
    """The paper's eq. 10 taken literally. Do not use: it does not converge.

    Differs from :func:`fhan` in the saturated branch (``-r*sign(y)`` instead of
    ``-r*sign(a)``) and in the switch test (``|a| > d0`` instead of ``|a| > d``).

    Args:
        x1: position error [N].
        x2: rate [N/s].
        r: acceleration bound [N/s^2].
        h: filter factor [s].

    Returns:
        The misprinted acceleration command [N/s^2].
    """
    a, y, d, d0 = _synthesis(x1, x2, r, h)
    if abs(a) > d0:
        return -r * _sign(y)
    return -r * a / d


def _fsg(x: float, d: float) -> float:
    """Return 1 inside ``|x| < d``, 0 outside (Han 2009's switching function)."""
    return 0.5 * (_sign(x + d) - _sign(x - d))


def fhan_branchless(x1: float, x2: float, r: float, h: float) -> float:
    """Han 2009's branch-free form of :func:`fhan` (same arguments, same result).

    Uses ``fsg(x, d) = (sign(x + d) - sign(x - d))/2`` with ``d = r*h^2``; its intermediate
    ``a`` is ``h`` times the ``a`` of the branched form.

    Args:
        x1: position error [N].
        x2: rate [N/s].
        r: acceleration bound [N/s^2].
        h: filter factor [s].

    Returns:
        The acceleration command [N/s^2].
    """
    d = r * h * h
    a0 = h * x2
    y = x1 + a0
    a1 = math.sqrt(d * (d + 8.0 * abs(y)))
    a2 = a0 + _sign(y) * (a1 - d) / 2.0
    in_y = _fsg(y, d)
    a = (a0 + y) * in_y + a2 * (1.0 - in_y)
    in_a = _fsg(a, d)
    return -r * (a / d) * in_a - r * _sign(a) * (1.0 - in_a)


class TrackingDifferentiator:
    """Discrete TD of eq. 9: shapes a (step-like) setpoint into a smooth, overshoot-free ramp.

    Per tick: ``f0 = fhan(v1 - target, v2, r, h0)``, ``v1 += dt*v2``, ``v2 += dt*f0``.

    Args:
        r0: speed factor, > 0; in N/s^2, or per sample when ``r0_unit="per_sample"``.
        dt: control period [s], > 0.
        h0: filter factor passed to :func:`fhan` [s], > 0; defaults to ``dt``.
        r0_unit: ``"N/s^2"`` (``r = r0``) or ``"per_sample"`` (``r = r0/dt^2``).
        initial: starting output ``v1`` [N].

    Attributes:
        r: acceleration bound [N/s^2].
        dt: control period [s].
        h0: filter factor [s].
        value: shaped setpoint ``v1`` [N].
        rate: its derivative ``v2`` [N/s].
    """

    def __init__(
        self,
        r0: float,
        dt: float,
        h0: float | None = None,
        r0_unit: str = "N/s^2",
        initial: float = 0.0,
    ) -> None:
        r0 = positive("r0", r0, r0_unit)
        self.dt = positive("dt", dt, "s")
        self.h0 = self.dt if h0 is None else positive("h0", h0, "s")
        self.r0_unit = one_of("r0_unit", r0_unit, R0_UNITS)
        self.r0 = r0
        self.r = r0 if r0_unit == "N/s^2" else r0 / (self.dt * self.dt)
        self.value = finite("initial", initial, "N")
        self.rate = 0.0

    def reset(self, value: float = 0.0, rate: float = 0.0) -> None:
        """Restart from output ``value`` [N] moving at ``rate`` [N/s]."""
        self.value = finite("value", value, "N")
        self.rate = finite("rate", rate, "N/s")

    def step(self, target: float) -> float:
        """Advance one tick towards ``target`` [N]; return the new shaped value ``v1`` [N]."""
        accel = fhan(self.value - target, self.rate, self.r, self.h0)
        # eq. 9 updates v1 with the previous tick's v2, then v2.
        self.value += self.dt * self.rate
        self.rate += self.dt * accel
        return self.value
