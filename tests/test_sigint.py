"""A SIGINT during ``polish`` saves the ticks run so far, says where, and exits 130."""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest

from fr5_admittance.commands.polish import SUMMARY_KEYS
from fr5_admittance.commands.replay import replay_log
from fr5_admittance.sim.log import load_log

#: Wait at most this long for the run to start ticking, and for it to end after SIGINT [s].
START_TIMEOUT = 120.0
END_TIMEOUT = 60.0


def test_sigint_during_polish_leaves_a_readable_log(tmp_path):
    # paper-plane at 0.1 ms runs 70000+ ticks: long enough to be interrupted mid-run
    argv = [sys.executable, "-m", "fr5_admittance", "polish", "--scenario", "paper-plane"]
    argv += ["--out", str(tmp_path)]
    # a test runner started in the background inherits SIGINT ignored; a user's shell does not
    process = subprocess.Popen(
        argv,
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        seen = b""
        while b"%" not in seen:  # the progress bar draws once ticking has started
            byte = process.stderr.read(1)
            assert byte, "polish ended before it started ticking"
            seen += byte
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=END_TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130
    message = err.decode().strip().splitlines()[-1]
    folder = tmp_path / "paper-plane-fr5-kinematic-TDAAC"
    log_path = folder / "log.npz"
    assert message.startswith("error: interrupted at tick") and str(log_path) in message
    assert "status interrupted" in message
    channels, meta = load_log(log_path)
    assert meta["status"] == "interrupted"
    assert 0 < meta["ticks"] < 70000
    assert len(channels["t"]) == meta["ticks"]
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["ticks"] == meta["ticks"]
    # when it stopped: the tick that did not finish, and its time (both, not one of them)
    assert summary["status_tick"] == meta["ticks"]
    assert summary["status_time_s"] == pytest.approx(meta["ticks"] * 1e-4)
    assert set(SUMMARY_KEYS) <= set(summary)
    # a run stopped early has no steady window and never settled: null, not a number
    assert summary["steady_state_band_N"] is None and summary["rms_N"] is None
    assert summary["settling_time_s"] is None
    # and its log still replays
    html = replay_log(log_path, tmp_path / "replay.html")
    assert html.stat().st_size > 10_000


def test_sigterm_is_handled_like_ctrl_c(tmp_path):
    argv = [sys.executable, "-m", "fr5_admittance", "polish", "--scenario", "paper-plane"]
    process = subprocess.Popen(
        [*argv, "--out", str(tmp_path)], stderr=subprocess.PIPE, stdout=subprocess.PIPE
    )
    try:
        seen = b""
        while b"%" not in seen:
            byte = process.stderr.read(1)
            assert byte, "polish ended before it started ticking"
            seen += byte
        process.send_signal(signal.SIGTERM)
        _, err = process.communicate(timeout=END_TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130
    assert "interrupted at tick" in err.decode().strip().splitlines()[-1]
    _, meta = load_log(tmp_path / "paper-plane-fr5-kinematic-TDAAC" / "log.npz")
    assert meta["status"] == "interrupted"
