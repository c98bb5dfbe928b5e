"""The README's whole-arm table is what ``fr5-admittance table`` generates now."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import arm_run
from fr5_admittance.commands.table import TABLE_CONTROLLERS, readme_block, readme_block_of
from fr5_admittance.config import scenario_names

#: The scenario runs are cached per process (conftest.arm_run): keep their users on one worker.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("arm_runs")]
ROOT = Path(__file__).resolve().parents[1]


def test_readme_whole_arm_table_is_current():
    summaries = [
        arm_run(scenario, controller)[2]
        for scenario in scenario_names(arm=True)
        for controller in TABLE_CONTROLLERS
    ]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(readme) == readme_block(summaries), (
        "README is stale: run `fr5-admittance table --update-readme README.md`"
    )
