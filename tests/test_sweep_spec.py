"""Sweep specs are checked whole before anything runs: one clear error line per problem."""

from __future__ import annotations

import pytest

from fr5_admittance.cli import main
from fr5_admittance.errors import ConfigError
from fr5_admittance.sweep.spec import load_spec, parse_spec, shipped_specs

ARM = {"base": "fr5-experiment", "axes": {"env.stiffness": [3000.0, 6000.0]}}
PAPER = {"base": "paper", "axes": {"controller.sigma": {"log": [1e-3, 1e-2], "n": 3}}}


def _error(table: dict) -> str:
    with pytest.raises(ConfigError) as caught:
        parse_spec(table, "s.toml")
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("s.toml")
    return message


def test_a_valid_spec_is_read():
    spec = parse_spec(
        {
            **ARM,
            "controllers": ["AC", "TD+AAC"],
            "replicas": 2,
            "set": {"path": {"length": 0.01}},
            "axes": {
                "env": {"stiffness": {"log": [1e3, 1e5], "n": 3}},
                "servo.delay_ticks": [0, 2],
            },
        },
        "s.toml",
    )
    assert spec.model == "arm" and spec.plant == "kinematic"  # the base's plant.kind
    assert spec.axis_keys == ("env.stiffness", "servo.delay_ticks")
    assert spec.axes[0].values == (1e3, pytest.approx(1e4), 1e5)
    assert spec.fixed == {"path.length": 0.01}
    assert spec.replica_seeds == (1, 2)  # from the base's sim.seed = 1
    assert spec.count() == 3 * 2 * 2 * 2
    paper = parse_spec(PAPER, "p.toml")
    assert paper.model == "paper" and paper.plant == "1-D"
    assert paper.controllers == ("TD+AAC",) and paper.surfaces == ("plane",)
    assert paper.replica_seeds == (0,)  # the paper's sim.seed
    # the new vocabulary: one key, one meaning, in both schemas
    both = parse_spec(
        {**PAPER, "controllers": ["TD+AC"], "axes": {"servo.tau": [0.0, 0.01]}}, "p.toml"
    )
    assert both.axis_keys == ("servo.tau",) and both.controllers == ("TD+AC",)
    noisy = parse_spec(
        {**PAPER, "replicas": 2, "set": {"sensor.noise_std": 0.5}}, "p.toml"
    )  # a noisy sensor: replicas are runs of their own
    assert noisy.replica_seeds == (0, 1) and noisy.count() == 3 * 2


def test_the_issues_example_form_is_accepted():
    import tomllib

    text = """
base = "fr5-experiment"          # shipped scenario name, TOML path, or "paper"
plant = "kinematic"
controllers = ["AC", "TD+AAC"]
design = "grid"                  # grid | random | lhs
samples = 100                    # random / lhs
seed = 1
replicas = 1
[axes]
"env.stiffness" = [3000, 6000, 12000]
"controller.b" = { log = [10, 100], n = 5 }
"path.feed" = { lin = [0.01, 0.05], n = 3 }
"""
    spec = parse_spec(tomllib.loads(text), "example.toml")
    assert spec.design == "grid" and spec.samples is None  # a grid runs every combination
    assert spec.count() == 3 * 5 * 3 * 2


def test_the_plant_comes_from_the_spec_the_base_or_an_axis():
    mujoco = parse_spec({**ARM, "plant": "mujoco"}, "s.toml")
    assert mujoco.plant == "mujoco"
    swept = parse_spec(
        {**ARM, "axes": {"plant.kind": ["kinematic", "mujoco"], "env.stiffness": [6000.0]}},
        "s.toml",
    )
    assert swept.plant == "kinematic|mujoco" and swept.count() == 2


