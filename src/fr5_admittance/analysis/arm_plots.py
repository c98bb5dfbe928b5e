"""Plots of a whole-arm polishing run: force vs time, tool path vs plan, joints vs limits.

Built as Agg figures (no pyplot), so they work headless and leave the caller's backend alone.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_force", "plot_joints", "plot_path", "write_run_plots"]

_DPI = 110
_METADATA = {"Software": None}  # reproducible bytes for unchanged figures


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=_DPI, metadata=_METADATA)
    return path


def plot_force(
    log: Mapping[str, np.ndarray],
    title: str,
    path: Path,
    force_limit: float | None = None,
    event: tuple[float, str] | None = None,
) -> Path:
    """Force along the tool axis (measured and true) with the raw and shaped setpoints.

    Args:
        log: the run's channels.
        title: the figure title.
        path: the PNG to write.
        force_limit: the safety force limit [N], drawn as a red line.
        event: ``(time [s], label)`` of how the run ended early (an abort), a red mark.
    """
    fig = Figure(figsize=(9.0, 4.5))
    ax = fig.subplots()
    t = log["t"]
    ax.plot(t, log["force_measured"], label="measured (sensor)", linewidth=0.8)
    ax.plot(t, log["force_tool"], label="true, along tool axis", linewidth=0.8, alpha=0.8)
    ax.plot(t, log["force_setpoint"], "--", label="setpoint (shaped)", linewidth=1.0)
    ax.plot(t, log["force_desired"], ":", color="k", label="setpoint (raw)", linewidth=1.0)
    if force_limit is not None:
        ax.axhline(force_limit, color="r", linewidth=0.9, label=f"force limit {force_limit:g} N")
    if event is not None:
        when, label = event
        ax.axvline(when, color="r", linestyle="-.", linewidth=1.2, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("pressing force [N]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return _save(fig, path)


def plot_path(log: Mapping[str, np.ndarray], title: str, path: Path) -> Path:
    """Executed tool-tip path beside the planned one: top view and height over time."""
    fig = Figure(figsize=(10.0, 4.5))
    top, side = fig.subplots(1, 2)
    planned, actual = log["p_tip_planned"], log["p_tip"]
    top.plot(planned[:, 0], planned[:, 1], "--", label="planned")
    top.plot(actual[:, 0], actual[:, 1], label="executed", linewidth=0.8)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_aspect("equal", adjustable="datalim")
    top.set_title("top view")
    top.legend()
    top.grid(True, alpha=0.3)
    side.plot(log["t"], planned[:, 2], "--", label="planned")
    side.plot(log["t"], actual[:, 2], label="executed", linewidth=0.8)
    side.set_xlabel("time [s]")
    side.set_ylabel("tool tip z [m]")
    side.set_title("height")
    side.grid(True, alpha=0.3)
    fig.suptitle(title)
    return _save(fig, path)


def plot_joints(
    log: Mapping[str, np.ndarray], lower: np.ndarray, upper: np.ndarray, title: str, path: Path
) -> Path:
    """Each joint's position over time between its two limits."""
    q = log["q"]
    n = q.shape[1]
    fig = Figure(figsize=(10.0, 1.6 * n))
    axes = fig.subplots(n, 1, sharex=True)
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(log["t"], q[:, j], linewidth=0.9)
        ax.axhline(lower[j], color="r", linewidth=0.8)
        ax.axhline(upper[j], color="r", linewidth=0.8)
        ax.set_ylabel(f"q{j + 1} [rad]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title + " (red: limits)")
    return _save(fig, path)


def write_run_plots(
    log: Mapping[str, np.ndarray],
    lower: np.ndarray,
    upper: np.ndarray,
    title: str,
    out: Path,
    force_limit: float | None = None,
    event: tuple[float, str] | None = None,
) -> dict[str, Path]:
    """Write the three plots of a run into ``out``; return ``{name: path}``.

    ``force_limit`` and ``event`` mark the force plot (see :func:`plot_force`).
    """
    return {
        "force": plot_force(log, title, out / "force.png", force_limit, event),
        "path": plot_path(log, title, out / "path.png"),
        "joints": plot_joints(log, lower, upper, title, out / "joints.png"),
    }
