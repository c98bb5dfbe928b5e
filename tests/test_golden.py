"""Numbers held fixed: every metric equals the one recorded before the redesign.

``tests/data/golden_*.json`` hold the ``paper --json`` output and the ``polish --json``
metrics of every shipped scenario x controller as they were at commit 0da937d, before the
work on honest failures and the controller stack began. Every force, path and limit metric
must still be equal to 1e-9 relative (timings excepted).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import arm_run, paper_reproduction
from fr5_admittance.paper.report import to_json

#: The scenario runs are cached per process (conftest.arm_run): keep their users on one worker.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("arm_runs")]
DATA = Path(__file__).resolve().parent / "data"
POLISH = json.loads((DATA / "golden_polish.json").read_text())["runs"]
PAPER = json.loads((DATA / "golden_paper.json").read_text())["paper"]
RELATIVE = 1e-9


def _same(value, expected, where: str) -> None:
    if isinstance(expected, dict):
        assert isinstance(value, dict) and set(value) >= set(expected), where
        for key in expected:
            _same(value[key], expected[key], f"{where}.{key}")
    elif isinstance(expected, list):
        assert isinstance(value, list) and len(value) == len(expected), where
        for i, (a, b) in enumerate(zip(value, expected, strict=True)):
            _same(a, b, f"{where}[{i}]")
    elif isinstance(expected, float):
        assert value == pytest.approx(expected, rel=RELATIVE, abs=1e-15), where
    else:
        assert value == expected, where


@pytest.mark.parametrize("run", sorted(POLISH))
def test_polish_metrics_are_the_recorded_ones(run):
    scenario, controller = run.split("/")
    _, loop, summary = arm_run(scenario, controller)
    expected = POLISH[run]
    assert summary["status"] == expected["status"]
    assert loop.log.count == expected["ticks"]
    for key, value in expected.items():
        if key not in ("status", "ticks"):
            _same(summary[key], value, f"{run}.{key}")


def test_paper_json_is_the_recorded_one():
    _same(to_json(paper_reproduction()), PAPER, "paper")
