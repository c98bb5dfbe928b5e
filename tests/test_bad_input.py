"""Every bad input a user can type or point at: exit 2, one ``error:`` line, nothing written.

Each case runs the command line in-process and checks that the message names the input and
what is allowed, and that no output folder was left behind. A few run as real processes, to
see that no traceback reaches the terminal.
"""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from fr5_admittance.cli import main

#: A short fr5-experiment run (its bad settings are refused before it would start).
SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]


def _sets(values) -> list[str]:
    return [arg for value in values for arg in ("--set", value)]


def _polish(*sets: str, scenario: str = "fr5-experiment") -> list[str]:
    return ["polish", "--scenario", scenario, *_sets([*SHORT, *sets])]


@pytest.fixture
def files(tmp_path):
    """Scenario and log files a user might point at by mistake."""
    made = {
        "latin1": tmp_path / "latin1.toml",
        "binary": tmp_path / "binary.toml",
        "utf16": tmp_path / "utf16.toml",
        "not_toml": tmp_path / "broken.toml",
        "clash": tmp_path / "clash.toml",
        "folder": tmp_path / "folder.toml",
        "huge": tmp_path / "huge.toml",
        "plain": tmp_path / "plain.txt",
        "empty": tmp_path / "empty.toml",
        "npz_text": tmp_path / "text.npz",
        "npz_folder": tmp_path / "folder.npz",
        "npz_bare": tmp_path / "bare.npz",
        "npz_shapes": tmp_path / "shapes.npz",
    }
    made["latin1"].write_bytes("[controller]\nb = 125.0 # Dämpfung\n".encode("latin-1"))
    made["binary"].write_bytes(bytes(range(256)))
    made["utf16"].write_text("[controller]\nb = 125.0\n", encoding="utf-16")
    made["not_toml"].write_text("[controller\nb = \n")
    made["clash"].write_text("controller = 1\n[controller]\nb = 2.0\n")
    made["folder"].mkdir()
    made["huge"].write_bytes(b"# " + b"x" * (2 << 20) + b"\n")
    made["plain"].write_text("hello\n")
    made["empty"].write_text("# my scenario\n\n")
    made["npz_text"].write_text("not an archive")
    made["npz_folder"].mkdir()
    np.savez(made["npz_bare"], t=np.zeros(3))
    np.savez(made["npz_shapes"], t=np.zeros(3), q=np.zeros(3), meta_json=np.array("{}"))
    return made


def _refused(argv, capsys, tmp_path, *needles: str) -> str:
    out = tmp_path / "out"
    if "--out" not in argv and argv[0] in ("polish", "paper", "demo"):
        argv = [*argv, "--out", str(out)]
    code = main(argv)
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert "Traceback" not in captured.err and captured.out == ""
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert not out.exists()
    return lines[0]


@pytest.mark.parametrize(
    ("key", "needles"),
    [
        ("latin1", ["not UTF-8", "latin1.toml"]),
        ("binary", ["not UTF-8", "binary.toml"]),
        ("utf16", ["not UTF-8"]),
        ("not_toml", ["not valid TOML", "broken.toml"]),
        ("clash", ["not valid TOML"]),
        ("folder", ["is a directory"]),
        ("huge", ["bytes", "at most"]),
        ("plain", ["plain.txt", "not valid TOML"]),
        ("empty", ["empty.toml", "holds no settings"]),
    ],
)
def test_a_scenario_file_that_is_not_a_scenario(files, key, needles, capsys, tmp_path):
    _refused(["polish", "--scenario", str(files[key])], capsys, tmp_path, *needles)
    _refused(["paper", "--config", str(files[key])], capsys, tmp_path, *needles)


def test_a_fifo_is_refused_not_read_forever(tmp_path, capsys):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    _refused(["polish", "--scenario", str(fifo)], capsys, tmp_path, "not a regular file")


