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


#: Fault runs the MuJoCo plant does not pass today, with the measured cause (none: all 36
#: pass since the approach's soft landing holds until a pressing phase's force is half felt and
#: the retract outruns a stiffening contact). A row listed here is a strict xfail.
MUJOCO_FAILS: dict[tuple[str, str], str] = {}
#: The MuJoCo matrix here: the whole of it, every fault with every matrix controller.
MUJOCO_RUNS = [(f, c) for f in FAULTS for c in MATRIX_CONTROLLERS]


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
