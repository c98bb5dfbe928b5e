"""``fr5-admittance validate``: the same scenario x controller on the kinematic and MuJoCo plants.

The fast path runs one shortened scenario with one controller on both plants; the
interruption test is slow (a subprocess and two runs).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest

from fr5_admittance.cli import main
from fr5_admittance.commands.validate import JSON_KEYS, VALIDATE_PLANTS, row_of, table
from fr5_admittance.runs import SUMMARY_KEYS

#: A short fr5-experiment: 20 mm passes, half a second of dwell and of steady window.
SHORT = (
    "--scenario",
    "fr5-experiment",
    "--set",
    "path.length=0.02",
    "--set",
    "path.width=0.02",
    "--set",
    "path.dwell=0.5",
    "--set",
    "sim.steady_window=0.5",
)
REQUIRED = (
    "scenario",
    "controller",
    "plant",
    "status",
    "peak_N",
    "overshoot_N",
    "steady_state_band_N",
    "rms_N",
    "path_error_rms_mm",
    "realtime_factor",
)


@pytest.fixture(scope="module")
def short_rows(tmp_path_factory):
    """``validate --json`` of the short run with TD+AAC on both plants (one run each)."""
    import os

    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("validate"))  # nothing MuJoCo says lands in the repo
    try:
        capture = _Capture()
        with capture:
            code = main(["validate", "--json", "--controller", "TD+AAC", *SHORT])
    finally:
        os.chdir(here)
    return code, json.loads(capture.out), capture.err


class _Capture:
    """stdout / stderr of an in-process command (capsys is function-scoped)."""

    def __enter__(self):
        import io

        self._saved = sys.stdout, sys.stderr
        sys.stdout, sys.stderr = io.StringIO(), io.StringIO()
        return self

    def __exit__(self, *exc):
        self.out, self.err = sys.stdout.getvalue(), sys.stderr.getvalue()
        sys.stdout, sys.stderr = self._saved


def test_json_has_one_row_per_plant_with_the_documented_keys(short_rows):
    code, result, err = short_rows
    assert code == 0
    rows = result["validate"]
    assert [r["plant"] for r in rows] == list(VALIDATE_PLANTS)
    for r in rows:
        assert list(r) == list(JSON_KEYS)
        assert set(REQUIRED) <= set(r)
        assert r["scenario"] == "fr5-experiment" and r["controller"] == "TD+AAC"
        assert r["status"] == "completed"
        # the numbers are finite and physical: a 10 N run peaks above 10 N, settles near it
        assert 10.0 < r["peak_N"] < 20.0
        assert r["overshoot_N"] == pytest.approx(r["peak_N"] - 10.0)
        assert 0.0 < r["steady_state_band_N"] < 1.0 and 0.0 < r["rms_N"] < 1.0
        assert 0.0 < r["path_error_rms_mm"] < 1.0
        assert 0.0 < r["min_joint_margin_rad"]
        assert r["realtime_factor"] == pytest.approx(r["simulated_s"] / r["wall_s"])
        # the true force and the sensor's agree to a few newtons, but are not one number
        assert r["peak_N"] == pytest.approx(r["peak_measured_N"], abs=3.0)
        assert r["peak_N"] != r["peak_measured_N"]
    # the estimate is said before the runs, each run as it ends
    assert "validate: 2 runs" in err and "estimated" in err
    assert "validate 1/2: fr5-experiment TD+AAC on kinematic: completed" in err
    assert "validate 2/2: fr5-experiment TD+AAC on mujoco: completed" in err


def test_row_takes_the_true_force_and_the_run_time():
    summary = dict.fromkeys(SUMMARY_KEYS)
    summary.update(
        scenario="s",
        controller="AC",
        plant="mujoco",
        status="completed",
        peak_N=11.0,
        steady_state_band_N=0.3,
        peak_true_N=12.0,
        overshoot_true_N=2.0,
        steady_state_band_true_N=0.2,
        rms_true_N=0.1,
        path_error_rms_mm=0.05,
        min_joint_margin_rad=0.5,
        max_joint_speed_ratio=0.1,
        ticks=1000,
        ticks_per_s=500.0,
    )
    row = row_of(summary, 0.008)
    assert (row["peak_N"], row["overshoot_N"]) == (12.0, 2.0)
    assert (row["steady_state_band_N"], row["rms_N"]) == (0.2, 0.1)
    assert (row["peak_measured_N"], row["steady_state_band_measured_N"]) == (11.0, 0.3)
    assert row["simulated_s"] == pytest.approx(8.0) and row["wall_s"] == pytest.approx(2.0)
    assert row["realtime_factor"] == pytest.approx(4.0)


def test_text_table_has_a_line_per_run(short_rows):
    rows = short_rows[1]["validate"]
    text = table(rows)
    lines = text.splitlines()
    assert len(lines) == 2 + len(rows)
    assert "| fr5-experiment | TD+AAC | mujoco | completed |" in lines[-1]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--plant", "nope"], "--plant 'nope' is not a registered plant"),
        (["--controller", "nope"], "--controller 'nope' is not a registered controller"),
        (["--scenario", "nope"], "scenario 'nope' does not exist"),
        (["--set", "sim.dt=-1"], "sim.dt = -1.0 is not allowed"),
        (["--scenario", "freeform", "--update-readme", "README.md"], "takes no --scenario"),
        # 3 runs of 15,500 ticks at 1000 physics steps a tick: over an hour, estimated
        (
            ["--scenario", "fr5-experiment", "--plant", "mujoco"]
            + ["--set", "mujoco.substeps=1000", "--set", "path.dwell=100"],
            "pass --force",
        ),
    ],
)
def test_bad_input_is_refused_before_any_run(argv, message, capsys):
    assert main(["validate", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "validate 1/" not in err  # no run started
    assert len(err.strip().splitlines()) <= 2  # the estimate line at most, then the error


@pytest.mark.slow
def test_ctrl_c_prints_the_finished_rows_and_exits_130(tmp_path):
    argv = [sys.executable, "-m", "fr5_admittance", "validate", "--json"]
    argv += ["--controller", "AC", *SHORT]
    # in a temporary working directory, with the package found wherever this test found it
    import os
    from pathlib import Path

    import fr5_admittance

    package = str(Path(fr5_admittance.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([package, os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        seen = b""
        while b"validate 1/2" not in seen:  # the first run has finished
            line = process.stderr.readline()
            assert line, "validate ended before its first run finished"
            seen += line
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130
    message = err.decode().strip().splitlines()[-1]
    assert message.startswith("error: validate interrupted at run 2 of 2")
    assert "the 1 finished rows are printed above; nothing was saved" in message
    rows = json.loads(out)["validate"]
    assert [(r["plant"], r["status"]) for r in rows] == [("kinematic", "completed")]
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
