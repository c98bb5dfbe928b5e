import math

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.sim.sensor import ForceTorqueSensor, pressing_force

DT = 1e-3
I3 = np.eye(3)


def test_rotation_into_sensor_frame():
    sensor = ForceTorqueSensor(DT)
    R_world_sensor = pin.exp3(np.array([0.3, -0.5, 1.1]))
    f_world, m_world = np.array([1.0, 2.0, 3.0]), np.array([-0.1, 0.2, 0.05])
    reading = sensor.measure(np.concatenate((f_world, m_world)), R_world_sensor)
    np.testing.assert_allclose(reading[:3], R_world_sensor.T @ f_world)
    np.testing.assert_allclose(reading[3:], R_world_sensor.T @ m_world)


def test_pressing_reads_negative_fz_and_pressing_force_is_positive():
    # the tool z points down into the surface: R_world_sensor = rotation by pi about x
    R_world_sensor = pin.exp3(np.array([math.pi, 0.0, 0.0]))
    sensor = ForceTorqueSensor(DT)
    surface_pushes_tool_up = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    reading = sensor.measure(surface_pushes_tool_up, R_world_sensor)
    assert reading[2] == pytest.approx(-10.0)
    assert pressing_force(reading) == pytest.approx(10.0)


def test_bias_and_drift():
    bias = np.arange(6.0)
    sensor = ForceTorqueSensor(DT, bias=bias, bias_drift_rate=0.5)
    readings = np.array([sensor.measure(np.zeros(6), I3) for _ in range(1001)])
    np.testing.assert_allclose(readings[0], bias)
    np.testing.assert_allclose(readings[1000], bias + 0.5 * 1.0)
    sensor.add_bias([0, 0, 2.0, 0, 0, 0])
    assert sensor.measure(np.zeros(6), I3)[2] == pytest.approx(2.0 + 2.0 + 0.5 * 1.001)


def test_drift_set_later_starts_from_then_without_a_jump():
    sensor = ForceTorqueSensor(DT)
    for _ in range(500):
        sensor.measure(np.zeros(6), I3)
    sensor.bias_drift_rate = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    readings = [sensor.measure(np.zeros(6), I3)[2] for _ in range(1001)]
    assert readings[0] == 0.0
    assert readings[1000] == pytest.approx(1.0)
    sensor.bias_drift_rate = 0.0
    assert sensor.measure(np.zeros(6), I3)[2] == pytest.approx(1.001)


@pytest.mark.parametrize("delay", [0, 1, 7])
def test_delay_is_exactly_the_tick_count(delay):
    sensor = ForceTorqueSensor(DT, delay_ticks=delay)
    step = np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0])
    readings = [sensor.measure(step if k >= 3 else np.zeros(6), I3)[2] for k in range(20)]
    first = next(k for k, value in enumerate(readings) if value != 0.0)
    assert first == 3 + delay
    assert readings[first] == 5.0


def test_low_pass_step_response_has_the_time_constant():
    cutoff = 10.0  # [Hz]
    sensor = ForceTorqueSensor(DT, cutoff_hz=cutoff)
    tau = sensor.time_constant
    assert tau == pytest.approx(1.0 / (2 * math.pi * cutoff))
    step = np.array([1.0, 0, 0, 0, 0, 0])
    readings = np.array([sensor.measure(step, I3)[0] for _ in range(200)])
    t = DT * np.arange(1, 201)
    np.testing.assert_allclose(readings, 1.0 - np.exp(-t / tau), atol=1e-12)
    k_tau = int(round(tau / DT))
    assert readings[k_tau - 1] == pytest.approx(1 - math.exp(-1), abs=0.01)


def test_noise_has_the_standard_deviation_and_is_seeded():
    n = 20000
    sensor = ForceTorqueSensor(DT, noise_std_force=0.5, noise_std_torque=0.01, seed=3)
    readings = np.array([sensor.measure(np.zeros(6), I3) for _ in range(n)])
    std = readings.std(axis=0)
    # the sample std is within 3 standard errors (std / sqrt(2 n)) of the true value
    np.testing.assert_allclose(std[:3], 0.5, atol=3 * 0.5 / math.sqrt(2 * n))
    np.testing.assert_allclose(std[3:], 0.01, atol=3 * 0.01 / math.sqrt(2 * n))
    np.testing.assert_allclose(readings.mean(axis=0)[:3], 0.0, atol=4 * 0.5 / math.sqrt(n))
    again = ForceTorqueSensor(DT, noise_std_force=0.5, noise_std_torque=0.01, seed=3)
    np.testing.assert_array_equal(again.measure(np.zeros(6), I3), readings[0])


def test_corrupt_hook_sees_the_tick_and_replaces_the_reading():
    sensor = ForceTorqueSensor(DT)
    seen = []

    def stuck_fz(tick, wrench):
        seen.append(tick)
        wrench[2] = -99.0
        return wrench

    sensor.corrupt = stuck_fz
    for _ in range(3):
        reading = sensor.measure(np.ones(6), I3)
    assert seen == [0, 1, 2]
    assert reading[2] == -99.0 and reading[0] == 1.0


def test_reset_restores_the_initial_state():
    sensor = ForceTorqueSensor(DT, delay_ticks=2, cutoff_hz=5.0)
    for _ in range(10):
        sensor.measure(np.ones(6), I3)
    sensor.reset()
    assert sensor.tick == 0
    np.testing.assert_array_equal(sensor.measure(np.ones(6), I3), np.zeros(6))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0},
        {"dt": DT, "noise_std_force": -1.0},
        {"dt": DT, "delay_ticks": 1.5},
        {"dt": DT, "cutoff_hz": 0.0},
        {"dt": DT, "bias": np.zeros(5)},
    ],
)
def test_bad_settings_raise(kwargs):
    with pytest.raises(InvalidParameter):
        ForceTorqueSensor(**kwargs)
