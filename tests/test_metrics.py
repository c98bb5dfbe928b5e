import math

import numpy as np
import pytest

from fr5_admittance.analysis import (
    REACH_FRACTION,
    SETTLING_BAND,
    ForceMetrics,
    force_metrics,
    step_metrics,
)
from fr5_admittance.errors import InvalidParameter

DT = 1e-4
TARGET = 50.0


def first_order(tau=0.1, duration=2.0):
    t = np.arange(0.0, duration, DT)
    return t, TARGET * (1.0 - np.exp(-t / tau))


def test_first_order_rise_and_settling_match_the_closed_forms():
    tau = 0.1
    t, f = first_order(tau)
    m = force_metrics(t, f, TARGET, steady_window=0.5)
    assert m.rise_time == pytest.approx(tau * math.log(9.0), abs=2 * DT)
    assert m.settling_time == pytest.approx(tau * math.log(1.0 / SETTLING_BAND), abs=2 * DT)
    assert m.overshoot == 0.0
    assert m.peak == pytest.approx(f[-1])


def test_band_and_rms_are_taken_over_the_final_window_only():
    t = np.arange(0.0, 10.0, DT)
    amplitude = 2.0
    # a big transient early on, then an oscillation of known amplitude (whole periods in window)
    f = TARGET + amplitude * np.sin(2 * np.pi * t)
    f[t < 1.0] += 30.0
    m = force_metrics(t, f, TARGET, steady_window=5.0)
    assert m.steady_state_band == pytest.approx(amplitude, rel=1e-6)
    assert m.rms == pytest.approx(amplitude / math.sqrt(2.0), rel=1e-3)
    assert m.peak == pytest.approx(TARGET + 30.0 + amplitude, rel=1e-6)
    assert m.overshoot == pytest.approx(30.0 + amplitude, rel=1e-6)
    assert m.steady_window == 5.0


def test_settling_is_none_when_the_signal_ends_outside_the_band():
    t = np.arange(0.0, 5.0, DT)
    f = TARGET + 1.25 * np.ones_like(t)  # 2.5 % off: outside the 2 % band for good
    m = force_metrics(t, f, TARGET, steady_window=1.0)
    assert m.settling_time is None
    assert m.steady_state_band == pytest.approx(1.25)


def test_settling_is_zero_when_always_inside_and_counts_from_the_first_sample():
    t = np.arange(3.0, 5.0, DT)  # a signal that does not start at t = 0
    inside = force_metrics(t, np.full_like(t, TARGET + 0.5), TARGET, steady_window=1.0)
    assert inside.settling_time == 0.0
    f = np.full_like(t, TARGET)
    f[t < 3.5] = 0.0
    late = force_metrics(t, f, TARGET, steady_window=1.0)
    assert late.settling_time == pytest.approx(0.5, abs=2 * DT)


def test_rise_time_is_none_if_the_force_never_reaches_ninety_percent():
    t = np.arange(0.0, 1.0, DT)
    m = force_metrics(t, np.full_like(t, 0.5 * TARGET), TARGET, steady_window=0.5)
    assert m.rise_time is None


def test_an_array_target_measures_the_error_sample_by_sample():
    t = np.arange(0.0, 2.0, DT)
    target = np.linspace(10.0, TARGET, t.size)
    m = force_metrics(t, target + 0.1, target, steady_window=1.0)
    assert m.steady_state_band == pytest.approx(0.1)
    assert m.rms == pytest.approx(0.1)
    assert m.overshoot == pytest.approx(0.1)


def test_as_dict_holds_every_field():
    t, f = first_order()
    d = force_metrics(t, f, TARGET, 0.5).as_dict()
    assert set(d) == set(ForceMetrics.__dataclass_fields__)
    assert d["steady_window"] == 0.5


@pytest.mark.parametrize(
    ("t", "f", "target", "window", "name"),
    [
        ([], [], TARGET, 1.0, "t"),
        ([0.0], [1.0], TARGET, 1.0, "t"),
        ([0.0, 1.0, 2.0], [1.0, 2.0], TARGET, 1.0, "force"),
        ([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], TARGET, 0.5, "t"),
        ([0.0, 1.0, 2.0], [1.0, np.nan, 3.0], TARGET, 1.0, "force"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], 0.0, 1.0, "target"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], [1.0, 2.0], 1.0, "target"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], TARGET, 3.0, "steady_window"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], TARGET, 0.0, "steady_window"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], TARGET, 0.5, "steady_window"),  # 1 sample only
    ],
)
def test_bad_signals_raise_naming_the_argument(t, f, target, window, name):
    with pytest.raises(InvalidParameter) as info:
        force_metrics(t, f, target, window)
    assert info.value.name == name


def test_step_metrics_of_a_ramp():
    t = np.arange(0.0, 2.0, 1e-3)
    ramp = np.minimum(t, 1.0) * 10.0
    m = step_metrics(t, ramp, 10.0)
    assert m.reach_time == pytest.approx(REACH_FRACTION, abs=2e-3)
    assert m.overshoot == 0.0
    over = step_metrics(t, ramp * 1.05, 10.0)
    assert over.overshoot == pytest.approx(0.05)
    assert step_metrics(t, ramp * 0.5, 10.0).reach_time is None
    assert set(m.as_dict()) == {"reach_time", "overshoot"}


def test_step_metrics_rejects_a_non_positive_target():
    with pytest.raises(InvalidParameter):
        step_metrics([0.0, 1.0], [0.0, 1.0], 0.0)
