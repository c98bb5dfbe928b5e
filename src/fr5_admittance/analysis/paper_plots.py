"""The paper's figures as PNG files: Fig. 5 (TD responses) and Figs. 7-9 (force tracking).

Figures are built as :class:`matplotlib.figure.Figure` objects rendered by Agg, never through
pyplot, so they work without a display and leave the caller's backend alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["CONTACT_ZOOM", "plot_force_tracking", "plot_td_responses"]

#: Length of the contact transient shown in the lower panel of Figs. 7-9 [s].
CONTACT_ZOOM = 1.5
#: Most points drawn per curve in a full-length panel; longer signals are strided.
_MAX_POINTS = 20_000
#: Figure size [inch] and resolution [dpi]: readable in a README, small in git.
_SIZE = (8.0, 6.0)
_DPI = 110
# PNG metadata left out so regenerating an unchanged figure gives the same bytes.
_METADATA = {"Software": None}


def plot_td_responses(
    responses: Sequence[tuple[float, np.ndarray, np.ndarray]],
    target: float,
    path: str | Path,
) -> Path:
    """Draw Fig. 5: the TD's output for several speed factors.

    Args:
        responses: ``(r0 [N/s^2], t [s], v1 [N])`` per curve.
        target: the step's value [N].
        path: PNG file to write (folders are created).

    Returns:
        The written path.
    """
    fig = Figure(figsize=(_SIZE[0], _SIZE[1] * 0.6))
    ax = fig.subplots()
    for r0, t, value in responses:
        ax.plot(t, value, label=f"r0 = {r0:g} N/s$^2$")
    if responses:
        t_end = max(float(t[-1]) for _, t, _ in responses)
        ax.plot([0.0, t_end], [target, target], "k--", linewidth=0.8, label="f_d")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("TD output v1 [N]")
    ax.set_title("Fig. 5: tracking differentiator, h = 0.01 s")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return _save(fig, path)


def plot_force_tracking(
    title: str,
    runs: Mapping[str, tuple[np.ndarray, np.ndarray]],
    desired: float,
    path: str | Path,
) -> Path:
    """Draw one of Figs. 7-9: contact force of each controller, full run and contact zoom.

    Args:
        title: figure title, e.g. ``"Fig. 9: sine surface"``.
        runs: controller name -> ``(t [s], force [N])``.
        desired: the desired force [N].
        path: PNG file to write (folders are created).

    Returns:
        The written path.
    """
    fig = Figure(figsize=_SIZE)
    full, zoom = fig.subplots(2, 1)
    for name, (t, force) in runs.items():
        stride = max(1, len(t) // _MAX_POINTS)
        full.plot(t[::stride], force[::stride], label=name, linewidth=1.0)
        near = t <= t[0] + CONTACT_ZOOM
        zoom.plot(t[near], force[near], label=name, linewidth=1.0)
    for ax in (full, zoom):
        ax.axhline(desired, color="k", linestyle="--", linewidth=0.8, label="F_d")
        ax.set_ylabel("contact force [N]")
        ax.grid(True, alpha=0.3)
    full.set_title(title)
    full.legend(ncol=4, fontsize="small")
    zoom.set_xlabel("time [s]")
    zoom.set_title(f"first {CONTACT_ZOOM:g} s (contact)", fontsize="medium")
    return _save(fig, path)


def _save(fig: Figure, path: str | Path) -> Path:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.tight_layout()
    fig.savefig(target, dpi=_DPI, metadata=_METADATA)
    return target
