"""Metrics accumulated block by block equal the whole-array ones, and are null when unreached."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_admittance.analysis import force_metrics
from fr5_admittance.analysis.run_metrics import RunMetrics

DT = 0.001
PRESS, POLISH, OTHER = 1, 3, 0
LIMITS = (np.full(2, -1.0), np.full(2, 1.0), np.full(2, 2.0))


def _run(seed: int, ticks: int = 3000):
    rng = np.random.default_rng(seed)
    t = DT * np.arange(ticks)
    force = 10.0 * (1.0 - np.exp(-t / 0.2)) + rng.normal(0.0, 0.05, ticks)
    phase = np.full(ticks, POLISH)
    phase[:200] = PRESS
    phase[-100:] = OTHER  # after the last pressing tick
    block = {
        "t": t,
        "phase": phase,
        "force_measured": force,
        "force_raw": force,
        "p_tip": rng.normal(size=(ticks, 3)),
        "p_tip_planned": rng.normal(size=(ticks, 3)),
        "n_planned": np.tile([0.0, 0.0, 1.0], (ticks, 1)),
        "q": rng.uniform(-0.9, 0.9, (ticks, 2)),
        "v_cmd": rng.uniform(-1.0, 1.0, (ticks, 2)),
        "ik_us": rng.uniform(20.0, 80.0, ticks),
    }
    return block


def _metrics(block, window: float, sizes) -> RunMetrics:
    pressing = np.isin(block["phase"], (PRESS, POLISH))
    end = float(block["t"][np.flatnonzero(pressing)[-1]])
    metrics = RunMetrics(10.0, (PRESS, POLISH), POLISH, end, window, *LIMITS)
    start = 0
    for size in sizes:
        metrics.add({k: v[start : start + size] for k, v in block.items()})
        start += size
    return metrics


@pytest.mark.parametrize("seed", range(5))
def test_block_metrics_equal_the_whole_array_metrics(seed):
    block = _run(seed)
    rng = np.random.default_rng(seed + 100)
    sizes = rng.integers(1, 400, 40)
    summary = _metrics(block, 1.0, sizes).summary()
    pressing = np.isin(block["phase"], (PRESS, POLISH))
    whole = force_metrics(block["t"][pressing], block["force_measured"][pressing], 10.0, 1.0)
    for key, value in [
        ("peak_N", whole.peak),
        ("overshoot_N", whole.overshoot),
        ("steady_state_band_N", whole.steady_state_band),
        ("rms_N", whole.rms),
        ("settling_time_s", whole.settling_time),
        ("rise_time_s", whole.rise_time),
    ]:
        assert summary[key] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    polish = block["phase"] == POLISH
    offset = block["p_tip"][polish] - block["p_tip_planned"][polish]
    tangential = np.linalg.norm(offset[:, :2], axis=1)
    assert summary["path_error_rms_mm"] == pytest.approx(1e3 * np.sqrt(np.mean(tangential**2)))
    assert summary["path_error_max_mm"] == pytest.approx(1e3 * tangential.max())
    assert summary["min_joint_margin_rad"] == pytest.approx(np.min(1.0 - np.abs(block["q"])))
    assert summary["max_joint_speed_ratio"] == pytest.approx(np.max(np.abs(block["v_cmd"])) / 2)
    assert summary["ik_median_us"] == pytest.approx(np.median(block["ik_us"]), rel=0.01)
    assert summary["ik_p99_us"] == pytest.approx(np.percentile(block["ik_us"], 99), rel=0.01)


def test_a_run_stopped_early_has_no_steady_band_and_no_settling_time():
    block = _run(0)
    stopped = {k: v[:1500] for k, v in block.items()}  # half the pressing ticks
    pressing = np.isin(block["phase"], (PRESS, POLISH))
    end = float(block["t"][np.flatnonzero(pressing)[-1]])
    metrics = RunMetrics(10.0, (PRESS, POLISH), POLISH, end, 1.0, *LIMITS)
    metrics.add(stopped)
    summary = metrics.summary()
    assert summary["steady_state_band_N"] is None and summary["rms_N"] is None
    assert summary["settling_time_s"] is None
    assert summary["peak_N"] == pytest.approx(stopped["force_measured"].max())


def test_the_peak_is_the_sensors_own_reading_where_the_loop_held_it():
    block = _run(0)
    block["force_raw"] = block["force_measured"].copy()
    block["force_raw"][100] = 300.0  # over range: the loop held the last good value
    block["force_raw"][101] = np.nan  # a dropout counts for nothing
    summary = _metrics(block, 1.0, [len(block["t"])]).summary()
    assert summary["peak_N"] == 300.0 and summary["overshoot_N"] == 290.0


def test_a_run_that_never_pressed_has_null_force_metrics():
    block = _run(0)
    block["phase"][:] = OTHER
    metrics = RunMetrics(10.0, (PRESS, POLISH), POLISH, 1.0, 0.5, *LIMITS)
    metrics.add(block)
    summary = metrics.summary()
    for key in ("peak_N", "overshoot_N", "steady_state_band_N", "rms_N", "settling_time_s"):
        assert summary[key] is None
    assert summary["path_error_rms_mm"] is None
    assert summary["min_joint_margin_rad"] is not None


def test_a_force_that_never_settles_has_a_null_settling_time():
    block = _run(0)
    block["force_measured"] = 10.0 + 2.0 * np.sin(block["t"] * 40.0)  # +-20 % to the end
    block["force_raw"] = block["force_measured"]
    summary = _metrics(block, 1.0, [len(block["t"])]).summary()
    assert summary["settling_time_s"] is None
    assert summary["steady_state_band_N"] == pytest.approx(2.0, rel=1e-3)
