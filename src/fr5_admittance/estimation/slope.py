"""The real surface's slope under the tool and its rate, tracked without lag on a steady turn.

The slope ``s`` of the real surface against the planned one follows from a normal ``n``
(unit, world axes) and the planned normal ``p``: ``s = p - n / (n . p)``, a vector tangent to
the planned surface (its height along ``p`` rises by ``s . dy`` over a tangential step
``dy``). :class:`SlopeTracker` follows the slope of each tick's reading with a third-order
tracking filter (an alpha-beta-gamma filter: the slope, its rate ``s'`` and its second
derivative), which tracks a slope turning steadily, or with a steady second derivative, with
no lag (a first-order low-pass lags it by its time constant: a degree on the paper's sine).

Its three poles sit at ``rho = exp(-dt / memory - slide / length)`` for a tick in which the
tool slid ``slide``: the filter spans about ``length`` of the surface while the tool slides,
or the estimator's memory when it hardly does. The slope changes as the tool slides over the
part's curvature, so a span of surface holds the curvature resolved whatever the feed, and
a slower feed averages more readings over it (less noise); a tool at rest (a dwell) is
averaged over the memory.
"""

from __future__ import annotations

import math

from .._checks import positive

__all__ = ["SlopeTracker"]


class SlopeTracker:
    """Third-order tracking filter on the surface's slope (see the module doc).

    Args:
        dt: sampling period [s].
        memory: time the filter spans with the tool at rest [s], > 0.
        length: length of surface it spans while the tool slides [m], > 0.
        min_cosine: smallest ``n . p`` divided by (a normal almost in the plan).

    Attributes:
        slope: ``s`` (three floats, world axes) [-].
        rate: ``s'`` [1/s].
        tracking: whether a reading has been taken since the last :meth:`reset`.
    """

    def __init__(self, dt: float, memory: float, length: float, min_cosine: float) -> None:
        self.dt = positive("dt", dt, "s")
        self.memory = positive("memory", memory, "s")
        self.length = positive("length", length, "m")
        self.min_cosine = positive("min_cosine", min_cosine)
        self.reset()

    def gains(self, slide: float) -> tuple[float, float, float]:
        """The filter's gains ``(alpha, beta, gamma)`` for a tick that slid ``slide`` [m].

        The predict-correct form ``x += alpha r``, ``x' += beta / dt r``,
        ``x'' += 2 gamma / dt^2 r`` has its triple pole at ``rho``.
        """
        rho = math.exp(-self.dt / self.memory - slide / self.length)
        alpha = 1.0 - rho**3
        gamma = 0.5 * (1.0 - rho) ** 3
        return alpha, 3.0 * (1.0 - rho) - alpha - gamma, gamma

    def reset(self) -> None:
        """Forget the slope: the next reading starts the track, at rest."""
        self.slope = (0.0, 0.0, 0.0)
        self.rate = (0.0, 0.0, 0.0)
        self._accel = (0.0, 0.0, 0.0)
        self.tracking = False

    def slope_of(
        self, normal: tuple[float, float, float], n_planned: tuple[float, float, float]
    ) -> tuple[float, float, float]:
        """The slope ``p - n / (n . p)`` of ``normal`` against ``n_planned``."""
        nx, ny, nz = normal
        px, py, pz = n_planned
        cosine = max(nx * px + ny * py + nz * pz, self.min_cosine)
        return px - nx / cosine, py - ny / cosine, pz - nz / cosine

    def update(
        self,
        normal: tuple[float, float, float],
        n_planned: tuple[float, float, float],
        slide: float,
    ) -> tuple[float, float, float]:
        """Take one tick's normal reading (unit, world axes); return the slope tracked.

        Args:
            normal: the reading's normal.
            n_planned: the planned normal.
            slide: how far the tool slid along the surface this tick [m].
        """
        u0, u1, u2 = self.slope_of(normal, n_planned)
        if not self.tracking:
            self.slope, self.tracking = (u0, u1, u2), True
            return self.slope
        dt = self.dt
        alpha, beta, gamma = self.gains(slide)
        beta, gamma = beta / dt, 2.0 * gamma / (dt * dt)
        (s0, s1, s2), (r0, r1, r2), (a0, a1, a2) = self.slope, self.rate, self._accel
        # predict over the tick (plain floats: this runs every tick)
        half = 0.5 * dt
        s0, s1, s2 = (
            s0 + (r0 + half * a0) * dt,
            s1 + (r1 + half * a1) * dt,
            s2 + (r2 + half * a2) * dt,
        )
        r0, r1, r2 = r0 + a0 * dt, r1 + a1 * dt, r2 + a2 * dt
        # correct on the reading
        e0, e1, e2 = u0 - s0, u1 - s1, u2 - s2
        self.slope = (s0 + alpha * e0, s1 + alpha * e1, s2 + alpha * e2)
        self.rate = (r0 + beta * e0, r1 + beta * e1, r2 + beta * e2)
        self._accel = (a0 + gamma * e0, a1 + gamma * e1, a2 + gamma * e2)
        return self.slope
