"""The metrics of one whole-arm run, accumulated block by block as its log is written.

A run's log can be longer than memory (it is then streamed to disk), so the metrics are not
computed from whole arrays at the end: :class:`RunMetrics` takes the log's channels a block
of ticks at a time and keeps only running sums, extremes and first / last times. The result
equals :func:`~fr5_admittance.analysis.metrics.force_metrics` on the whole arrays (tests
check it), and says ``None`` for what a run did not get to: a steady window it did not
reach, a force it never settled at, a phase it never polished in.

Force metrics use the pressing phases (first touch to the end of the last pass); the steady
window is the last ``steady_window`` seconds of the *planned* pressing phases, so a run that
stopped early has no steady band rather than a band over whatever it ran last.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..planning.phases import Phase
from .metrics import RISE_HIGH, RISE_LOW, SETTLING_BAND

__all__ = ["DEFAULT_STEADY_WINDOW", "FORCE_METRIC_PHASES", "IK_TIME_BINS", "RunMetrics"]

#: Phases whose force counts in the force metrics: from the first touch to the end of the
#: last pass, i.e. pressing with the set force (the initial overshoot included).
FORCE_METRIC_PHASES = (Phase.CONTACT, Phase.LEAD_IN, Phase.POLISH, Phase.STEPOVER)
#: Final window [s] of the pressing phases for the steady-state band and RMS, by default.
DEFAULT_STEADY_WINDOW = 5.0

#: Bin edges [us] of the IK-time histogram: 0.5 % wide from 0.1 us to 100 s, so a run of any
#: length reports its median and p99 to within 0.5 % in bounded memory.
IK_TIME_BINS = np.geomspace(0.1, 1e8, int(math.log(1e9) / math.log(1.005)) + 1)


class RunMetrics:
    """Running metrics of one polishing run.

    Args:
        force: the set pressing force [N] (> 0).
        pressing_codes: phase codes whose ticks count in the force metrics.
        polish_code: phase code of the polishing passes (path error).
        pressing_end_time: time [s] of the planned last pressing tick.
        steady_window: length [s] of the final window for the band and RMS.
        lower, upper, velocity: the robot's joint limits [rad, rad/s].
        forces_only: keep only the force metrics (peak, overshoot, band, RMS, settling and
            rise time); the others are ``None`` (the true-force metrics: their path, joints
            and IK times are the run's own).
    """

    def __init__(
        self,
        force: float,
        pressing_codes: tuple[int, ...],
        polish_code: int,
        pressing_end_time: float,
        steady_window: float,
        lower: np.ndarray,
        upper: np.ndarray,
        velocity: np.ndarray,
        forces_only: bool = False,
    ) -> None:
        self.force = float(force)
        self.forces_only = bool(forces_only)
        self._pressing = np.asarray(pressing_codes)
        self._polish = int(polish_code)
        self.pressing_end_time = float(pressing_end_time)
        self.steady_window = float(steady_window)
        self._window_start = self.pressing_end_time - self.steady_window
        self._lower, self._upper = np.asarray(lower), np.asarray(upper)
        self._velocity = np.asarray(velocity)
        self._band = SETTLING_BAND * self.force
        self.ticks = 0
        self.last_time: float | None = None
        self._t0: float | None = None  # first pressing tick
        self._last_pressing: float | None = None
        self._peak = -math.inf
        self._rise_low: float | None = None
        self._rise_high: float | None = None
        self._outside_ever = False
        self._outside_pending = False  # the last pressing tick seen was outside the band
        self._settled_at: float | None = None
        self._window_ticks = 0
        self._window_max = 0.0
        self._window_sq = 0.0
        self._polish_ticks = 0
        self._path_sq = 0.0
        self._path_max = 0.0
        self._margin = math.inf
        self._speed = -math.inf
        self._ik_counts = np.zeros(IK_TIME_BINS.size + 1, dtype=np.int64)

    def add(self, block: Mapping[str, np.ndarray]) -> None:
        """Take the next ticks of the run (one row a tick).

        The block holds ``t``, ``phase``, ``force_measured`` (the force the controller used),
        ``force_raw`` (the sensor's reading; the peak is the larger of the two), ``p_tip``,
        ``p_tip_planned``, ``n_planned``, ``q``, ``v_cmd`` and ``ik_us``.
        """
        t = block["t"]
        n = t.shape[0]
        if n == 0:
            return
        self.ticks += n
        self.last_time = float(t[-1])
        phase = block["phase"]
        pressing = np.isin(phase, self._pressing)
        if pressing.any():
            self._add_force(t[pressing], block["force_measured"][pressing])
            raw = block["force_raw"][pressing]
            raw = raw[np.isfinite(raw)]
            if raw.size:  # the sensor's own largest reading, also where the loop held it
                self._peak = max(self._peak, float(np.max(raw)))
        if self.forces_only:
            return
        polish = phase == self._polish
        if polish.any():
            offset = block["p_tip"][polish] - block["p_tip_planned"][polish]
            axis = block["n_planned"][polish]
            # the tip's offset from the plan less its part along the tool axis, which the
            # force loop moves on purpose
            tangential = offset - np.sum(offset * axis, axis=1, keepdims=True) * axis
            error = np.linalg.norm(tangential, axis=1)
            self._polish_ticks += error.size
            self._path_sq += float(np.sum(error**2))
            self._path_max = max(self._path_max, float(np.max(error)))
        q = block["q"]
        margin = np.minimum(q - self._lower, self._upper - q)
        self._margin = min(self._margin, float(np.min(margin)))
        self._speed = max(self._speed, float(np.max(np.abs(block["v_cmd"]) / self._velocity)))
        self._ik_counts += np.bincount(
            np.searchsorted(IK_TIME_BINS, block["ik_us"]), minlength=self._ik_counts.size
        )

    def _add_force(self, t: np.ndarray, f: np.ndarray) -> None:
        if self._t0 is None:
            self._t0 = float(t[0])
        self._last_pressing = float(t[-1])
        self._peak = max(self._peak, float(np.max(f)))
        if self._rise_low is None:
            low = np.flatnonzero(f >= RISE_LOW * self.force)
            if low.size:
                self._rise_low = float(t[low[0]])
        if self._rise_high is None:
            high = np.flatnonzero(f >= RISE_HIGH * self.force)
            if high.size:
                self._rise_high = float(t[high[0]])
        error = f - self.force
        outside = np.flatnonzero(np.abs(error) > self._band)
        if outside.size:
            self._outside_ever = True
            last = int(outside[-1])
            self._outside_pending = last == f.size - 1
            if not self._outside_pending:
                self._settled_at = float(t[last + 1])
        elif self._outside_pending:
            self._outside_pending = False
            self._settled_at = float(t[0])
        window = error[t >= self._window_start]
        if window.size:
            self._window_ticks += window.size
            self._window_max = max(self._window_max, float(np.max(np.abs(window))))
            self._window_sq += float(np.sum(window**2))

    @property
    def finished_pressing(self) -> bool:
        """True once the run has reached the planned last pressing tick."""
        return self._last_pressing is not None and self._last_pressing >= self.pressing_end_time

    def summary(self, held: bool = True) -> dict[str, Any]:
        """Return the metrics; ``None`` for each one the run did not get to.

        Args:
            held: the run held the force to the end of its pressing phases (it completed).
                A run that did not (no contact, never the force, lost it) has no steady state:
                its band, RMS and settling time are ``None``, not its distance from the set
                force.
        """
        pressed = self._t0 is not None
        finished = held and self.finished_pressing and self._window_ticks >= 2
        settling: float | None = None
        if finished and self._t0 is not None and not self._outside_pending:
            settling = 0.0 if not self._outside_ever else self._settled_at - self._t0
        rise = None
        if self._rise_high is not None and self._rise_low is not None:
            rise = self._rise_high - self._rise_low
        polished = self._polish_ticks > 0
        joints = self.ticks > 0 and not self.forces_only
        return {
            "peak_N": self._peak if pressed else None,
            "overshoot_N": max(0.0, self._peak - self.force) if pressed else None,
            "steady_state_band_N": self._window_max if finished else None,
            "rms_N": math.sqrt(self._window_sq / self._window_ticks) if finished else None,
            "settling_time_s": settling,
            "rise_time_s": rise,
            "path_error_rms_mm": (
                1e3 * math.sqrt(self._path_sq / self._polish_ticks) if polished else None
            ),
            "path_error_max_mm": 1e3 * self._path_max if polished else None,
            "min_joint_margin_rad": self._margin if joints else None,
            "max_joint_speed_ratio": self._speed if joints else None,
            "ik_median_us": self._ik_percentile(50.0),
            "ik_p99_us": self._ik_percentile(99.0),
        }

    def _ik_percentile(self, percent: float) -> float | None:
        total = int(self._ik_counts.sum())
        if total == 0:
            return None
        rank = np.searchsorted(np.cumsum(self._ik_counts), math.ceil(percent / 100.0 * total))
        bin_index = int(min(max(rank, 1), IK_TIME_BINS.size - 1))
        # the geometric middle of the bin (below the first edge: the first edge)
        return float(math.sqrt(IK_TIME_BINS[bin_index - 1] * IK_TIME_BINS[bin_index]))
