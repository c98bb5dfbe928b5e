"""The ``paper`` sub-command: JSON output, figures, settings errors, stability, README update.

Runs are shortened (``sim.duration``) where the claim does not need the full 20 s; the
reproduction numbers themselves are checked in ``test_readme_paper.py``.
"""

import contextlib
import io
import json

import pytest

from fr5_admittance.cli import main
from fr5_admittance.config import scenario_path
from fr5_admittance.paper import PAPER_SCHEMA, load_settings
from fr5_admittance.paper.report import FIGURE_FILES, README_END, README_START

SHORT = ["--set", "sim.duration=0.6", "--set", "sim.steady_window=0.2"]
RUN_KEYS = {
    "surface",
    "controller",
    "peak_N",
    "overshoot_N",
    "steady_state_band_N",
    "rms_N",
    "settling_time_s",
}


@pytest.fixture(scope="module")
def json_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["paper", "--json", "--out", str(out), *SHORT])
    return code, stdout.getvalue(), stderr.getvalue(), out


def test_json_mode_prints_exactly_one_json_object(json_run):
    code, stdout, stderr, _ = json_run
    assert code == 0
    data = json.loads(stdout)  # fails on anything else on stdout
    assert stdout.strip().count("\n") == 0
    assert "paper:" in stderr  # progress goes to stderr
    assert set(data) >= {"td", "runs", "variants"}


def test_json_holds_every_run_in_the_documented_shape(json_run):
    data = json.loads(json_run[1])
    assert [c["r0"] for c in data["td"]] == [10.0, 100.0, 1000.0]
    assert all({"r0", "reach_time_s", "overshoot"} <= set(c) for c in data["td"])
    pairs = {(r["surface"], r["controller"]) for r in data["runs"]}
    assert pairs == {(s, c) for s in ("plane", "slope", "sine") for c in ("AC", "AAC", "TD+AAC")}
    for run in data["runs"] + data["variants"]:
        assert RUN_KEYS <= set(run)
        assert run["diverged_at_s"] is None
    variants = {(r["variant"], r["dt_s"], round(r["sigma"], 12)) for r in data["variants"]}
    assert variants == {("same K_I", 1e-3, 0.02), ("same sigma", 1e-3, 0.002)}
    assert len(data["variants"]) == 18


def test_figures_are_written(json_run):
    out = json_run[3]
    for name in FIGURE_FILES.values():
        assert (out / name).read_bytes().startswith(b"\x89PNG")


def test_text_mode_prints_the_tables(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), *SHORT]) == 0
    text = capsys.readouterr().out
    assert "| Result | Paper |" in text and "±1.2 → ±0.01 N" in text
    assert "| sine | TD+AAC |" in text


def test_shipped_toml_sets_the_papers_values_with_the_arms_keys():
    shipped = load_settings()
    from_file = {
        k for k, source in shipped.sources.items() if source == str(scenario_path("paper"))
    }
    # the reproduction's own settings, the controller's, the contact's, the motion's and the
    # servo's: the same keys as a whole-arm scenario's
    assert {
        "sim.dt",
        "controller.sigma",
        "td.r0",
        "env.stiffness",
        "surface.sine_period",
    } <= from_file
    assert {"servo.kind", "servo.tau", "servo.delay_ticks"} <= from_file
    assert shipped["sim.dt"] == 1e-4 and shipped["controller.sigma"] == 0.002
    assert set(PAPER_SCHEMA.settings) >= from_file


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sim.dtt=0.001", "did you mean 'sim.dt'"),
        ("sim.dt=-1", "sim.dt"),
        ("sim.dt=fast", "wrong type"),
        ("servo.delay_ticks=-2", "servo.delay_ticks"),
        ("controller.sigma=0", "controller.sigma"),
        ("sim.steady_window=30", "sim.steady_window"),
        ("env.stiffness_amplitude=7000", "env.stiffness_amplitude"),
        ("controller.sigma=0.5", "sigma"),  # beyond the Routh bound: refused by the AAC
    ],
)
def test_bad_settings_exit_2_with_a_clear_message(override, message, tmp_path, capsys):
    code = main(["paper", "--out", str(tmp_path), "--set", override])
    assert code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err
    assert not any(tmp_path.iterdir())  # nothing ran, nothing written


def test_config_file_replaces_the_shipped_one(tmp_path, capsys):
    config = tmp_path / "mine.toml"
    config.write_text("[sim]\nduration = 0.4\nsteady_window = 0.1\n[controller]\nb = 150.0\n")
    out = tmp_path / "out"
    assert main(["paper", "--json", "--out", str(out), "--config", str(config)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["runs"][0]["peak_N"] > 0
    bad = tmp_path / "bad.toml"
    bad.write_text("[controler]\nb = 150.0\n")
    assert main(["paper", "--out", str(out), "--config", str(bad)]) == 2
    assert "did you mean 'controller.b'" in capsys.readouterr().err


# m = 0.005 kg: b*dt/m = 2.5 at 0.1 ms, outside semi-implicit Euler's stable range.
UNSTABLE = ["--set", "controller.m=0.005", *SHORT]


def test_unstable_settings_are_rejected_before_running(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path), *UNSTABLE]) == 2
    err = capsys.readouterr().err
    assert "unstable" in err and "--allow-unstable" in err
    assert not any(tmp_path.iterdir())


def test_allow_unstable_runs_and_reports_the_divergence(tmp_path, capsys):
    assert main(["paper", "--json", "--allow-unstable", "--out", str(tmp_path), *UNSTABLE]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert all(r["diverged_at_s"] is not None for r in data["runs"])
    assert all(r["steady_state_band_N"] is None for r in data["runs"])
    assert "DIVERGED" in captured.err


def test_update_readme_rewrites_only_the_marked_block(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\nbefore\n\n{README_START}\nold\n{README_END}\n\nafter\n")
    figure = tmp_path / "docs" / "fig9.png"
    args = ["paper", "--out", str(tmp_path / "out"), *SHORT]
    assert main([*args, "--update-readme", str(readme), "--figure", str(figure)]) == 0
    text = readme.read_text()
    assert text.startswith("# Title\n\nbefore\n\n" + README_START)
    assert text.endswith(README_END + "\n\nafter\n")
    assert "old" not in text and "![Fig. 9" in text and "(docs/fig9.png)" in text
    assert "sim.duration=0.6" in text  # says the settings are not the shipped ones
    assert figure.read_bytes().startswith(b"\x89PNG")
    capsys.readouterr()
    # rerunning with the same settings leaves the file as it is
    assert main([*args, "--update-readme", str(readme), "--figure", str(figure)]) == 0
    assert readme.read_text() == text
    assert "unchanged" in capsys.readouterr().err


def test_update_readme_without_markers_is_an_error(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    args = ["paper", "--out", str(tmp_path / "out"), *SHORT, "--update-readme", str(readme)]
    assert main([*args, "--figure", str(tmp_path / "f.png")]) == 2
    assert "paper:start" in capsys.readouterr().err
    assert readme.read_text() == "# no markers\n"