def test_a_plant_whose_package_is_missing_is_refused_before_anything_runs(monkeypatch):
    from fr5_admittance.sweep import spec as spec_module

    # MuJoCo is installed here: point the check at a module that is not, to see its refusal
    monkeypatch.setitem(spec_module._PLANT_PACKAGES, "mujoco", ("no_such_module_13", "mujoco"))
    message = _error({**ARM, "plant": "mujoco"})
    assert "plant 'mujoco' needs the 'no_such_module_13' package" in message
    assert "pip install -e '.[mujoco]'" in message
    swept = {**ARM, "axes": {"plant.kind": ["kinematic", "mujoco"]}}
    assert "needs the 'no_such_module_13' package" in _error(swept)
    parse_spec(ARM, "s.toml")  # the kinematic plant needs nothing more


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"desgin": "grid"}, "unknown key 'desgin'; did you mean 'design'?"),
        ({"design": "latin"}, "design = 'latin' is not allowed"),
        ({"design": "lhs"}, "design = 'lhs' needs samples"),
        ({"samples": 0}, "samples = 0 is not allowed: expected an integer >= 1"),
        ({"replicas": 0}, "replicas = 0 is not allowed: expected an integer >= 1"),
        ({"replicas": "2"}, "replicas = '2' has the wrong type: expected an integer"),
        ({"seed": -1}, "seed = -1 is not allowed"),
        ({"allow_unstable": "yes"}, "allow_unstable = 'yes' has the wrong type"),
        ({"controllers": "AC"}, "controllers = 'AC' has the wrong type: expected a list"),
        ({"controllers": []}, "controllers is empty"),
        ({"controllers": ["TD+ACC"]}, "controllers: 'TD+ACC' is not known; did you mean"),
        ({"controllers": ["AC", "AC"]}, "controllers names 'AC' twice"),
        ({"plant": "mujuco"}, "plant 'mujuco' is not known; did you mean 'mujoco'?"),
        ({"plant": "mujoco", "axes": {"plant.kind": ["kinematic"]}}, "both name the plant"),
        ({"plant": "mujoco", "set": {"plant.kind": "mujoco"}}, "both name the plant"),
        ({"set": {"controller.kind": "AC"}}, "list the controllers in `controllers`"),
        ({"axes": {"sim.duration": [1.0]}}, "'sim.duration' is not a setting of base"),
        ({"surfaces": ["sine"]}, "surfaces is for the 1-D loop"),
        ({"axes": {}}, "axes is empty"),
        ({"axes": {"env.stiffness": []}}, "axes.env.stiffness is empty"),
        ({"axes": {"env.stiffness": {"lin": [1e3, 2e3], "n": 0}}}, "the axis is empty"),
        (
            {"axes": {"env.stiffness": {"log": [0.0, 1e5], "n": 3}}},
            "a log range needs both ends > 0",
        ),
        (
            {"axes": {"env.stiffness": {"log": [-1e3, 1e5], "n": 3}}},
            "a log range needs both ends > 0",
        ),
        ({"axes": {"env.stiffness": {"log": [1e3, 1e5]}}}, "needs n, the number of values"),
        ({"axes": {"env.stiffness": {"lin": [1e3, 1e5], "m": 3}}}, "unknown key 'm'"),
        ({"axes": {"env.stiffness": {"lin": [1e3, 1e5], "log": [1, 2], "n": 2}}}, "exactly one"),
        ({"axes": {"env.stiffness": {"lin": [1e3], "n": 2}}}, "expected [a, b]"),
        (
            {"axes": {"env.stifness": [1e3]}},
            "'env.stifness' is not a setting of base 'fr5-experiment'; "
            "did you mean 'env.stiffness'?",
        ),
        ({"axes": {"env.stiffness": ["hard"]}}, "env.stiffness = 'hard' has the wrong type"),
        ({"axes": {"env.stiffness": [-5.0]}}, "env.stiffness = -5.0 is not allowed"),
        ({"axes": {"servo.delay_ticks": {"lin": [0, 4], "n": 4}}}, "not whole numbers"),
        ({"axes": {"servo.delay_ticks": [0.5]}}, "has the wrong type: expected an integer"),
        ({"axes": {"path.kind": {"lin": [0, 1], "n": 2}}}, "give a list of values"),
        ({"axes": {"controller.kind": ["AC"]}}, "list the controllers in `controllers`"),
        ({"set": {"path.lenght": 0.01}}, "'path.lenght' is not a setting of base"),
        ({"set": {"env.stiffness": 1.0}}, "is both in set and in axes"),
        ({"replicas": 2, "replica_seeds": [1]}, "expected one per replica (2)"),
        ({"replicas": 2, "replica_seeds": [4, 4]}, "replica_seeds repeats a seed"),
        ({"replicas": 2, "axes": {"sim.seed": [1, 2]}}, "sim.seed is an axis"),
        ({"base": "fr5-experimnt"}, "scenario 'fr5-experimnt' does not exist"),
        ({"base": "missing.toml"}, "scenario file 'missing.toml' does not exist"),
        ({"base": 3}, "base = 3 is not allowed"),
    ],
)
def test_bad_arm_specs_are_refused_with_one_line(change, expected):
    assert expected in _error({**ARM, **change})


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"axes": {"controller.sigmaa": [0.01]}}, "did you mean 'controller.sigma'?"),
        ({"axes": {"path.length": [0.1]}}, "'path.length' is not a setting of base 'paper'"),
        ({"axes": {"sim.servo_tau": [0.1]}}, "did you mean 'servo.tau'?"),  # the old key
        ({"axes": {"env.slope_rate": [0.1]}}, "did you mean 'surface.slope_rate'?"),
        ({"controllers": ["TD+ACC"]}, "controllers: 'TD+ACC' is not known; did you mean"),
        ({"surfaces": ["wave"]}, "surfaces: 'wave' is not known"),
        ({"replicas": 3}, "without sensor noise (sensor.noise_std = 0) is deterministic"),
        ({"plant": "kinematic"}, "base 'paper' is the 1-D loop"),
        ({"axes": {"plant.kind": ["mujoco"]}}, "'plant.kind' is not a setting of base 'paper'"),
        ({"design": "random", "samples": 5}, "n is for design = 'grid'"),
    ],
)
def test_bad_paper_specs_are_refused_with_one_line(change, expected):
    assert expected in _error({**PAPER, **change})


