"""Live view: a control loop calls :meth:`LiveView.update` every tick; it sends at ~30 Hz."""

from __future__ import annotations

import numpy as np

from .._checks import finite, positive
from .scene import PolishScene

__all__ = ["DEFAULT_LIVE_PERIOD", "LiveView"]

#: Time between two sent frames, in run (simulated) time [s]: 30 frames per second.
DEFAULT_LIVE_PERIOD = 1.0 / 30.0


class LiveView:
    """Throttle a running loop's states into a :class:`PolishScene`.

    Args:
        scene: the scene to draw into.
        every_s: run time between two sent frames [s].
    """

    def __init__(self, scene: PolishScene, every_s: float = DEFAULT_LIVE_PERIOD) -> None:
        self.scene = scene
        self.every_s = positive("every_s", every_s, "s")
        self.frames_sent = 0
        self._next_t: float | None = None
        self._last_t = -np.inf

    def reset(self) -> None:
        """Forget the schedule: the next :meth:`update` sends."""
        self._next_t = None
        self._last_t = -np.inf

    def update(
        self,
        t: float,
        q: np.ndarray,
        force_world: np.ndarray | None = None,
        force_error: float = 0.0,
    ) -> bool:
        """Send the state if it is due; return whether it was sent.

        Args:
            t: run time [s]; a time before the previous send restarts the schedule.
            q: joint configuration [rad].
            force_world: (3,) contact force at the tool tip, world frame [N].
            force_error: measured minus desired force [N].
        """
        t = finite("t", t, "s")
        restarted = self._next_t is None or t < self._last_t
        if not restarted and t < self._next_t:
            return False
        self.scene.set_state(q, force_world, force_error)
        if restarted or t >= self._next_t + self.every_s:
            self._next_t = t + self.every_s
        else:  # stay on the grid, so a tick that does not divide every_s does not drift
            self._next_t += self.every_s
        self._last_t = t
        self.frames_sent += 1
        return True


def __getattr__(name: str):
    # ``live_view_for`` lives in ``viz.run`` (it imports this module); re-exported lazily.
    if name == "live_view_for":
        from .run import live_view_for

        return live_view_for
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
