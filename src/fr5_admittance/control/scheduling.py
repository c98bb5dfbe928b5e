"""Gain scheduling on an estimated stiffness: how fast a controller may believe a softer one.

A controller scheduled on the estimated contact stiffness (its gains, or the penetration it
commands, scale with it) gets a kick when the estimate drops: the same force error suddenly
means a deeper correction. Right after a touch-down the estimate falls from its (stiff, safe)
first guess to the real stiffness within a few ticks; followed at once, that fall drives the
tool in hard. So a scheduled controller follows the estimate up at once (stiffer: gentler)
and down by at most :data:`SOFTEN_PER_TICK` of its present value per tick.
"""

from __future__ import annotations

__all__ = ["SOFTEN_PER_TICK", "soften"]

#: Largest relative fall per tick of the stiffness a controller schedules on [-]: from a first
#: guess 16x too stiff (1e5 for 6000 N/m) to the true value in ~26 ticks, 0.2 s at 8 ms.
SOFTEN_PER_TICK = 0.1


def soften(present: float, estimate: float) -> float:
    """Return the stiffness to schedule on [N/m]: the estimate, falling at a bounded rate."""
    return max(estimate, present * (1.0 - SOFTEN_PER_TICK))
