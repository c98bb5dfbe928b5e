"""True-force metrics: from the plant's truth, equal to the measured ones for a perfect sensor,
null for a plant without truth."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_admittance.plants import NO_TRUTH
from fr5_admittance.runner import Runner
from fr5_admittance.runs import SUMMARY_KEYS, load_scenario, summary_of
from fr5_admittance.sim.scenario import build

TRUE_KEYS = (
    "peak_true_N",
    "overshoot_true_N",
    "steady_state_band_true_N",
    "rms_true_N",
    "rise_time_true_s",
)
#: A short fr5-experiment run: one 10 mm pass after a 0.3 s dwell.
SHORT = {"path.kind": "line", "path.length": 0.01, "path.dwell": 0.3, "sim.steady_window": 0.3}
#: ... with a sensor that reads the contact force exactly.
PERFECT = {
    **SHORT,
    "sensor.noise_std": 0.0,
    "sensor.cutoff_hz": 0.0,
    "sensor.delay_ticks": 0,
    "sensor.bias": 0.0,
}


def test_every_run_reports_the_true_force_keys():
    assert set(TRUE_KEYS) <= set(SUMMARY_KEYS)


def test_with_a_perfect_sensor_the_true_metrics_are_the_measured_ones():
    config = load_scenario("fr5-experiment", "TD+AAC", PERFECT)
    loop = build(config)
    loop.run()
    s = summary_of(loop, "fr5-experiment", config, 1.0)
    assert s["steady_state_band_true_N"] is not None and s["rise_time_true_s"] is not None
    assert s["peak_true_N"] == pytest.approx(s["peak_N"], rel=1e-9)
    assert s["steady_state_band_true_N"] == pytest.approx(s["steady_state_band_N"], rel=1e-6)
    assert s["rms_true_N"] == pytest.approx(s["rms_N"], rel=1e-6)
    assert s["rise_time_true_s"] == pytest.approx(s["rise_time_s"])


def test_with_sensor_noise_the_true_force_is_not_the_reading():
    config = load_scenario("fr5-experiment", "TD+AAC", SHORT)
    loop = build(config)
    loop.run()
    s = summary_of(loop, "fr5-experiment", config, 1.0)
    log = loop.log.view()
    assert not np.allclose(log["force_tool"], log["force_measured"])
    assert s["peak_true_N"] < s["peak_N"]  # the reading's noise adds to its peak


class _Blind:
    """The kinematic plant with its truth hidden (a real robot has none)."""

    def __init__(self, plant) -> None:
        self.plant, self.dt, self.truth = plant, plant.dt, NO_TRUTH

    def reset(self, q0):
        return self.plant.reset(q0)

    def step(self, q_cmd):
        return self.plant.step(q_cmd)

    def close(self) -> None:
        pass


def test_a_plant_without_truth_gives_null_true_metrics():
    config = load_scenario("fr5-experiment", "TD+AAC", SHORT)
    loop = build(config)
    runner = Runner(loop.stack, _Blind(loop.plant), config["sim.steady_window"])
    runner.run()
    s = summary_of(runner, "fr5-experiment", config, 1.0)
    assert s["status"] == "completed" and s["peak_N"] is not None
    assert all(s[key] is None for key in TRUE_KEYS)
