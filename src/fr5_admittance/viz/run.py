"""Polishing run to meshcat: the live view during a run, the HTML replay after it.

The glue between an :class:`~fr5_admittance.runner.Runner` (or its saved log) and
:class:`~fr5_admittance.viz.scene.PolishScene`.

Force error sign: ``force_error = force_measured - force_desired`` [N], so a positive error
(red on the diverging map) means the tool presses harder than asked, a negative one (blue)
means too little force.
"""

from __future__ import annotations

import contextlib
import io
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import meshcat
import numpy as np

from ..errors import Fr5AdmittanceError
from ..planning import Phase
from ..world.surface import Surface
from .live import DEFAULT_LIVE_PERIOD, LiveView
from .replay import REPLAY_KEYS, replay
from .scene import PolishScene

__all__ = [
    "LoopLiveView",
    "CLIM_PERCENTILE",
    "MESH_CELL",
    "MESH_MARGIN",
    "error_clim",
    "live_view_for",
    "planned_points",
    "local_visualizer",
    "replay_arrays",
    "replay_loop",
    "replay_to_html",
    "workpiece_mesh",
]

#: Margin of the drawn workpiece around the path's extent, in the part frame [m].
MESH_MARGIN = 0.05
#: Target mesh cell size [m]: 5 mm resolves the paper's 0.2 m sine wavelength and a 0.3 m
#: cylinder smoothly; cells are capped at :data:`MAX_MESH_CELLS` per side.
MESH_CELL = 0.005
MAX_MESH_CELLS = 200
#: Planned-path vertices sent to meshcat at most (a 0.1 ms run has ~70k ticks).
MAX_PATH_POINTS = 4000
#: Log rows a replay reads at most (every s-th row of a longer log; it shows ~30 a second).
REPLAY_ROWS = 200_000
#: The colour map's ends are this percentile of |force error| while polishing: the first
#: touch (error = -F_d) would otherwise wash out every steady-state deviation.
CLIM_PERCENTILE = 99.0


def local_visualizer() -> meshcat.Visualizer:
    """Start a local meshcat server (127.0.0.1) without meshcat's banner on stdout."""
    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer()


