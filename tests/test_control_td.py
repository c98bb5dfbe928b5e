"""Tracking differentiator: Han's fhan, its branch-free twin, the misprint, and eq. 9's TD."""

import math

import numpy as np
import pytest

from fr5_admittance.control import (
    TrackingDifferentiator,
    fhan,
    fhan_branchless,
    fhan_printed,
)
from fr5_admittance.errors import InvalidParameter

FIG5_STEP = 0.01  # [s], the paper's h for Fig. 5
FIG5_TARGET = 10.0  # [N]


def _run(td: TrackingDifferentiator, target: float, ticks: int) -> np.ndarray:
    return np.array([td.step(target) for _ in range(ticks)])


def _reach_time(trace: np.ndarray, level: float, dt: float) -> float:
    """Time [s] of the first tick whose output is at or above ``level``."""
    above = np.nonzero(trace >= level)[0]
    assert above.size, "never reached the level"
    return (above[0] + 1) * dt


@pytest.mark.parametrize("r0", [10.0, 100.0, 1000.0])
def test_fig5_reach_time_and_no_overshoot(r0):
    td = TrackingDifferentiator(r0, FIG5_STEP)
    trace = _run(td, FIG5_TARGET, 500)
    expected = 2.0 * math.sqrt(FIG5_TARGET / r0)  # minimum-time double integrator
    reach = _reach_time(trace, 0.99 * FIG5_TARGET, FIG5_STEP)
    assert abs(reach - expected) <= 0.1 * expected
    assert trace.max() < FIG5_TARGET * 1.001
    assert trace[-1] == pytest.approx(FIG5_TARGET, abs=1e-9)
    assert td.rate == pytest.approx(0.0, abs=1e-9)


def test_fig5_faster_r0_reaches_sooner():
    reach = [
        _reach_time(_run(TrackingDifferentiator(r0, FIG5_STEP), FIG5_TARGET, 500), 9.9, 0.01)
        for r0 in (10.0, 100.0, 1000.0)
    ]
    assert reach[0] > reach[1] > reach[2]


@pytest.mark.parametrize("r0", [10.0, 100.0, 1000.0])
def test_printed_eq10_keeps_oscillating(r0):
    """Regression guard: the paper's literal eq. 10 never settles on a 50 N step."""
    v1 = v2 = 0.0
    trace = []
    for _ in range(int(20.0 / FIG5_STEP)):
        accel = fhan_printed(v1 - 50.0, v2, r0, FIG5_STEP)
        v1 += FIG5_STEP * v2
        v2 += FIG5_STEP * accel
        trace.append(v1)
    late = np.array(trace[len(trace) // 2 :])  # the last 10 s
    assert late.max() - late.min() > 50.0


def test_printed_and_han_differ_where_the_misprint_bites():
    # Saturated branch with sign(a) != sign(y): fhan brakes, the printed form accelerates.
    x1, x2, r, h = -2.0, 100.0, 100.0, 0.01
    assert fhan(x1, x2, r, h) == -r
    assert fhan_printed(x1, x2, r, h) == r


def test_branchless_form_agrees_with_fhan():
    rng = np.random.default_rng(20090301)
    worst = 0.0
    for _ in range(20000):
        r = 10.0 ** rng.uniform(-1, 4)
        h = 10.0 ** rng.uniform(-4, -1)
        x1 = rng.uniform(-100, 100) * 10.0 ** rng.uniform(-6, 0)
        x2 = rng.uniform(-100, 100) * 10.0 ** rng.uniform(-6, 0)
        worst = max(worst, abs(fhan(x1, x2, r, h) - fhan_branchless(x1, x2, r, h)) / r)
    assert worst < 1e-12


def test_fhan_is_bounded_by_r_and_zero_at_origin():
    assert fhan(0.0, 0.0, 50.0, 0.01) == 0.0
    for x1 in (-1e3, -1.0, 1e-6, 1.0, 1e3):
        for x2 in (-1e3, 0.0, 1e3):
            assert abs(fhan(x1, x2, 50.0, 0.01)) <= 50.0


def test_per_sample_r0_ramps_10_newton_in_about_0_23_s():
    dt = 0.008  # FR5 ServoJ period [s]
    td = TrackingDifferentiator(0.05, dt, r0_unit="per_sample")
    assert td.r == pytest.approx(0.05 / dt**2)
    reach = _reach_time(_run(td, 10.0, 200), 9.9, dt)
    assert 0.20 <= reach <= 0.26
    # Read as N/s^2 the same number would take tens of seconds.
    slow = TrackingDifferentiator(0.05, dt)
    assert 2.0 * math.sqrt(10.0 / slow.r) > 25.0


def test_step_follows_eq9_update_order():
    td = TrackingDifferentiator(100.0, 0.01, initial=1.0)
    td.reset(1.0, 2.0)
    accel = fhan(1.0 - 5.0, 2.0, 100.0, 0.01)
    assert td.step(5.0) == pytest.approx(1.0 + 0.01 * 2.0)
    assert td.rate == pytest.approx(2.0 + 0.01 * accel)
    assert td.value == pytest.approx(1.02)


def test_h0_defaults_to_dt_and_can_be_larger():
    assert TrackingDifferentiator(10.0, 0.002).h0 == 0.002
    smooth = TrackingDifferentiator(100.0, 0.01, h0=0.05)
    trace = _run(smooth, 10.0, 1000)
    assert trace[-1] == pytest.approx(10.0, abs=1e-6)


def test_reset_and_initial():
    td = TrackingDifferentiator(100.0, 0.01, initial=3.0)
    assert (td.value, td.rate) == (3.0, 0.0)
    _run(td, 10.0, 5)
    td.reset()
    assert (td.value, td.rate) == (0.0, 0.0)
    assert td.step(0.0) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"r0": 0.0, "dt": 0.01}, "r0"),
        ({"r0": -1.0, "dt": 0.01}, "r0"),
        ({"r0": 1.0, "dt": 0.0}, "dt"),
        ({"r0": 1.0, "dt": 0.01, "h0": 0.0}, "h0"),
        ({"r0": 1.0, "dt": 0.01, "r0_unit": "N/s"}, "r0_unit"),
        ({"r0": 1.0, "dt": 0.01, "initial": math.nan}, "initial"),
    ],
)
def test_rejects_bad_settings(kwargs, name):
    with pytest.raises(InvalidParameter) as info:
        TrackingDifferentiator(**kwargs)
    assert info.value.name == name
    assert name in str(info.value)
