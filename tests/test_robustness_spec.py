"""The shipped robustness-map spec (the sweep form of issue 13) names real settings."""

from __future__ import annotations

import tomllib
from importlib import resources

from fr5_admittance.control.registry import parse_kind
from fr5_admittance.runs import load_scenario


def test_the_robustness_spec_is_25_cells_of_real_settings_and_controllers():
    folder = resources.files("fr5_admittance") / "scenarios" / "sweeps"
    spec = tomllib.loads((folder / "robustness.toml").read_text(encoding="utf-8"))
    assert spec["design"] == "grid" and spec["plant"] == "kinematic"
    axes = spec["axes"]
    assert axes["env.stiffness"] == [1e3, 3e3, 1e4, 3e4, 1e5]
    assert axes["servo.delay_ticks"] == [0, 1, 2, 3, 4]
    for controller in spec["controllers"]:
        parse_kind(controller)
    corner = {key: values[-1] for key, values in axes.items()}
    config = load_scenario(spec["base"], spec["controllers"][0], corner)
    assert config["sim.dt"] == 0.008 and config["servo.delay_ticks"] == 4
