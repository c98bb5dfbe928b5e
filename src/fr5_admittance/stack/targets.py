"""The path as the stack reads it each tick: plain lists of one window, refilled as it goes.

A list index costs a fraction of an array index, and this is read every control tick: the
desired force (the set force in the in-contact phases, else 0 N), the phase codes, the
planned orientations, points and outward normals (minus the tool z axis), for one window of
the path and one tick more (the next tick's target). A long path is never held whole.
"""

from __future__ import annotations

import numpy as np

from ..planning import IN_CONTACT_PHASES
from ..planning.path import WINDOW_TICKS, PolishingPath

__all__ = ["PathTargets"]


class PathTargets:
    """Per-tick lookups of a planned path.

    Args:
        path: the planned path.
        force: the set pressing force [N] of its in-contact phases.

    Attributes:
        base: the first tick the lists hold; tick ``k`` is at index ``k - base``.
        force_desired, phase, R_world_tool, p_world, n_out: the lists.
    """

    def __init__(self, path: PolishingPath, force: float) -> None:
        self.path = path
        self.force = force
        self.refill(0)

    def refill(self, start: int) -> None:
        """Hold the ticks from ``start`` on (one window and one tick more)."""
        window = self.path.window(start, start + WINDOW_TICKS + 1)
        pressing = np.isin(window.phase, [int(p) for p in IN_CONTACT_PHASES])
        self.base = start
        self.next_refill = start + WINDOW_TICKS
        self.force_desired = np.where(pressing, self.force, 0.0).tolist()
        self.phase = window.phase.tolist()
        self.R_world_tool = list(window.R_world_tool)  # (3, 3) views
        self.p_world = window.p_world.tolist()
        self.n_out = (-window.R_world_tool[:, :, 2]).tolist()
