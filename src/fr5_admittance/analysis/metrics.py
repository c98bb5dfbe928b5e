"""Force-tracking metrics: arrays in, a small dataclass out.

Used for the paper's 1-D runs and for the whole-arm loop alike, so nothing here knows about a
controller or a robot. Forces are positive when pressing; the target is the desired force
(a constant, or one value per sample when the setpoint itself moves).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import finite_array, positive
from ..errors import InvalidParameter

__all__ = [
    "RISE_HIGH",
    "RISE_LOW",
    "REACH_FRACTION",
    "SETTLING_BAND",
    "ForceMetrics",
    "StepMetrics",
    "force_metrics",
    "step_metrics",
]

#: Settling band as a fraction of the target (the usual 2 % criterion).
SETTLING_BAND = 0.02
#: Rise time runs from this fraction of the target ...
RISE_LOW = 0.10
#: ... to this one (the usual 10-90 % rise time).
RISE_HIGH = 0.90
#: A step response has "reached" its target at this fraction of it (used for the TD, Fig. 5).
REACH_FRACTION = 0.99


@dataclass(frozen=True)
class ForceMetrics:
    """Summary of one force-tracking run.

    Times are measured from the first sample. ``None`` means "never happened in this signal".

    Attributes:
        peak: largest force [N].
        overshoot: ``peak - final target``, floored at 0 [N].
        steady_state_band: max ``|F - F_d|`` over the final window [N].
        rms: RMS of ``F - F_d`` over the final window (not the whole run) [N].
        settling_time: first time after which ``|F - F_d|`` stays within
            ``SETTLING_BAND * F_d`` to the end [s]; ``None`` if the last sample is outside.
        rise_time: time from first reaching ``RISE_LOW * F_d`` to first reaching
            ``RISE_HIGH * F_d`` [s]; ``None`` if the force never reaches the upper level.
        steady_window: length of the final window the band and RMS use [s].
    """

    peak: float
    overshoot: float
    steady_state_band: float
    rms: float
    settling_time: float | None
    rise_time: float | None
    steady_window: float

    def as_dict(self) -> dict[str, float | None]:
        """Return the metrics as a plain dict (JSON-ready; ``None`` stays ``None``)."""
        return asdict(self)


@dataclass(frozen=True)
class StepMetrics:
    """How a shaped setpoint (e.g. the TD's output) reaches a step target.

    Attributes:
        reach_time: first time the signal reaches ``REACH_FRACTION`` of the step [s], from
            the first sample; ``None`` if it never does.
        overshoot: ``(max - target) / target``, floored at 0, as a fraction of the step [-].
    """

    reach_time: float | None
    overshoot: float

    def as_dict(self) -> dict[str, float | None]:
        """Return the metrics as a plain dict (JSON-ready)."""
        return asdict(self)


def force_metrics(
    t: object,
    force: object,
    target: object,
    steady_window: float,
) -> ForceMetrics:
    """Compute :class:`ForceMetrics` for one run.

    Args:
        t: sample times [s], strictly increasing, at least 2 samples.
        force: measured force per sample [N] (positive when pressing).
        target: desired force [N], > 0: a number or one value per sample; overshoot, rise and
            the settling band use the final value.
        steady_window: length of the final window for the band and RMS [s], > 0 and no longer
            than the signal.

    Returns:
        The metrics.

    Raises:
        InvalidParameter: empty, mismatched, non-finite or too short signals, a target that is
            not positive, or a window that does not fit.
    """
    times, values = _signal(t, force, "force")
    goal = _target(target, values.size)
    final = float(goal[-1])
    window = positive("steady_window", steady_window, "s")
    span = times[-1] - times[0]
    if window > span:
        raise InvalidParameter(
            "steady_window", steady_window, f"<= the signal's length {span:g} [s]"
        )
    error = values - goal
    in_window = times >= times[-1] - window
    if np.count_nonzero(in_window) < 2:
        raise InvalidParameter("steady_window", steady_window, "a window holding >= 2 samples")
    window_error = error[in_window]
    peak = float(np.max(values))
    return ForceMetrics(
        peak=peak,
        overshoot=max(0.0, peak - final),
        steady_state_band=float(np.max(np.abs(window_error))),
        rms=float(np.sqrt(np.mean(window_error**2))),
        settling_time=_settling_time(times, error, SETTLING_BAND * final),
        rise_time=_rise_time(times, values, final),
        steady_window=window,
    )


def step_metrics(t: object, signal: object, target: float) -> StepMetrics:
    """Compute :class:`StepMetrics` for a response starting near 0 towards ``target`` [> 0].

    Args:
        t: sample times [s], strictly increasing, at least 2 samples.
        signal: the response per sample, e.g. the TD output [N].
        target: the step's final value, > 0.

    Returns:
        Reach time and relative overshoot.
    """
    times, values = _signal(t, signal, "signal")
    goal = positive("target", target)
    reached = np.flatnonzero(values >= REACH_FRACTION * goal)
    reach = float(times[reached[0]] - times[0]) if reached.size else None
    overshoot = max(0.0, (float(np.max(values)) - goal) / goal)
    return StepMetrics(reach_time=reach, overshoot=overshoot)


def _signal(t: object, values: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    times = finite_array("t", t)
    data = finite_array(name, values)
    if times.ndim != 1 or times.size < 2:
        raise InvalidParameter("t", f"<{times.size} samples>", "a 1-D array of >= 2 samples")
    if data.shape != times.shape:
        raise InvalidParameter(name, f"<shape {data.shape}>", f"the shape of t, {times.shape}")
    if np.any(np.diff(times) <= 0.0):
        raise InvalidParameter("t", "<not increasing>", "strictly increasing times [s]")
    return times, data


def _target(target: object, size: int) -> np.ndarray:
    goal = finite_array("target", target)
    if goal.ndim == 0:
        goal = np.full(size, float(goal))
    elif goal.shape != (size,):
        raise InvalidParameter("target", f"<shape {goal.shape}>", f"a number or shape ({size},)")
    if goal[-1] <= 0.0:
        raise InvalidParameter("target", float(goal[-1]), "a final value > 0 [N]")
    return goal


def _settling_time(times: np.ndarray, error: np.ndarray, band: float) -> float | None:
    outside = np.flatnonzero(np.abs(error) > band)
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == times.size - 1:
        return None  # still outside the band when the signal ends
    return float(times[last + 1] - times[0])


def _rise_time(times: np.ndarray, values: np.ndarray, final: float) -> float | None:
    low = np.flatnonzero(values >= RISE_LOW * final)
    high = np.flatnonzero(values >= RISE_HIGH * final)
    if high.size == 0:
        return None
    return float(times[high[0]] - times[low[0]])
