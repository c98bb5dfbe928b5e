"""The README's kinematic-vs-MuJoCo table is what ``fr5-admittance validate`` generates now,
and with the realistic servo every shipped scenario completes on MuJoCo with every controller.

The kinematic runs are the session's shared ones (``test_readme_arm`` uses them too); the
MuJoCo runs run in a temporary working directory.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from conftest import arm_run
from fr5_admittance.commands.table import TABLE_CONTROLLERS
from fr5_admittance.commands.validate import (
    VALIDATE_PLANTS,
    readme_block,
    readme_block_of,
    row_of,
)
from fr5_admittance.config import scenario_names

#: Minutes of CPU (every shipped scenario x controller on MuJoCo): `make test-long`.
pytestmark = [pytest.mark.slow, pytest.mark.long]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("validate-readme"))
    try:
        out = []
        for scenario in scenario_names(arm=True):
            for plant in VALIDATE_PLANTS:
                for controller in TABLE_CONTROLLERS:
                    config, _, summary = arm_run(
                        scenario, controller, None if plant == "kinematic" else plant
                    )
                    assert summary["plant"] == plant
                    out.append(row_of(summary, config["sim.dt"]))
    finally:
        os.chdir(here)
    return out


def test_readme_validate_table_is_current(rows):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(readme) == readme_block(rows), (
        "README is stale: run `fr5-admittance validate --update-readme README.md`"
    )


@pytest.mark.parametrize(
    ("scenario", "controller"),
    [
        pytest.param(s, c, id=f"{s}-{c}")
        for s in scenario_names(arm=True)
        for c in TABLE_CONTROLLERS
    ],
)
def test_every_shipped_scenario_completes_on_mujoco_within_every_limit(rows, scenario, controller):
    (r,) = [
        r
        for r in rows
        if (r["scenario"], r["controller"], r["plant"]) == (scenario, controller, "mujoco")
    ]
    assert r["status"] == "completed"
    assert r["min_joint_margin_rad"] > 0.0  # inside every joint position limit
    assert r["max_joint_speed_ratio"] < 1.0  # below every joint speed limit
