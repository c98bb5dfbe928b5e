"""Closed-loop whole-arm polishing: the joint-space pipeline against the 1-D paper model.

Every shipped scenario runs once per test session (``conftest.arm_run``), so the assertions
below share the runs with the README and golden-number tests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import arm_run
from fr5_admittance.paper import Paper1DResult, paper_surface, simulate
from fr5_admittance.sim.setup import FORCE_METRIC_PHASES, controller_from
from fr5_admittance.world import PaperStiffness

#: The scenario runs are cached per process (conftest.arm_run): keep their users on one worker.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("arm_runs")]


def run(scenario: str, controller: str):
    """Run a shipped scenario with a controller once a session; return (config, loop, summary)."""
    return arm_run(scenario, controller)


def one_d(config, ticks: int) -> Paper1DResult:
    """The 1-D paper model at the scenario's settings, for ``ticks`` control ticks."""
    deviation = config["surface.deviation"]
    surface = paper_surface(
        "plane" if deviation == "none" else deviation,
        config["surface.slope_rate"],
        config["surface.sine_amplitude"],
        config["surface.sine_period"],
    )
    stiffness = PaperStiffness(
        config["env.stiffness"], config["env.stiffness_amplitude"], config["env.stiffness_period"]
    )
    return simulate(
        controller_from(config),
        f_desired=config["setpoint.force"],
        duration=ticks * config["sim.dt"],
        surface=surface,
        stiffness=stiffness,
    )


def pressing_span(loop) -> np.ndarray:
    """Ticks whose force counts in the metrics (first touch to the end of the last pass)."""
    return np.isin(loop.log.view()["phase"], [int(p) for p in FORCE_METRIC_PHASES])


def band(t: np.ndarray, force: np.ndarray, target: float, window: float) -> float:
    last = t >= t[-1] - window
    return float(np.max(np.abs(force[last] - target)))


def test_pipeline_equivalence_on_the_plane():
    """paper-plane through FK, contact, sensor, IK and servo == the 1-D loop, tick by tick."""
    config, loop, _ = run("paper-plane", "TD+AAC")
    log = loop.log.view()
    span = pressing_span(loop)
    ticks = int(np.count_nonzero(span))
    assert span[:ticks].all(), "the pressing phases start at tick 0 in paper-plane"
    reference = one_d(config, ticks)
    arm = log["force_measured"][:ticks]
    difference = np.abs(arm - reference.force)
    assert difference.max() <= 0.5
    steady = log["t"][:ticks] >= log["t"][ticks - 1] - config["sim.steady_window"]
    assert difference[steady].max() <= 0.05


@pytest.mark.parametrize("scenario", ["paper-slope", "paper-sine"])
def test_td_aac_band_on_the_arm_is_within_25_percent_of_the_1d_result(scenario):
    config, loop, summary = run(scenario, "TD+AAC")
    ticks = int(np.count_nonzero(pressing_span(loop)))
    reference = one_d(config, ticks)
    expected = band(reference.t, reference.force, config["setpoint.force"], 5.0)
    assert summary["steady_state_band_N"] == pytest.approx(expected, rel=0.25)


def test_ac_bands_on_the_arm_match_b_times_the_surface_rate():
    config, _, slope = run("paper-slope", "AC")
    b = config["controller.b"]
    assert slope["steady_state_band_N"] == pytest.approx(b * config["surface.slope_rate"], rel=0.15)
    config, _, sine = run("paper-sine", "AC")
    omega = 2.0 * math.pi / config["surface.sine_period"]
    expected = b * config["surface.sine_amplitude"] * omega
    assert sine["steady_state_band_N"] == pytest.approx(expected, rel=0.15)


ALL_RUNS = [
    ("paper-plane", "TD+AAC"),
    ("paper-slope", "AC"),
    ("paper-slope", "TD+AAC"),
    ("paper-sine", "AC"),
    ("paper-sine", "TD+AAC"),
    ("fr5-experiment", "AAC"),
    ("fr5-experiment", "TD+AAC"),
    ("freeform", "TD+AAC"),
]


@pytest.mark.parametrize(("scenario", "controller"), ALL_RUNS)
def test_no_joint_position_or_velocity_limit_is_ever_exceeded(scenario, controller):
    _, loop, summary = run(scenario, controller)
    log = loop.log.view()
    limits = loop.robot.limits
    for q in (log["q"], log["q_cmd"]):
        assert np.all(q >= limits.lower) and np.all(q <= limits.upper)
    assert np.all(np.abs(log["v_cmd"]) <= limits.velocity)
    assert summary["min_joint_margin_rad"] > 0.0
    assert summary["max_joint_speed_ratio"] <= 1.0


@pytest.mark.parametrize(
    ("scenario", "controller", "limit_mm"),
    [
        ("paper-plane", "TD+AAC", 0.5),
        ("paper-slope", "TD+AAC", 0.5),
        ("paper-sine", "TD+AAC", 0.5),
        ("freeform", "TD+AAC", 0.5),
        ("fr5-experiment", "TD+AAC", 1.0),  # servo lag
    ],
)
def test_tangential_path_error_while_polishing(scenario, controller, limit_mm):
    _, _, summary = run(scenario, controller)
    assert summary["path_error_rms_mm"] < limit_mm


def test_fr5_experiment_peak_forces_follow_the_paper():
    """Paper V.B: initial overshoot 15.8 N with AAC, 12 N with TD+AAC (each within 15 %)."""
    _, _, aac = run("fr5-experiment", "AAC")
    _, _, td_aac = run("fr5-experiment", "TD+AAC")
    assert aac["peak_N"] > td_aac["peak_N"]
    assert aac["peak_N"] == pytest.approx(15.8, rel=0.15)
    assert td_aac["peak_N"] == pytest.approx(12.0, rel=0.15)


def test_freeform_tracks_the_force_on_a_curved_part():
    config, loop, summary = run("freeform", "TD+AAC")
    assert summary["steady_state_band_N"] < 0.05 * config["setpoint.force"]
    # the tool axis really turned with the surface: the cylinder tilts it by asin(w/2/R)
    R = loop.path.R_world_tool
    tilt = np.degrees(np.arccos(np.clip(-R[:, 2, 2], -1.0, 1.0)))
    assert tilt.max() > 5.0
