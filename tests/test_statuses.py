"""A run is ``completed`` only if the force loop did its work; every other end has its name.

Short fr5-experiment passes with the part where it should not be: upside down, 5 cm too high,
too low to reach half the force, falling away mid-pass. Each ends with its own status and
exit code, and says what happened in words.
"""

from __future__ import annotations

import json

import pytest

from fr5_admittance.cli import main
from fr5_admittance.status import EXIT_CODES, STATUSES, describe

BASE = ['path.kind="line"', "path.length=0.04", "path.dwell=0.5", "sim.steady_window=0.3"]
CASES = {
    "upside_down": (["surface.tilt=3.14159"], "no_contact"),
    "part_5cm_too_high": (["surface.offset=0.05"], "aborted_force_limit"),
    "part_too_low_to_press": (
        ["surface.offset=-0.0008", "safety.max_correction=0.001"],
        "force_not_reached",
    ),
    "part_falls_away": (
        ['surface.deviation="slope"', "surface.slope_rate=-0.05", "safety.max_correction=0.005"],
        "contact_lost",
    ),
}


def _polish(tmp_path, sets, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
    for value in [*BASE, *sets]:
        argv += ["--set", value]
    code = main(argv)
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_run_that_did_not_do_the_work_is_not_completed(case, tmp_path, capsys):
    sets, expected = CASES[case]
    code, summary, err = _polish(tmp_path, sets, capsys)
    assert summary["status"] == expected
    assert code == EXIT_CODES[expected] and code not in (0, 2)
    assert summary["status_message"] == describe(expected)
    assert summary["reason"]  # the specific cause, in words
    assert f"run ended with status {expected}" in err
    # every key of a completed run's summary is there, null where the run did not get
    completed = STATUSES["completed"]
    assert completed.code == 0
    assert summary["steady_state_band_N"] is None


def test_the_statuses_have_distinct_exit_codes():
    codes = [status.code for status in STATUSES.values()]
    assert len(set(codes)) == len(codes)
    assert EXIT_CODES["completed"] == 0 and 2 not in codes


def test_an_over_force_run_reports_the_force_it_read(tmp_path, capsys):
    code, summary, _ = _polish(tmp_path, ["surface.offset=0.05"], capsys)
    assert summary["peak_N"] > 200.0  # the 300 N contact, not the 0 N the loop held
    assert "beyond the sensor's range" in summary["reason"]
