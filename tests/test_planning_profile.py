import math

import numpy as np
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.planning import SmoothTrapezoid


@pytest.mark.parametrize("length", [0.2, 0.01, 1e-4])
def test_profile_reaches_the_distance_within_limits(length):
    profile = SmoothTrapezoid(length, v_max=0.02, a_max=0.5)
    t = np.linspace(0.0, profile.duration, 20001)
    s, v = profile.evaluate(t)
    assert s[0] == 0.0 and v[0] == 0.0
    assert s[-1] == pytest.approx(length, abs=1e-15)
    assert v[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.all(v <= 0.02 + 1e-15) and np.all(v >= 0.0)
    assert np.all(np.diff(s) >= 0.0)
    acceleration = np.diff(v) / np.diff(t)
    assert np.max(np.abs(acceleration)) <= 0.5 * (1 + 1e-6)
    central = (s[2:] - s[:-2]) / (t[2:] - t[:-2])
    jerk = 0.5 * math.pi / profile.t_ramp  # peak jerk of the half-cosine ramps [m/s^3]
    step = t[1] - t[0]
    np.testing.assert_allclose(central, v[1:-1], atol=jerk * step**2 / 6 * 1.01 + 1e-15)


def test_long_profile_cruises_at_v_max_and_short_one_peaks_lower():
    long = SmoothTrapezoid(0.2, 0.02, 0.5)
    assert long.v_peak == 0.02 and long.t_cruise > 0.0
    assert long.duration == pytest.approx(0.2 / 0.02 + math.pi * 0.02 / (2 * 0.5))
    short = SmoothTrapezoid(1e-4, 0.02, 0.5)
    assert short.v_peak == pytest.approx(math.sqrt(2 * 0.5 * 1e-4 / math.pi))
    assert short.t_cruise == 0.0


def test_zero_length_profile_is_empty():
    profile = SmoothTrapezoid(0.0, 0.02, 0.5)
    assert profile.duration == 0.0
    s, v = profile.evaluate(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(s, 0.0)
    np.testing.assert_array_equal(v, 0.0)


def test_acceleration_is_continuous_at_the_corners():
    profile = SmoothTrapezoid(0.1, 0.02, 0.5)
    eps = 1e-7
    for corner in (0.0, profile.t_ramp, profile.t_ramp + profile.t_cruise, profile.duration):
        t = np.array([corner - 2 * eps, corner - eps, corner + eps, corner + 2 * eps])
        _, v = profile.evaluate(t)
        assert abs(v[1] - v[0]) / eps < 1e-3 and abs(v[3] - v[2]) / eps < 1e-3


def test_bad_settings_raise():
    with pytest.raises(InvalidParameter):
        SmoothTrapezoid(-1.0, 0.02, 0.5)
    with pytest.raises(InvalidParameter):
        SmoothTrapezoid(1.0, 0.0, 0.5)
