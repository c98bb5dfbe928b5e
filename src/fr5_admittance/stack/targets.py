"""The path as the stack reads it each tick: plain lists of one window, refilled as it goes.

A list index costs a fraction of an array index, and this is read every control tick: the
desired force (the set force in the in-contact phases, else 0 N), the phase codes, the
planned orientations, points and outward normals (minus the tool z axis), for one window of
the path and one tick more (the next tick's target). A long path is never held whole.

For a real-time loop's sake the first window is long and planned before the first tick
(:data:`FIRST_TICKS`: every shipped scenario's whole path), the ones after it short
(:data:`TARGET_TICKS`). A window's orientations are planned in one go, about 1 ms plus 3 to
4 us a tick on a slow 2-core VM: a long window planned mid-run (65,536 ticks, once every 8.7
minutes at 8 ms) stalled a quarter of a second, past the watchdog of the period. And the
points and normals are tuples: the garbage collector's full passes visit every list and
every object a list holds (that window in lists of lists made a full pass cost tens of
milliseconds); a tuple of floats is left out of them once it has survived one.

Where each tick is on the strip of polishing passes, for controllers that learn from one pass
to the next: the pass (the POLISH spans in order, 0, 1, ...), its direction (+1 along the
first pass, -1 against it) and the arc position along the strip, the distance from the first
pass's start along its direction (so the same spot of the part has the same arc position on
every pass, whichever way the pass runs). Off the passes: NaN, -1 and 0.
"""

from __future__ import annotations

import math

import numpy as np

from ..planning import IN_CONTACT_PHASES, Phase
from ..planning.path import WINDOW_TICKS, PolishingPath

__all__ = ["FIRST_TICKS", "TARGET_TICKS", "PathTargets"]

#: Ticks of the first window, planned when the stack is reset (before the run's clock).
FIRST_TICKS = WINDOW_TICKS
#: Ticks of each later window, planned mid-run (8 s at the FR5's 8 ms period): its stall
#: stays a fraction of a period, its cost per tick what a longer window's is.
TARGET_TICKS = 1024


class PathTargets:
    """Per-tick lookups of a planned path.

    Args:
        path: the planned path.
        force: the set pressing force [N] of its in-contact phases.

    Attributes:
        base: the first tick the lists hold; tick ``k`` is at index ``k - base``.
        force_desired, phase, R_world_tool, p_world, n_out: the lists.
        arc, pass_index, pass_direction: where each tick is on the strip of passes.
    """

    def __init__(self, path: PolishingPath, force: float) -> None:
        self.path = path
        self.force = force
        self._passes = _passes(path)
        self.refill(0, FIRST_TICKS)

    def refill(self, start: int, ticks: int = TARGET_TICKS) -> None:
        """Hold ``ticks`` ticks from ``start`` on, and one tick more (the next target)."""
        window = self.path.window(start, start + ticks + 1)
        pressing = np.isin(window.phase, [int(p) for p in IN_CONTACT_PHASES])
        self.base = start
        self.next_refill = start + ticks
        self.force_desired = np.where(pressing, self.force, 0.0).tolist()
        self.phase = window.phase.tolist()
        self.R_world_tool = list(window.R_world_tool)  # (3, 3) views
        self.p_world = list(map(tuple, window.p_world.tolist()))
        self.n_out = list(map(tuple, (-window.R_world_tool[:, :, 2]).tolist()))
        n = window.phase.shape[0]
        arc = np.full(n, math.nan)
        index = np.full(n, -1, dtype=np.int64)
        direction = np.zeros(n, dtype=np.int64)
        if self._passes:
            origin, u, spans = self._passes
            for j, (a, b, sign) in enumerate(spans):
                lo, hi = max(a, start) - start, min(b, start + n) - start
                if hi > lo:
                    arc[lo:hi] = (window.p_world[lo:hi] - origin) @ u
                    index[lo:hi] = j
                    direction[lo:hi] = sign
        self.arc = arc.tolist()
        self.pass_index = index.tolist()
        self.pass_direction = direction.tolist()


def _passes(path: PolishingPath) -> tuple | None:
    """Return ``(origin, direction, [(first tick, last tick + 1, +-1), ...])`` of the passes."""
    spans = [(a, b) for phase, a, b in path.phase_spans() if phase == Phase.POLISH]
    if not spans:
        return None

    def point(k: int) -> np.ndarray:
        return np.array(path.window(k, k + 1, orient=False).p_world[0])

    a, b = spans[0]
    origin = point(a)
    u = point(b - 1) - origin
    length = float(np.linalg.norm(u))
    if length == 0.0:
        return None
    u = u / length
    signed = []
    for a, b in spans:
        run = float((point(b - 1) - point(a)) @ u)
        signed.append((a, b, 1 if run >= 0.0 else -1))
    return origin, u, signed