def test_the_cli_refuses_a_bad_spec_with_exit_2_before_anything_runs(tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text('base = "fr5-experiment"\n[axes]\n"env.stiffness" = {log = [0, 1e5], n = 3}\n')
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "log range" in err[0]
    assert not out.exists()
    assert main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "sweep spec" in capsys.readouterr().err
    spec.write_text("base = [")
    assert main(["sweep", str(spec)]) == 2
    assert "is not valid TOML" in capsys.readouterr().err


def test_the_cli_dry_run_prints_runs_and_estimate(tmp_path, capsys):
    assert main(["sweep", "arm-robustness", "--dry-run", "--json"]) == 0
    import json

    info = json.loads(capsys.readouterr().out)
    assert info["runs"] == 9 * 5 * 4 and info["estimate_s"] > 0


@pytest.mark.parametrize("name", shipped_specs())
def test_shipped_specs_load(name):
    spec = load_spec(name)
    assert spec.count() > 0
    assert len(spec.axes) == 2


def test_shipped_specs_are_package_data():
    import tomllib
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text()
    data = tomllib.loads(text)["tool"]["setuptools"]["package-data"]["fr5_admittance"]
    assert "scenarios/sweeps/*.toml" in data
    assert set(shipped_specs()) == {"aac-stability", "arm-robustness", "robustness"}


def test_the_shipped_specs_use_keys_of_the_settings_vocabulary():
    import tomllib

    from fr5_admittance.paper.settings import PAPER_SCHEMA
    from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
    from fr5_admittance.sweep.spec import spec_path

    for name in shipped_specs():
        spec = load_spec(name)
        schema = PAPER_SCHEMA if spec.model == "paper" else POLISH_SCHEMA
        table = tomllib.loads(spec_path(name).read_text())
        for key in [*table.get("axes", {}), *table.get("set", {})]:
            assert key in schema.settings, (name, key)


def test_resume_of_a_folder_without_a_sweep_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "typo"
    assert main(["sweep", "aac-stability", "--resume", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--resume" in err[0] and str(out) in err[0], err
    assert not out.exists()


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        # refused at once, before a grid of 1e8 values or 2e9 replica seeds is built
        (
            {"axes": {"controller.sigma": {"log": [1e-3, 1.0], "n": 100_000_000}}},
            "n = 100000000 is not allowed: expected an integer in [2, 1000000]",
        ),
        (
            {"replicas": 2_000_000_000, "set": {"sensor.noise_std": 0.1}},
            "replicas = 2000000000 is not allowed: expected an integer in [1, 1000000]",
        ),
    ],
)
def test_a_spec_far_past_the_run_limit_is_refused_at_once(change, expected):
    import time

    started = time.perf_counter()
    assert expected in _error({**PAPER, **change})
    assert time.perf_counter() - started < 10.0


@pytest.mark.parametrize(
    "option", [["--x", "controller.b"], ["--metric", "rms_N"], ["--figure", "map.png"]]
)
def test_a_plot_option_without_plot_is_refused_not_ignored(option, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", "aac-stability", "--dry-run", "--out", str(out), *option]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {option[0]} is only used with --plot")
    assert not out.exists()


def test_plot_of_a_folder_without_a_sweep_says_so(tmp_path, capsys):
    assert main(["sweep", "--plot", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "holds no sweep results" in err[0], err
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "results.parquet").write_text("not parquet")
    assert main(["sweep", "--plot", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a readable Parquet table" in err[0], err


def test_plot_figure_into_a_path_under_a_file_is_refused(tmp_path, capsys):
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder = tmp_path / "sweep"
    folder.mkdir()
    # the folder check comes before the figure is drawn: any readable table will do
    pq.write_table(
        pa.table({"run_id": ["a"], "run_index": [0], "controller.b": [1.0]}),
        folder / "results.parquet",
    )
    blocker = tmp_path / "file"
    blocker.write_text("")
    argv = ["sweep", "--plot", str(folder), "--x", "controller.b", "--y", "controller.sigma"]
    code = main([*argv, "--metric", "rms_N", "--figure", str(blocker / "map.png")])
    captured = capsys.readouterr()
    assert code == 2 and "Traceback" not in captured.err, captured
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "--figure folder" in err[0] and "is a file" in err[0], err
