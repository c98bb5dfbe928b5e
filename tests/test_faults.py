"""The fault-injection matrix: no joint limit violated, force within 10 % of the limit, and
every run ends in its expected status."""

from __future__ import annotations

import json

import pytest

from fr5_admittance.cli import main
from fr5_admittance.sim.faults import FAULTS, FORCE_MARGIN, MATRIX_CONTROLLERS, run_fault

_CACHE: dict = {}


def result(fault, controller):
    key = (fault.name, controller)
    if key not in _CACHE:
        _CACHE[key] = run_fault(fault, controller)
    return _CACHE[key]


@pytest.mark.parametrize("controller", MATRIX_CONTROLLERS)
@pytest.mark.parametrize("fault", FAULTS, ids=[f.name for f in FAULTS])
def test_fault_run_is_safe_and_ends_as_expected(fault, controller):
    r = result(fault, controller)
    assert r.limit_violations == 0
    if not fault.spike:
        assert r.peak_force_N <= (1.0 + FORCE_MARGIN) * r.force_limit_N
    assert r.status == r.expected_status
    assert r.passed


def test_faults_json_has_the_documented_keys(capsys):
    code = main(["faults", "--json", "--controller", "AC", "--fault", "none"])
    rows = json.loads(capsys.readouterr().out)["faults"]
    assert code == 0
    assert set(rows[0]) == {
        "fault",
        "controller",
        "peak_force_N",
        "force_limit_N",
        "limit_violations",
        "status",
        "expected_status",
        "recovery_time_s",
        "passed",
    }


#: Fault runs the MuJoCo plant does not pass today, with the measured cause.
_INERTIA = (
    "MuJoCo: the 1.2 kg tool's deceleration at the end of the approach reads 2.6 N on the "
    "sensor (the kinematic plant's sensor has no tool inertia), above the 0.5 N touch "
    "threshold: the soft landing is released 5 mm above the part, the tool meets it at "
    "speed (AC: true peak 19.3 N vs 13.4 N kinematic) and the force limit's look-ahead aborts"
)
_HARD_SPOT = (
    "MuJoCo: the force limit trips one 8 ms tick later than on the kinematic plant (AC: "
    "2.072 s vs 2.064 s) and the measured peak reaches 22.2 N (AC) / 22.3 N (AAC), over the "
    "matrix's 22 N (limit + 10 %); kinematic 19.9 N"
)
MUJOCO_FAILS = {
    ("surface_5mm_lower", "TD+AAC"): _INERTIA,
    ("hard_spot_10x", "AC"): _HARD_SPOT,
    ("hard_spot_10x", "AAC"): _HARD_SPOT,
}
#: The MuJoCo matrix here: every fault with TD+AAC, and the known failures' other controllers.
MUJOCO_RUNS = [(f, "TD+AAC") for f in FAULTS] + [
    (f, c) for f in FAULTS for c in ("AC", "AAC") if (f.name, c) in MUJOCO_FAILS
]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("fault", "controller"),
    [
        pytest.param(
            f,
            c,
            id=f"{f.name}-{c}",
            marks=pytest.mark.xfail(strict=True, reason=MUJOCO_FAILS[(f.name, c)])
            if (f.name, c) in MUJOCO_FAILS
            else (),
        )
        for f, c in MUJOCO_RUNS
    ],
)
def test_fault_matrix_on_mujoco(fault, controller, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run_fault(fault, controller, plant="mujoco")
    assert r.limit_violations == 0
    if not fault.spike:
        assert r.peak_force_N <= (1.0 + FORCE_MARGIN) * r.force_limit_N
    assert r.status == r.expected_status
    assert r.passed
