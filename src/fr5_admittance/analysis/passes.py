"""Metrics of a run's log pass by pass, and of the tool's axis against the real normal.

:func:`pass_rms` says how a raster's force error changes from one polishing pass to the next
(what learning across passes should shrink); :func:`normal_error_deg` how far the tool axis
was from the real surface's normal (what orientation compliance should shrink). Both read
the plant's truth in the log (the true contact force, the real normal) and the stack's
channels; both take the log as arrays (``log.view()``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..planning.phases import Phase

__all__ = ["normal_error_deg", "pass_rms", "pass_spans"]


def pass_spans(phase: np.ndarray) -> list[tuple[int, int]]:
    """Return ``[(first row, last row + 1), ...]`` of the polishing passes, in order."""
    polish = np.asarray(phase) == int(Phase.POLISH)
    edges = np.diff(np.concatenate(([0], polish.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()
    return list(zip(starts, stops, strict=True))


def pass_rms(log: Mapping[str, np.ndarray], force: float, true: bool = True) -> list[float]:
    """Return the RMS force error [N] of each polishing pass, in order.

    Args:
        log: the run's channels (``phase`` and ``force_tool`` or ``force_measured``).
        force: the set pressing force [N].
        true: use the plant's true force along the tool axis (else the measured one).
    """
    f = np.asarray(log["force_tool" if true else "force_measured"], dtype=float)
    return [float(math.sqrt(np.mean((f[a:b] - force) ** 2))) for a, b in pass_spans(log["phase"])]


def normal_error_deg(
    log: Mapping[str, np.ndarray], after: float = 0.5, threshold: float = 0.5
) -> float | None:
    """Return the RMS angle [deg] between the tool axis and the real normal while in contact.

    Over the ticks whose true contact force is above ``threshold`` [N], from ``after`` [s]
    after the first of them; ``None`` if there are none (or the plant logs no normal).
    """
    force = np.asarray(log["force_tool"], dtype=float)
    touching = np.flatnonzero(force > threshold)
    if touching.size == 0:
        return None
    t = np.asarray(log["t"], dtype=float)
    keep = (force > threshold) & (t >= t[touching[0]] + after)
    axis, normal = np.asarray(log["tool_axis"])[keep], np.asarray(log["normal_true"])[keep]
    if not keep.any() or not np.all(np.isfinite(normal)):
        return None
    cosine = np.clip(np.sum(axis * normal, axis=1), -1.0, 1.0)
    return float(np.degrees(math.sqrt(np.mean(np.arccos(cosine) ** 2))))
