"""``fr5-admittance demo``: the quick variant runs, prints its summary, lists existing files."""

import json
from pathlib import Path

import pytest

from fr5_admittance.cli import main
from fr5_admittance.commands.demo import format_summary


@pytest.mark.slow
def test_quick_demo_prints_summary_and_every_listed_file_exists(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--quick"]) == 0
    captured = capsys.readouterr()
    assert "demo 1/2" in captured.err and "demo 2/2" in captured.err  # progress on stderr
    out = captured.out
    assert "demo summary" in out and "claims met" in out and "files written:" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["quick"] is True
    assert summary["paper"]["claims"] == len(summary["paper"]["checks"]) > 0
    assert summary["polish"]["scenario"] == "freeform"
    assert summary["polish"]["controller"] == "TD+AAC"
    assert summary["polish"]["status"] == "completed"
    for key in ("peak_N", "steady_state_band_N", "path_error_rms_mm", "ik_median_us"):
        assert summary["polish"][key] > 0.0
    files = summary["files"]
    for key in ("paper_json", "paper_sine", "polish_html", "polish_log_npz", "summary"):
        assert key in files
    for path in files.values():
        assert Path(path).is_file(), path
        assert path in out  # every file is listed with its path
        assert Path(path).resolve().is_relative_to(tmp_path.resolve())
    assert (tmp_path / "paper" / "paper.json").is_file()
    assert format_summary(summary) == out.rstrip("\n")
