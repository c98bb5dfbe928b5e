import math

import numpy as np
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.sim.servo import DEFAULT_CONTROL_PERIOD, FR5_SERVOJ_PERIOD, JointServo

Q0 = np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0])


def test_periods():
    assert DEFAULT_CONTROL_PERIOD == 1e-3
    assert FR5_SERVOJ_PERIOD == 8e-3


def test_ideal_passes_the_command_through():
    servo = JointServo(FR5_SERVOJ_PERIOD, Q0)
    q_cmd = Q0 + 0.1
    np.testing.assert_array_equal(servo.step(q_cmd), q_cmd)
    q_cmd[0] = 5.0  # the servo keeps its own copy
    assert servo.q[0] == pytest.approx(0.1)


@pytest.mark.parametrize("delay", [1, 4])
def test_delay_is_exact(delay):
    servo = JointServo(1e-3, Q0, delay_ticks=delay)
    outputs = [servo.step(Q0 + 0.01 * (k + 1)) for k in range(10)]
    for k in range(delay):
        np.testing.assert_array_equal(outputs[k], Q0)
    for k in range(delay, 10):
        np.testing.assert_allclose(outputs[k], Q0 + 0.01 * (k - delay + 1))


def test_lag_follows_a_step_with_the_time_constant():
    dt, tau = 1e-3, 0.05
    servo = JointServo(dt, np.zeros(2), kind="lag", tau=tau)
    target = np.array([1.0, -2.0])
    q = np.array([servo.step(target) for _ in range(300)])
    t = dt * np.arange(1, 301)
    np.testing.assert_allclose(q, np.outer(1 - np.exp(-t / tau), target), atol=1e-12)
    assert q[49, 0] == pytest.approx(1 - math.exp(-1))


def test_lag_with_delay_starts_late():
    servo = JointServo(1e-3, np.zeros(1), kind="lag", tau=0.01, delay_ticks=3)
    q = [servo.step(np.ones(1))[0] for _ in range(5)]
    assert q[:3] == [0.0, 0.0, 0.0]
    assert q[3] == pytest.approx(1 - math.exp(-0.1))


def test_reset():
    servo = JointServo(1e-3, Q0, kind="lag", tau=0.02, delay_ticks=2)
    for _ in range(5):
        servo.step(Q0 + 1.0)
    servo.reset(Q0)
    np.testing.assert_array_equal(servo.step(Q0 + 1.0), Q0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0, "q0": Q0},
        {"dt": 1e-3, "q0": Q0, "kind": "fast"},
        {"dt": 1e-3, "q0": Q0, "kind": "lag"},
        {"dt": 1e-3, "q0": Q0, "kind": "lag", "tau": -0.1},
        {"dt": 1e-3, "q0": Q0, "delay_ticks": -1},
        {"dt": 1e-3, "q0": np.zeros((2, 2))},
    ],
)
def test_bad_settings_raise(kwargs):
    with pytest.raises(InvalidParameter):
        JointServo(**kwargs)
