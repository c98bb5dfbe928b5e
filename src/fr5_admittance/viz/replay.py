"""Replay a logged polishing run in meshcat, and optionally save it as one HTML file."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import meshcat
import numpy as np

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from .scene import PolishScene

__all__ = ["REPLAY_KEYS", "replay"]

#: Arrays :func:`replay` reads from a log: times [s], joints [rad], tool-tip positions
#: executed and planned (world) [m], contact force at the tip (world) [N], force error [N].
REPLAY_KEYS = ("t", "q", "p_tip", "p_tip_planned", "force_world", "force_error")


def replay(
    log_arrays: Mapping[str, np.ndarray],
    robot: RobotModel,
    surface_mesh: tuple[np.ndarray, np.ndarray],
    html_out: str | Path | None = None,
    visualizer: meshcat.Visualizer | None = None,
    fps: float = 30.0,
    clim: float | None = None,
    tool_frame: str = "tool_tip",
) -> PolishScene:
    """Build the scene of a run: part, planned and executed paths, and the animation.

    Args:
        log_arrays: arrays by name, at least :data:`REPLAY_KEYS` (N samples each).
        robot: the arm that ran.
        surface_mesh: ``(vertices (V, 3) [m] world, faces (F, 3) int)`` of the workpiece,
            e.g. from ``Surface.mesh(...)``.
        html_out: if given, write the self-contained HTML replay there.
        visualizer: a meshcat visualizer; ``None`` starts a local server.
        fps: animation frames per second of run time.
        clim: force error at the ends of the colour map [N]; default max |error|.
        tool_frame: the frame the force arrow sits at.

    Returns:
        The scene (call ``close()`` to stop a server it started).
    """
    missing = [key for key in REPLAY_KEYS if key not in log_arrays]
    if missing:
        raise InvalidParameter("log_arrays", sorted(log_arrays), f"keys including {missing}")
    vertices, faces = surface_mesh
    scene = PolishScene(robot, visualizer, tool_frame=tool_frame)
    scene.add_workpiece(vertices, faces)
    scene.add_planned_path(log_arrays["p_tip_planned"])
    scene.add_executed_path(log_arrays["p_tip"], log_arrays["force_error"], clim)
    scene.animate(
        log_arrays["t"],
        log_arrays["q"],
        log_arrays["force_world"],
        log_arrays["force_error"],
        fps=fps,
    )
    if html_out is not None:
        scene.export_html(html_out)
    return scene
