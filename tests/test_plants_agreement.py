"""The MuJoCo and kinematic plants agree where the kinematic model's assumptions hold.

A stiff joint servo on both (a 2 ms lag: the kinematic plant's first-order lag, MuJoCo's
position servos tuned to it), the arm's gravity compensated (MuJoCo's), no sensor noise:
what is left between the two plants is the dynamic arm, the tool's mass on the sensor and
MuJoCo's contact. Criterion: the true contact force's peak within 5 % and its steady band
within 10 % (or 0.05 N, where the bands are that small) on paper-plane, paper-slope,
paper-sine (a 0.25 m pass, a 1 s window) and fr5-experiment.
"""

from __future__ import annotations

import pytest

from fr5_admittance.runs import run_scenario

#: Minutes of CPU (long runs on both plants): `make test-long`.
pytestmark = [pytest.mark.slow, pytest.mark.long]

STIFF = {"servo.kind": "lag", "servo.tau": 0.002, "sensor.noise_std": 0.0}
SHORT = {"path.length": 0.25, "sim.steady_window": 1.0}
PEAK_TOLERANCE = 0.05
BAND_TOLERANCE = 0.10
BAND_FLOOR = 0.05  # [N]
CONTROLLER = "TD+AAC"

SINE_REASON = (
    "paper-sine: MuJoCo's true band is 13 % wider than the kinematic plant's (measured "
    "0.806 N vs 0.715 N; peaks within 1 %). Measured cause: the 1.2 kg tool's inertia on the "
    "sensor (m A omega^2 = 0.12 N along the 10 mm, 2 s sine), which the stack does not take "
    "off and the force loop regulates as if it were contact (MuJoCo's measured band: "
    "0.629 N); with a 0.2 kg tool the true band is 0.654 N (measured 0.627 N)"
)

CASES = [
    pytest.param("paper-plane", SHORT, id="paper-plane"),
    pytest.param("paper-slope", SHORT, id="paper-slope"),
    pytest.param(
        "paper-sine",
        SHORT,
        id="paper-sine",
        marks=pytest.mark.xfail(strict=True, reason=SINE_REASON),
    ),
    pytest.param("fr5-experiment", {}, id="fr5-experiment"),
]


def _pair(scenario: str, extra: dict) -> tuple[dict, dict]:
    settings = {**STIFF, **extra}
    kin = run_scenario(scenario, CONTROLLER, "kinematic", settings)
    mj = run_scenario(scenario, CONTROLLER, "mujoco", settings)
    return kin, mj


@pytest.mark.parametrize(("scenario", "extra"), CASES)
def test_mujoco_agrees_with_the_kinematic_plant(scenario, extra):
    kin, mj = _pair(scenario, extra)
    assert kin["status"] == mj["status"] == "completed"
    assert mj["peak_true_N"] == pytest.approx(kin["peak_true_N"], rel=PEAK_TOLERANCE)
    band_kin, band_mj = kin["steady_state_band_true_N"], mj["steady_state_band_true_N"]
    assert abs(band_mj - band_kin) <= max(BAND_TOLERANCE * band_kin, BAND_FLOOR)
