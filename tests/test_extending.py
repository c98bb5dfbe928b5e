"""Extending is one registration: a controller, a surface or a plant, selectable everywhere."""

from __future__ import annotations

import json

import pytest

from fr5_admittance import Setting, register_controller, register_surface, run_scenario
from fr5_admittance.cli import build_parser, main
from fr5_admittance.control import AdmittanceController
from fr5_admittance.control.registry import CONTROLLERS, controller_kinds
from fr5_admittance.world import InclinedPlane
from fr5_admittance.world.registry import SURFACES

SHORT = {"path.kind": "line", "path.length": 0.01, "path.dwell": 0.3, "sim.steady_window": 0.3}
SETS = [arg for key, value in SHORT.items() for arg in ("--set", f"{key}={json.dumps(value)}")]


class Stiffer(AdmittanceController):
    """An admittance with its own damping setting: a controller registered by a test."""

    name = "STIFF"


@pytest.fixture
def stiff():
    register_controller(
        "STIFF",
        lambda s, dt: Stiffer(s["controller.m"], s["stiff.b"], dt),
        settings=[Setting("stiff.b", 80.0, unit="N s/m", doc="damping of the test controller")],
        doc="a test's admittance",
    )
    yield
    CONTROLLERS.unregister("STIFF")


def test_a_registered_controller_is_a_kind_and_its_settings_are_settings(stiff):
    assert {"STIFF", "TD+STIFF"} <= set(controller_kinds())
    summary = run_scenario("fr5-experiment", "STIFF", overrides={**SHORT, "stiff.b": 60.0})
    assert summary["status"] == "completed" and summary["controller"] == "STIFF"
    shaped = run_scenario("fr5-experiment", "TD+STIFF", overrides=SHORT)
    assert shaped["status"] == "completed" and shaped["peak_N"] < summary["peak_N"] + 5.0


def test_a_registered_controller_runs_through_the_command_line(stiff, tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--controller", "STIFF", "--json"]
    assert main([*argv, "--out", str(tmp_path), *SETS, "--set", "stiff.b=70"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["controller"] == "STIFF"
    assert (tmp_path / "fr5-experiment-fr5-kinematic-STIFF" / "log.npz").is_file()
    polish = build_parser()._subparsers._group_actions[0].choices["polish"]
    assert "STIFF" in polish.format_help()


def test_a_registered_controller_is_in_the_fault_matrix(stiff, capsys):
    assert main(["faults", "--controller", "STIFF", "--fault", "none", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["faults"]
    assert [(r["controller"], r["status"]) for r in rows] == [("STIFF", "completed")]


def test_a_registered_controller_without_a_stability_check_runs_unchecked(stiff):
    # no stability entry: settings the admittance check would refuse are not refused
    summary = run_scenario("fr5-experiment", "STIFF", overrides={**SHORT, "controller.m": 50.0})
    assert summary["status"] in ("completed", "aborted_force_limit", "contact_lost")


def test_an_unknown_kind_lists_the_registered_ones(capsys, tmp_path):
    argv = ["polish", "--scenario", "fr5-experiment", "--controller", "STIF"]
    argv += ["--out", str(tmp_path)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "controller.kind = 'STIF'" in err and "AAC" in err


@pytest.fixture
def ramp():
    register_surface(
        "ramp",
        lambda s, T: InclinedPlane(s["ramp.slope"], (1.0, 0.0), T),
        settings=[Setting("ramp.slope", 0.05, doc="rise of the test's ramp per metre")],
    )
    yield
    SURFACES.unregister("ramp")


def test_a_registered_surface_is_planned_on(ramp):
    flat = run_scenario("fr5-experiment", overrides={**SHORT, "path.length": 0.04})
    summary = run_scenario(
        "fr5-experiment", overrides={**SHORT, "path.length": 0.04, "surface.kind": "ramp"}
    )
    assert summary["status"] == "completed"
    # planned on the ramp and the real part is the ramp: the force loop sees a flat part
    assert summary["peak_N"] == pytest.approx(flat["peak_N"], rel=0.05)
