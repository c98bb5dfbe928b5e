"""The MuJoCo and kinematic plants agree where the kinematic model's assumptions hold.

A stiff joint servo on both (a 2 ms lag: the kinematic plant's first-order lag, MuJoCo's
position servos tuned to it), the arm's gravity compensated (MuJoCo's), no sensor noise:
both sensors read the 1.2 kg tool (its weight, which the stack takes off, and its inertia),
so what is left between the two plants is the dynamic arm and MuJoCo's contact. Criterion:
the true contact force's peak within 5 % and its steady band within 10 % (or 0.05 N, where
the bands are that small) on paper-plane, paper-slope, paper-sine (a 0.25 m pass, a 1 s
window; also with the tool's inertia compensated) and fr5-experiment.
"""

from __future__ import annotations

import pytest

from fr5_admittance.runs import run_scenario

#: Minutes of CPU (long runs on both plants): `make test-long`.
pytestmark = [pytest.mark.slow, pytest.mark.long]

#: Both sensors read the tool (the kinematic one its weight and inertia, as MuJoCo's does) and
#: the stack takes its weight off (the tool's inertia too, in the cases that say so).
STIFF = {
    "servo.kind": "lag",
    "servo.tau": 0.002,
    "sensor.noise_std": 0.0,
    "sensor.tool_weight": True,
}
INERTIA = {"payload.inertia": True}
SHORT = {"path.length": 0.25, "sim.steady_window": 1.0}
PEAK_TOLERANCE = 0.05
BAND_TOLERANCE = 0.10
BAND_FLOOR = 0.05  # [N]
CONTROLLER = "TD+AAC"

CASES = [
    pytest.param("paper-plane", SHORT, id="paper-plane"),
    pytest.param("paper-slope", SHORT, id="paper-slope"),
    pytest.param("paper-sine", SHORT, id="paper-sine"),
    pytest.param("paper-sine", {**SHORT, **INERTIA}, id="paper-sine-inertia-compensated"),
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