@pytest.mark.parametrize(
    ("sets", "needles"),
    [
        (["sim.seed=-1"], ["sim.seed", "[0, 4294967295]"]),
        (["sim.seed=99999999999999"], ["sim.seed"]),
        (["sensor.delay_ticks=-1"], ["sensor.delay_ticks"]),
        (["sensor.delay_ticks=100000"], ["sensor.delay_ticks", "longer than the whole"]),
        (["servo.delay_ticks=9223372036854775807"], ["servo.delay_ticks"]),
        (["log.every=0"], ["log.every"]),
        (["robot.home=[1, 2]"], []),  # wrong length: refused when the robot loads
        (["robot.home=[1, nan]"], ["robot.home", "finite"]),
        (["setpoint.force=250"], ["setpoint.force", "safety.sensor_range"]),
        (["safety.sensor_range=5"], ["setpoint.force", "safety.sensor_range = 5"]),
        (["safety.force_limit=5"], ["safety.force_limit", "setpoint.force"]),
        (["safety.contact_force=6"], ["safety.contact_force", "half the set force"]),
        (["sim.steady_window=100"], ["sim.steady_window", "pressing phases"]),
        (["controller.m=1e-9"], ["controller.m = 1e-09", "stable from controller.m >="]),
        (["sim.dt=0.5", "safety.stale_time=0"], ["sim.dt = 0.5", "stable from sim.dt <="]),
        (["controller.sigma=0.5"], ["controller.sigma = 0.5", "largest stable"]),
        (['controller.kind="AC"', "controller.b=1e6"], ["controller.b = 1e+06"]),
        (["env.stiffness=1e9"], ["contact stiffness", "stable up to"]),
        (["path.dwell=100000"], ["path.dwell = 100000", "ticks", "GB", "--force"]),
        (["controller.ki=2", "sim.dt=1e-7"], ["sim.dt = 1e-07", "--force"]),
        (["path.stepover=1", 'path.kind="raster"'], ["path.stepover"]),
        (['servo.kind="lag"', "servo.tau=0"], ["servo.tau"]),
        (['surface.kind="cylinder"', 'surface.deviation="sine"'], ["surface.deviation"]),
        (["workpiece.x=1.5"], ["workspace", "tick 0"]),
        (['ik.solver="nosuchsolver"'], ["ik.solver", "installed"]),
        (['robot.name="no_such_robot"'], ["no_such_robot"]),
        (['robot.tool_parent="no_frame"'], ["no_frame", "robot.tool_parent"]),
    ],
)
def test_settings_that_cannot_mean_what_the_user_thinks(sets, needles, capsys, tmp_path):
    _refused(_polish(*sets), capsys, tmp_path, *needles)


@pytest.mark.parametrize(
    ("sets", "needles"),
    [
        (['robot.name="no_such_robot"'], ["robot.name = 'no_such_robot' is not allowed", "ur5"]),
        (['robot.name="ur5e"'], ["robot.name = 'ur5e'", "did you mean 'ur5'?"]),
        (['robot.name="missing.urdf"'], ["robot.name = 'missing.urdf'", "does not exist"]),
    ],
)
def test_an_unknown_robot_is_named_as_robot_name(sets, needles, capsys, tmp_path):
    _refused(_polish(*sets), capsys, tmp_path, *needles)


@pytest.mark.parametrize(
    ("kind", "hint"),
    [
        ("td+aac", "did you mean 'TD+AAC'?"),  # listed only AC .. VSAAC, as if TD+ were not
        ("TD+TD+AAC", "did you mean 'TD+AAC'?"),
        ("aac", "did you mean 'AAC'?"),
        ("XYZ+ILC", "+ILC"),
    ],
)
def test_a_wrong_controller_kind_lists_every_kind_with_a_hint(kind, hint, capsys, tmp_path):
    argv = ["polish", "--scenario", "fr5-experiment", "--controller", kind, *_sets(SHORT)]
    line = _refused(argv, capsys, tmp_path, f"controller.kind = {kind!r}", "TD+AAC", hint)
    assert "expected a registered controller" in line
    assert line.startswith(f"error: --controller {kind}: ")  # as typed, not as a --set


def test_the_paper_settings_are_not_a_polish_scenario(capsys, tmp_path):
    _refused(["polish", "--scenario", "paper"], capsys, tmp_path, "fr5-admittance paper")


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["paper", "--set", "ik.solver=daqp"], ["'ik.solver'", "fr5-admittance polish takes it"]),
        (
            ["polish", "--scenario", "fr5-experiment", "--set", "variants.dt=0.001"],
            ["'variants.dt'", "fr5-admittance paper takes it"],
        ),
    ],
)
def test_a_setting_of_the_other_kind_of_run_says_which_command_takes_it(
    argv, needles, capsys, tmp_path
):
    _refused(argv, capsys, tmp_path, "unknown setting", *needles)