def _stop_server(visualizer: meshcat.Visualizer) -> None:
    proc = getattr(visualizer.window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()


def workpiece_mesh(
    surface: Surface, points_world: np.ndarray, margin: float = MESH_MARGIN
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate ``surface`` over the part-frame extent of ``points_world`` plus ``margin``.

    Args:
        surface: the surface to draw (the real one, which the tool touches).
        points_world: (N, 3) points the mesh must cover, e.g. the planned path [m].
        margin: extra border on every side [m].

    Returns:
        ``(vertices (V, 3) [m] world, faces (F, 3) int)``.
    """
    points = np.asarray(points_world, dtype=float).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    if len(points) == 0:
        raise Fr5AdmittanceError("no finite path points to frame the workpiece mesh with")
    part = surface.to_part(points)
    low = part[:, :2].min(axis=0) - margin
    high = part[:, :2].max(axis=0) + margin
    cells = [
        int(min(max(math.ceil((h - lo) / MESH_CELL), 2), MAX_MESH_CELLS))
        for lo, h in zip(low, high, strict=True)
    ]
    return surface.mesh((low[0], high[0], low[1], high[1]), tuple(cells))


def replay_arrays(channels: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Return the arrays :func:`~fr5_admittance.viz.replay.replay` reads, from log channels.

    Adds ``force_error = force_measured - force_desired`` [N].

    Raises:
        Fr5AdmittanceError: a channel is missing or the log holds no tick.
    """
    needed = [k for k in REPLAY_KEYS if k != "force_error"] + ["force_measured", "force_desired"]
    missing = [k for k in needed if k not in channels]
    if missing:
        raise Fr5AdmittanceError(f"the log has no channel {', '.join(missing)}")
    if len(channels["t"]) == 0:
        raise Fr5AdmittanceError("the log holds no tick")
    arrays = {k: np.asarray(channels[k], dtype=float) for k in needed}
    arrays["force_error"] = arrays["force_measured"] - arrays["force_desired"]
    if "phase" in channels:
        arrays["phase"] = np.asarray(channels["phase"])
    return arrays


def error_clim(arrays: Mapping[str, np.ndarray]) -> float | None:
    """Return the force error at the colour map's ends [N], or None for the replay default.

    The :data:`CLIM_PERCENTILE` of |error| over the polishing phase, when the log has one.
    """
    if "phase" not in arrays:
        return None
    polish = np.asarray(arrays["phase"]) == int(Phase.POLISH)
    if not np.any(polish):
        return None
    clim = float(np.percentile(np.abs(arrays["force_error"][polish]), CLIM_PERCENTILE))
    return clim if clim > 0.0 else None


class LoopLiveView:
    """``on_tick`` callback for :meth:`Runner.run` that draws the run in meshcat as it goes.

    Args:
        scene: the scene (arm, workpiece, planned path already drawn).
        every_s: run time between two sent frames [s].
    """

    def __init__(
        self, scene: PolishScene, every_s: float = DEFAULT_LIVE_PERIOD, dt: float = 0.0
    ) -> None:
        self.scene = scene
        self.view = LiveView(scene, every_s)
        self.dt = dt  # the control period [s], for the cheap check of the tick's time
        self._due = -math.inf

    def __call__(self, tick: int, log: Any) -> None:
        """Send tick ``tick`` of the loop's log if it is due (~30 per simulated s)."""
        t = tick * self.dt if self.dt else None
        if t is not None and t < self._due:  # cheap pre-check: this runs every control tick
            return
        row = log.latest()
        t = float(row["t"])
        if t < self._due:
            return
        error = float(row["force_measured"] - row["force_desired"])
        self.view.update(t, np.asarray(row["q"]), np.asarray(row["force_world"]), error)
        self._due = t + 0.999 * self.view.every_s

    @property
    def url(self) -> str:
        """The meshcat page to open in a browser."""
        return self.scene.vis.url()

    def close(self) -> None:
        """Stop the meshcat server."""
        _stop_server(self.scene.vis)


def live_view_for(
    loop: Any, visualizer: meshcat.Visualizer | None = None, every_s: float = DEFAULT_LIVE_PERIOD
) -> LoopLiveView:
    """Open a scene for ``loop`` (workpiece, planned path, arm) and return its ``on_tick``.

    Args:
        loop: a built :class:`~fr5_admittance.runner.Runner`.
        visualizer: a meshcat visualizer; ``None`` starts a local server and prints its URL
            on stderr.
        every_s: run time between two sent frames [s].
    """
    owned = visualizer is None
    vis = local_visualizer() if owned else visualizer
    scene = PolishScene(loop.robot, vis, tool_frame=loop.tool_frame)
    planned = planned_points(loop.path, MAX_PATH_POINTS)
    scene.add_workpiece(*workpiece_mesh(loop.workpiece.actual, planned))
    scene.add_planned_path(planned)
    scene.set_state(loop.q0)
    if owned:
        print(f"meshcat live view: {vis.url()}", file=sys.stderr)
    return LoopLiveView(scene, every_s, loop.dt)


def planned_points(path: Any, most: int) -> np.ndarray:
    """Return at most ``most`` (+1) points of a planned path: evenly spaced, and its last.

    The path is read window by window: a long path is never held whole.
    """
    step = max(1, math.ceil(len(path) / most))
    parts = [w.p_world[(-w.start) % step :: step] for w in path.windows()]
    if (len(path) - 1) % step:
        parts.append(path.window(len(path) - 1, len(path)).p_world)
    return np.vstack(parts)


def replay_to_html(
    arrays: Mapping[str, np.ndarray], robot: Any, surface: Surface, html_path: str | Path
) -> Path:
    """Write one self-contained HTML replay of a run's arrays (see :func:`replay_arrays`)."""
    mesh = workpiece_mesh(surface, arrays["p_tip_planned"])
    vis = local_visualizer()
    try:
        replay(arrays, robot, mesh, html_out=html_path, visualizer=vis, clim=error_clim(arrays))
    finally:
        _stop_server(vis)
    return Path(html_path)


def replay_loop(loop: Any, html_path: str | Path) -> Path:
    """Write the finished (or interrupted) run of ``loop`` as one self-contained HTML replay.

    Args:
        loop: an :class:`~fr5_admittance.runner.Runner` that has run.
        html_path: the HTML file to write; parent folders are created.

    Returns:
        The path written.
    """
    arrays = replay_arrays(loop.log.sampled(REPLAY_ROWS))
    return replay_to_html(arrays, loop.robot, loop.workpiece.actual, html_path)
