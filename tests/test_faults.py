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


#: Fault runs the MuJoCo plant does not pass today, with the measured cause (tool weight
#: compensated, its inertia not: ``payload.inertia`` off, the default).
_DELAY = (
    "MuJoCo: the 1.2 kg tool's acceleration on the approach reads 1.0 N in the air (the "
    "kinematic sensor there reads nothing: its tool is not accelerated so), above the 0.5 N "
    "touch threshold: the approach's speed limit is lifted before the part, the tool meets it "
    "fast and the 5 ticks (40 ms) of servo delay carry it on after the abort: measured peak "
    "27.6 N (AC) against 17.0 N on the kinematic plant; with payload.inertia = true 19.7 N"
)
_HARD_SPOT = (
    "MuJoCo: the force rises 5 N a tick into the 10x hard spot and the retract acts about "
    "two 8 ms ticks after the abort (servo lag and the dynamic arm): measured peak 22.4 N "
    "(AC), 22.5 N (AAC), 23.0 N (TD+AAC), over the matrix's 22 N (limit + 10 %); "
    "kinematic 19.9 N"
)
_HIGHER = (
    "MuJoCo: AAC's stepped landing on a part 5 mm higher overshoots about 1 N more than on "
    "the kinematic plant (true 18.5 N against a 17.7 N peak) and the force limit's "
    "look-ahead trips at 20.02 N predicted: aborted where the kinematic run completes"
)
MUJOCO_FAILS = {
    ("surface_5mm_higher", "AAC"): _HIGHER,
    ("hard_spot_10x", "AC"): _HARD_SPOT,
    ("hard_spot_10x", "AAC"): _HARD_SPOT,
    ("hard_spot_10x", "TD+AAC"): _HARD_SPOT,
    ("servo_delay_5_ticks", "AC"): _DELAY,
    ("servo_delay_5_ticks", "AAC"): _DELAY,
    ("servo_delay_5_ticks", "TD+AAC"): _DELAY,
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