@pytest.mark.parametrize(
    ("sets", "needles"),
    [
        (["sim.duration=1e7"], ["sim.duration = 1e+07", "memory", "even with --force"]),
        (["sim.dt=0.5"], ["sim.dt = 0.5", "stable from sim.dt <="]),
        (["variants.dt=0.5"], ["variants.dt = 0.5"]),
        (["controller.m=1e-9"], ["controller.m = 1e-09"]),
        (["controller.sigma=0.2"], ["controller.sigma"]),
        (["servo.delay_ticks=-3"], ["servo.delay_ticks"]),
    ],
)
def test_paper_settings_refused_before_running(sets, needles, capsys, tmp_path):
    _refused(["paper", *_sets(sets)], capsys, tmp_path, *needles)


@pytest.mark.parametrize("command", ["polish", "paper", "demo"])
@pytest.mark.parametrize("target", ["/proc/x", "file", "under_file"])
def test_an_output_folder_that_cannot_be_written(command, target, files, capsys, tmp_path):
    out = {"/proc/x": "/proc/x", "file": files["plain"], "under_file": files["plain"] / "sub"}
    argv = {
        "polish": _polish(),
        "paper": ["paper", "--set", "sim.duration=0.6", "--set", "sim.steady_window=0.2"],
        "demo": ["demo", "--quick"],
    }[command]
    _refused([*argv, "--out", str(out[target])], capsys, tmp_path, "--out", str(out[target]))


@pytest.mark.parametrize(
    "argv",
    [
        ["polish", "--out", ""],
        ["paper", "--out", " "],
        ["demo", "--out", ""],
        ["paper", "--config", ""],
        ["replay", "log.npz", "--html", ""],
        ["sweep", "aac-stability", "--out", ""],
        ["compare", "--scenario", "fr5-experiment", "--update-readme", ""],
    ],
)
def test_an_empty_path_is_refused_not_read_as_the_working_folder(argv, capsys, tmp_path):
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2
    assert len(err) == 1 and "is empty: expected a path" in err[0] and argv[-2] in err[0], err


def test_a_broken_matplotlib_backend_is_refused_before_running(tmp_path):
    env = {**os.environ, "MPLBACKEND": "no-such-backend"}
    argv = ["paper", "--set", "sim.duration=0.6", "--out", str(tmp_path / "out")]
    done = subprocess.run(
        [sys.executable, "-m", "fr5_admittance", *argv], env=env, capture_output=True, text=True
    )
    err = done.stderr.strip().splitlines()
    assert done.returncode == 2 and done.stdout == "", done
    assert len(err) == 1 and "MPLBACKEND='no-such-backend'" in err[0] and "agg" in err[0], err
    assert not (tmp_path / "out").exists()


def _real_log(tmp_path):
    from fr5_admittance.commands.polish import run_polish

    summary = run_polish("fr5-experiment", tuple(SHORT), tmp_path / "runs", quiet=True)
    return summary["files"]["log_npz"]


@pytest.fixture(scope="module")
def real_log(tmp_path_factory):
    return _real_log(tmp_path_factory.mktemp("log"))


@pytest.mark.parametrize(
    ("key", "needles"),
    [
        ("npz_text", ["text.npz", "cannot be read"]),
        ("npz_folder", ["folder.npz", "directory"]),
        ("npz_bare", ["bare.npz", "no scenario settings"]),
        ("npz_shapes", ["shapes.npz", "no scenario settings"]),
    ],
)
def test_replay_of_a_file_that_is_not_a_log(files, key, needles, capsys, tmp_path):
    _refused(["replay", str(files[key])], capsys, tmp_path, *needles)


@pytest.mark.parametrize("name", ["array.npy", "array.npz"])
def test_replay_of_a_saved_numpy_array_is_refused_not_a_traceback(name, capsys, tmp_path):
    # np.load reads a .npy (whatever its name) as one array, not an archive
    path = tmp_path / name
    with path.open("wb") as handle:
        np.save(handle, np.arange(3.0))
    line = _refused(["replay", str(path)], capsys, tmp_path, name, "not an .npz archive")
    assert "pickle" not in line


def test_replay_of_text_does_not_talk_of_pickled_data(files, capsys, tmp_path):
    line = _refused(["replay", str(files["plain"])], capsys, tmp_path, "not an .npz archive")
    assert "pickle" not in line


def test_replay_of_a_missing_log_names_the_path_given(capsys, tmp_path):
    _refused(["replay", "no/such/run"], capsys, tmp_path, "'no/such/run'", "does not exist")


