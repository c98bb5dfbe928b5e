"""The paper's polishing experiment with a named source of error (``fr5-admittance experiment``).

The fast tests check the mechanism's numbers (which the README paragraph quotes) against the
1-D loop run at the experiment's settings, and the command's bad input. The slow test runs
every case on the arm and keeps the README block current, and checks the finding it states.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from conftest import arm_run
from fr5_admittance.cli import main
from fr5_admittance.control.registry import build_controller
from fr5_admittance.paper.experiment import (
    CONTROLLERS,
    PAPER_STEADY_ERRORS,
    cases,
    mechanism,
    ordered_like_paper,
    readme_block,
    readme_block_of,
    run_cases,
)
from fr5_admittance.paper.loop import simulate
from fr5_admittance.runs import load_scenario, run_scenario
from fr5_admittance.world import PaperStiffness

ROOT = Path(__file__).resolve().parents[1]
E_AC, E_AAC = PAPER_STEADY_ERRORS["AC"], PAPER_STEADY_ERRORS["AAC"]


@pytest.fixture(scope="module")
def settings():
    return load_scenario("fr5-experiment-tilted")


class _Surface:
    """A real surface given as a height along the pass, the 1-D loop's x_e(t) at unit feed."""

    def __init__(self, height):
        self._height = height

    def height(self, x, y):
        return self._height(np.asarray(x, dtype=float))


def _run_1d(settings, kind, height, duration):
    """The experiment's controller on the 1-D loop (no noise, ideal servo) under x_e(t)."""
    controller = build_controller(kind, dict(settings), settings["sim.dt"])
    return simulate(
        controller,
        f_desired=settings["setpoint.force"],
        duration=duration,
        surface=_Surface(height),
        stiffness=PaperStiffness(settings["env.stiffness"], 0.0, 8.0),
    )


def test_the_shipped_tilt_is_a_plausible_registration_error(settings):
    mech = mechanism(settings)
    assert mech["tilt_deg"] == pytest.approx(2.0)
    rise = settings["path.length"] * math.tan(settings["surface.tilt"])
    assert rise < 0.005  # under 5 mm over a pass
    # the AC error it causes, and the tilt AC's 1.2 N would need
    assert mech["tilt_error_N"] == pytest.approx(
        settings["controller.b"] * settings["path.feed"] * math.tan(math.radians(2.0))
    )
    assert mech["tilt_for_paper_deg"] > 45.0


def test_a_persistent_rise_takes_the_stated_time_and_height_for_aac(settings):
    """AC holds b*rate against a steadily rising surface; AAC is down to 0.3/1.2 of it after
    adapt_time_s, by which the surface has risen adapt_rise_m (the README's 13 cm)."""
    mech = mechanism(settings)
    rate = E_AC / settings["controller.b"]  # the rise that gives AC 1.2 N
    start = 2.0  # after the contact transient
    duration = start + 2.0 * mech["adapt_time_s"]

    def height(t):
        return rate * np.clip(t - start, 0.0, None)

    ac = _run_1d(settings, "AC", height, duration)
    aac = _run_1d(settings, "AAC", height, duration)
    at = start + mech["adapt_time_s"]
    i = int(np.searchsorted(ac.t, at))
    assert ac.force[i] - settings["setpoint.force"] == pytest.approx(E_AC, rel=0.02)
    assert aac.force[i] - settings["setpoint.force"] == pytest.approx(E_AAC, rel=0.10)
    assert height(np.array(at)) == pytest.approx(mech["adapt_rise_m"], rel=1e-9)
    assert mech["adapt_rise_m"] > 0.1


def test_the_waviness_aac_can_cut_fourfold_is_metres_long(settings):
    """At the stated wavelength and amplitude AC's error is 1.2 N and AAC's 0.3/1.2 of it."""
    mech = mechanism(settings)
    period = mech["wave_length_m"] / settings["path.feed"]
    amplitude = mech["wave_amplitude_m"]

    def height(t):
        return amplitude * np.sin(2.0 * math.pi * t / period)

    duration = 4.0 * period
    bands = {}
    for kind in ("AC", "AAC"):
        run = _run_1d(settings, kind, height, duration)
        last = run.t >= duration - period  # the last period, transients gone
        bands[kind] = float(np.max(np.abs(run.force[last] - settings["setpoint.force"])))
    assert bands["AC"] == pytest.approx(E_AC, rel=0.05)
    assert bands["AAC"] / bands["AC"] == pytest.approx(E_AAC / E_AC, rel=0.05)
    assert mech["wave_length_m"] > 1.0 and amplitude > 0.1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--plant", "nope"], "plant.kind"),
        (["--plant", "mujoco", "--update-readme", "README.md"], "--update-readme"),
    ],
)
def test_bad_input_exits_2_with_one_line_before_any_run(argv, message, capsys):
    assert main(["experiment", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]


def _arm(scenario, controller, overrides):
    if not overrides:  # shared with the other whole-arm tests of the session
        return arm_run(scenario, controller)[2]
    return run_scenario(scenario, controller, None, dict(overrides))


@pytest.mark.slow
@pytest.mark.xdist_group("arm_runs")  # shares conftest.arm_run's cached runs
def test_readme_block_is_current_and_its_finding_holds(settings):
    results = run_cases(run=_arm)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(readme) == readme_block(results, settings), (
        "README is stale: run `fr5-admittance experiment --update-readme README.md`"
    )

    def bands(case):
        return {
            c: next(
                r["summary"]["steady_state_band_N"]
                for r in results
                if r["case"] == case and r["controller"] == c
            )
            for c in CONTROLLERS
        }

    none, tilted, steep, stiff = cases()
    assert all(r["summary"]["status"] == "completed" for r in results)
    # the plausible tilt leaves every controller at the noise band: no paper ordering
    for case in (none, tilted):
        b = bands(case)
        assert not ordered_like_paper(b)
        assert max(b.values()) < 2.0 * min(b.values())
    # the steep tilt gives AC the paper's 1.2 N, and AAC is no better
    b = bands(steep)
    assert b["AC"] == pytest.approx(E_AC, rel=0.10)
    assert b["AAC"] >= 0.9 * b["AC"]
    assert not ordered_like_paper(b)
    # an admittance stiffness gives AC its 1.2 N (RMS) and AAC cuts it fourfold, TD+AAC no more
    ac, aac, td = (
        next(r["summary"] for r in results if r["case"] == stiff and r["controller"] == c)
        for c in CONTROLLERS
    )
    assert ac["rms_N"] == pytest.approx(E_AC, rel=0.05)
    assert ac["steady_state_band_N"] / aac["steady_state_band_N"] >= 3.0
    assert td["steady_state_band_N"] == pytest.approx(aac["steady_state_band_N"], rel=0.02)
    assert not ordered_like_paper(bands(stiff))
