"""Iterative learning across raster passes: the wrapper, and on the wavy strip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import arm_run
from fr5_admittance.analysis.passes import pass_rms
from fr5_admittance.control import AdmittanceController
from fr5_admittance.control.ilc import IterativeLearningController, zero_phase_lowpass
from fr5_admittance.errors import InvalidParameter
from fr5_admittance.estimation import ContactEstimate


def test_the_strip_filter_has_no_phase():
    impulse = np.zeros(201)
    impulse[100] = 1.0
    out = zero_phase_lowpass(impulse, 0.3)
    np.testing.assert_allclose(out, out[::-1], atol=1e-15)  # symmetric: no shift
    assert np.argmax(out) == 100 and out.sum() == pytest.approx(1.0, abs=1e-6)


def _estimate(arc: float, index: int, direction: int) -> ContactEstimate:
    return ContactEstimate(
        0.0, 0.0, 10.0, True, 6000.0, 6000.0, 0.0, 0.0, 0.0, (0, 0, 1), 0.0, arc, index, direction
    )


def _passes(gain: float, count: int = 8) -> list[float]:
    """1-D: an admittance on a spring whose surface has the same bumps on every pass."""
    dt, k = 1e-3, 6000.0
    ilc = IterativeLearningController(AdmittanceController(1.0, 125.0, dt), gain=min(gain, 1.9))
    ilc.gain = gain  # a gain the constructor refuses (beyond 2), set to see what it does
    ilc.reset()
    x, rms = 0.0, []
    for j in range(count):
        errors = []
        for i in range(2000):  # 2 s, 0.1 m at 50 mm/s, all passes the same way
            arc = 0.05e-3 * i
            surface = 0.002 * math.sin(2 * math.pi * arc / 0.04)
            f = max(0.0, k * (surface - x))
            ilc.observe(_estimate(arc, j, 1))
            x = ilc.step(10.0, f)
            errors.append(f - 10.0)
        rms.append(float(np.sqrt(np.mean(np.square(errors[200:])))))
    return rms


def test_learning_shrinks_a_repeating_error_pass_after_pass():
    rms = _passes(0.8)
    assert rms[-1] < 0.2 * rms[0]
    assert all(b <= 1.1 * a for a, b in zip(rms, rms[1:], strict=False))


def test_a_learning_gain_beyond_two_diverges_and_is_refused():
    rms = _passes(2.5, count=6)
    assert rms[-1] > rms[1]
    with pytest.raises(InvalidParameter, match="gain"):
        IterativeLearningController(AdmittanceController(1.0, 125.0, 1e-3), gain=2.5)


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("arm_runs")  # shares conftest.arm_run's cached runs
def test_ilc_on_the_wavy_strip():
    """Six passes: pass 6 within 40 % of pass 1's RMS, no pass worse than 1.1x the last."""
    config, loop, summary = arm_run("wavy-strip", "TD+AAC+ILC")
    assert summary["status"] == "completed"
    rms = pass_rms(loop.log.view(), config["setpoint.force"])
    assert len(rms) >= 6
    assert rms[5] <= 0.4 * rms[0]
    assert all(b <= 1.1 * a for a, b in zip(rms, rms[1:], strict=False))
    # the same controller without learning keeps its error: the learning did it
    _, plain, _ = arm_run("wavy-strip", "TD+AAC")
    assert pass_rms(plain.log.view(), config["setpoint.force"])[5] > 0.9 * rms[0]