@pytest.mark.parametrize("cut", [0.5, 0.9, 0.999])
def test_replay_of_a_truncated_log(real_log, cut, capsys, tmp_path):
    data = open(real_log, "rb").read()
    broken = tmp_path / "cut.npz"
    broken.write_bytes(data[: int(cut * len(data))])
    _refused(["replay", str(broken)], capsys, tmp_path, "cut.npz")


def test_replay_of_a_log_with_a_damaged_channel(real_log, capsys, tmp_path):
    broken = tmp_path / "damaged.npz"
    with np.load(real_log) as archive:
        channels = {k: archive[k] for k in archive.files}
    channels["q"] = channels["q"][:-5]  # fewer rows than the others
    np.savez(broken, **channels)
    _refused(["replay", str(broken)], capsys, tmp_path, "damaged.npz", "'q'")


@pytest.mark.parametrize("where", ["folder", "/proc/x/r.html"])
def test_replay_into_a_path_that_cannot_be_written(real_log, where, capsys, tmp_path):
    target = tmp_path if where == "folder" else where
    _refused(["replay", real_log, "--html", str(target)], capsys, tmp_path, "--html")


def test_an_unknown_fault_name_is_refused(capsys, tmp_path):
    _refused(["faults", "--fault", "meteor"], capsys, tmp_path, "meteor", "surface_5mm_higher")


def test_a_setting_with_no_effect_is_warned_about_and_the_run_goes_on(capsys, tmp_path):
    argv = _polish("td.r0=3", "path.width=0.2") + ["--controller", "AC", "--json"]
    code = main([*argv, "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 0
    assert any("td.r0=3.0 has no effect" in line and "'AC' has no TD" in line for line in err)
    assert any("path.width=0.2 has no effect" in line for line in err)


@pytest.mark.parametrize(
    "argv",
    [
        ["polish", "--scenario", "{binary}"],
        ["polish", "--scenario", "fr5-experiment", "--set", "sim.seed=-1"],
        ["replay", "{npz_text}"],
        ["paper", "--set", "sim.duration=1e7"],
    ],
)
def test_no_traceback_reaches_the_terminal(argv, files, tmp_path):
    argv = [a.format(**{k: str(v) for k, v in files.items()}) for a in argv]
    process = subprocess.run(
        [sys.executable, "-m", "fr5_admittance", *argv, "--out", str(tmp_path / "out")]
        if argv[0] != "replay"
        else [sys.executable, "-m", "fr5_admittance", *argv],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert process.returncode == 2
    assert "Traceback" not in process.stderr
    assert process.stderr.count("\n") == 1 and process.stderr.startswith("error: ")


def test_a_truncated_zip_member_is_a_clear_error(real_log, capsys, tmp_path):
    broken = tmp_path / "member.npz"
    with zipfile.ZipFile(real_log) as source, zipfile.ZipFile(broken, "w") as target:
        for info in source.infolist():
            data = source.read(info)
            target.writestr(info, data[: len(data) // 3] if info.filename == "t.npy" else data)
    _refused(["replay", str(broken)], capsys, tmp_path, "member.npz")


@pytest.mark.parametrize(
    ("argv", "block"),
    [
        (["paper", "--set", "sim.duration=0.5", "--set", "sim.steady_window=0.2"], "paper"),
        (["experiment"], "paper-experiment"),
        (["table"], "arm-table"),
        (["compare", "--scenario", "paper-plane"], "league-paper-plane"),
        (["validate"], "validate-table"),
        (["settings"], "settings"),
    ],
)
@pytest.mark.parametrize("readme", ["missing", "no_block"])
def test_an_update_readme_that_cannot_be_updated_is_refused_before_running(
    argv, block, readme, capsys, tmp_path
):
    # the runs (and paper's --figure) used to go ahead and be lost when the README failed
    path = tmp_path / "README.md"
    if readme == "no_block":
        path.write_text("# a README without the block\n")
    figure = tmp_path / "fig.png"
    extra = ["--figure", str(figure)] if argv[0] == "paper" else []
    line = _refused(
        [*argv, "--update-readme", str(path), *extra],
        capsys,
        tmp_path,
        str(path),
        f"<!-- {block}:start -->",
    )
    assert ("cannot be read" if readme == "missing" else "exactly one") in line
    assert not figure.exists()
    if readme == "no_block":
        assert path.read_text() == "# a README without the block\n"
