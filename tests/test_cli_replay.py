"""``fr5-admittance replay`` and the loop/log glue of ``viz.run`` (live view, HTML replay).

One short polish log (a 20 mm pass at 1 ms) is shared by the module.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from fr5_admittance.cli import main
from fr5_admittance.commands.polish import run_polish
from fr5_admittance.config import flatten, scenario_path
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.log import load_log
from fr5_admittance.sim.scenario import build
from fr5_admittance.viz.run import live_view_for, replay_arrays

SHORT = ("path.length=0.02", "sim.dt=0.001", "controller.ki=20.0", "sim.steady_window=0.1")


@pytest.fixture(scope="module")
def log_npz(tmp_path_factory):
    out = tmp_path_factory.mktemp("polish")
    summary = run_polish("paper-plane", SHORT, out, quiet=True)
    return summary["files"]["log_npz"]


def test_replay_writes_html_next_to_the_log_by_default(log_npz, capsys):
    assert main(["replay", log_npz]) == 0
    html = Path(log_npz).with_name("replay.html")
    assert f"replay: wrote {html}" in capsys.readouterr().out
    page = html.read_text(encoding="utf-8")
    assert "<title>fr5-admittance replay</title>" in page
    assert "fr5Commands" in page and "fr5-legend" in page  # scene replayed inline, legend


def test_replay_html_option_and_no_banner_on_stdout(log_npz, tmp_path, capsys):
    out = tmp_path / "sub" / "r.html"
    assert main(["replay", log_npz, "--html", str(out)]) == 0
    assert out.is_file() and out.stat().st_size > 10_000
    assert capsys.readouterr().out.strip() == f"replay: wrote {out}"


def test_missing_log_is_a_clear_error(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "nope.npz")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "does not exist" in err


def test_unreadable_log_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    assert main(["replay", str(bad)]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_log_without_settings_is_a_clear_error(tmp_path, capsys):
    bare = tmp_path / "bare.npz"
    np.savez(bare, t=np.zeros(3))
    assert main(["replay", str(bare)]) == 2
    assert "no scenario settings" in capsys.readouterr().err


def test_stored_settings_flatten_back_to_the_same_config(log_npz):
    _, meta = load_log(log_npz)
    config = POLISH_SCHEMA.load(values=flatten(meta["settings"]))
    expected = POLISH_SCHEMA.load(scenario_path("paper-plane"), SHORT)
    assert dict(config) == dict(expected)


def test_force_error_is_measured_minus_desired(log_npz):
    channels, _ = load_log(log_npz)
    arrays = replay_arrays(channels)
    np.testing.assert_array_equal(
        arrays["force_error"], channels["force_measured"] - channels["force_desired"]
    )


def test_live_view_sends_about_30_frames_per_simulated_second():
    config = POLISH_SCHEMA.load(scenario_path("paper-plane"), SHORT)
    loop = build(config)
    view = live_view_for(loop)
    try:
        assert view.url.startswith("http://127.0.0.1")
        loop.run(on_tick=view)
    finally:
        view.close()
    duration = (loop.log.count - 1) * loop.dt
    assert abs(view.view.frames_sent - (math.floor(duration * 30) + 1)) <= 1
    # the live scene framed the workpiece and the planned path
    assert {"workpiece", "planned_path", "arm"} <= set(view.scene._bounds)
