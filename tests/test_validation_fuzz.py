"""Fuzz the scenario input: wrong keys, types and values never escape as a traceback.

Every generated scenario (a TOML file plus ``--set`` overrides) holds at least one bad entry,
so the CLI must reject it before building a robot: exit code 2, one ``error:`` line.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fr5_admittance.cli import main
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA

SETTINGS = list(POLISH_SCHEMA.settings.values())


@pytest.fixture(scope="module")
def real_log_bytes(tmp_path_factory):
    """The bytes of a real (short) polish log."""
    from fr5_admittance.commands.polish import run_polish

    sets = ('path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3")
    out = tmp_path_factory.mktemp("fuzz-log")
    summary = run_polish("fr5-experiment", sets, out, quiet=True)
    return Path(summary["files"]["log_npz"]).read_bytes()


NUMERIC = [s for s in SETTINGS if s.kind in ("float", "int") and s.check is not None]
CHOICES = [s for s in SETTINGS if s.choices]


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return repr(value)


unknown_key = st.builds(
    lambda s, junk: (s.key + junk, _toml(s.default)),
    st.sampled_from(SETTINGS),
    st.text("abcxyz_", min_size=1, max_size=4),
)
wrong_type = st.builds(
    lambda s, value: (s.key, _toml(value)),
    st.sampled_from([s for s in SETTINGS if s.kind != "str"]),
    st.sampled_from(["text", [1, 2], {"a": 1}]),
) | st.builds(
    lambda s, value: (s.key, _toml(value)),
    st.sampled_from([s for s in SETTINGS if s.kind == "str"]),
    st.sampled_from([1, 2.5, True]),
)


def _rejects(s, value) -> bool:
    try:
        s.check(s.key, value)
    except ValueError:
        return True
    return False


# -1.0 is inside some ranges (a surface offset, a tilt, the force sign): only values outside
# the setting's own stated range count as bad; non-finite numbers are bad everywhere
OUT_OF_RANGE = [
    (s, value)
    for s in NUMERIC
    for value in (-1.0, -1e9, float("nan"), float("inf"), float("-inf"))
    if _rejects(s, value)
]
bad_number = st.sampled_from(OUT_OF_RANGE).map(lambda sv: (sv[0].key, _toml(sv[1])))
bad_choice = st.builds(
    lambda s, value: (s.key, _toml(value)),
    st.sampled_from(CHOICES),
    st.text("abcdefgh", min_size=1, max_size=6),
)
bad = unknown_key | wrong_type | bad_number | bad_choice
good = st.builds(lambda s: (s.key, _toml(s.default)), st.sampled_from(SETTINGS))


@settings(
    max_examples=500,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    in_file=st.lists(good, max_size=3),
    broken=bad,
    broken_in_file=st.booleans(),
    more=st.lists(good | bad, max_size=2),
)
def test_bad_scenarios_exit_2_with_one_message(
    tmp_path, capsys, in_file, broken, broken_in_file, more
):
    entries = [*in_file, broken] if broken_in_file else in_file
    sets = ([] if broken_in_file else [broken]) + more
    lines = [f"{key} = {value}" for key, value in dict(entries).items()]
    # dotted keys in a TOML file are tables; a key repeated with a table clash is bad input too
    path = tmp_path / "fuzz.toml"
    path.write_text("\n".join(lines) + "\n")
    out = Path(tempfile.mkdtemp(dir=tmp_path)) / "out"  # one per example: none sees another's
    argv = ["polish", "--scenario", str(path), "--json", "--out", str(out)]
    for key, value in sets:
        argv += ["--set", f"{key}={value}"]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert captured.out == ""
    assert not out.exists()


# --- file-level faults and contradictory settings ------------------------------------------

SHIPPED = Path(__file__).resolve().parents[1] / "src/fr5_admittance/scenarios/freeform.toml"
SHORT = ['path.kind="line"', "path.length=0.01", "path.dwell=0.3", "sim.steady_window=0.3"]


def _one_error_line(capsys, code):
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert code == 2, captured
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in captured.err
    return err[0]


encoded = st.sampled_from(["utf-16", "utf-32", "latin-1", "cp1252"]).map(
    lambda encoding: SHIPPED.read_text().replace("#", "# Dämpfung ü ").encode(encoding)
)
binary = st.binary(min_size=1, max_size=400).filter(lambda b: _not_utf8(b))
cut = st.integers(1, len(SHIPPED.read_bytes()) - 1).map(lambda n: SHIPPED.read_bytes()[:n])
flipped = st.tuples(st.integers(0, len(SHIPPED.read_bytes()) - 1), st.integers(0x80, 0xFF)).map(
    lambda f: SHIPPED.read_bytes()[: f[0]] + bytes([f[1]]) + SHIPPED.read_bytes()[f[0] + 1 :]
)


def _not_utf8(data: bytes) -> bool:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        return True
    return False


@settings(
    max_examples=80,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(content=encoded | binary | cut | flipped)
def test_scenario_files_of_any_bytes_are_read_or_refused_in_one_line(tmp_path, capsys, content):
    from fr5_admittance.errors import ConfigError

    path = tmp_path / "bytes.toml"
    path.write_bytes(content)
    try:
        POLISH_SCHEMA.load(path)
    except ConfigError:
        pass
    else:  # still a valid scenario (a cut at a line end): nothing to refuse
        return
    code = main(["polish", "--scenario", str(path), "--out", str(tmp_path / "out")])
    line = _one_error_line(capsys, code)
    assert str(path) in line
    assert not (tmp_path / "out").exists()


where = st.sampled_from(["folder", "fifo", "missing", "under_file"])


@settings(
    max_examples=20,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(kind=where, name=st.text("abcdefgh_", min_size=1, max_size=8), command=st.booleans())
def test_paths_that_are_not_files_are_refused(tmp_path, capsys, kind, name, command):
    import os

    target = tmp_path / f"{name}-{kind}.toml"
    if target.exists() or target.is_fifo():
        return
    if kind == "folder":
        target.mkdir()
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "under_file":
        plain = tmp_path / f"{name}.plain"
        plain.write_text("x")
        target = plain / "inside.toml"
    argv = ["polish", "--scenario", str(target)] if command else ["paper", "--config", str(target)]
    code = main([*argv, "--out", str(tmp_path / "out")])
    _one_error_line(capsys, code)


#: Settings that contradict each other, each with the values that make them do so.
CONTRADICTIONS = [
    st.floats(0.01, 10.0).map(lambda f: [f"safety.force_limit={f}"]),
    st.floats(0.1, 10.0).map(lambda r: [f"safety.sensor_range={r}"]),
    st.floats(201.0, 1e4).map(lambda f: [f"setpoint.force={f}"]),
    st.floats(5.0, 9.0).map(lambda c: [f"safety.contact_force={c}"]),
    st.floats(1.0, 1e4).map(lambda w: [f"sim.steady_window={w}"]),
    st.integers(300, 2**62).map(lambda d: [f"sensor.delay_ticks={d}"]),
    st.integers(300, 2**62).map(lambda d: [f"servo.delay_ticks={d}"]),
    st.floats(0.05, 1.0).map(
        lambda s: ['path.kind="raster"', "path.width=0.04", f"path.stepover={s}"]
    ),
    st.floats(1e-12, 1e-3).map(lambda m: [f"controller.m={m}"]),
    st.floats(0.2, 100.0).map(lambda dt: [f"sim.dt={dt}"]),
    st.floats(0.09, 0.99).map(lambda s: [f"controller.sigma={s}"]),  # bound: 0.08
    # 1e5 s of dwell at 8 ms logs ~16 GB (refused over 4 GB); 1e4 s (~1.6 GB) is a run
    st.floats(1e5, 1e9).map(lambda d: [f"path.dwell={d}"]),
    st.integers(-(2**40), -1).map(lambda seed: [f"sim.seed={seed}"]),
    st.just(['servo.kind="lag"', "servo.tau=0"]),
    st.just(['surface.kind="cylinder"', 'surface.deviation="slope"']),
]


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(contradiction=st.one_of(CONTRADICTIONS))
def test_contradictory_settings_are_refused_before_the_run(tmp_path, capsys, contradiction):
    argv = ["polish", "--scenario", "fr5-experiment", "--out", str(tmp_path / "out")]
    for value in [*SHORT, *contradiction]:
        argv += ["--set", value]
    code = main(argv)
    line = _one_error_line(capsys, code)
    key = contradiction[-1].split("=")[0]
    named = {key, "setpoint.force", "sim.seed"}
    assert any(k in line for k in named) or "unstable" in line, line
    assert not (tmp_path / "out").exists()


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_damaged_logs_are_refused_by_replay_in_one_line(tmp_path, capsys, real_log_bytes, data):
    size = len(real_log_bytes)
    damage = data.draw(st.sampled_from(["cut", "flip", "zero"]))
    at = data.draw(st.integers(0, size - 1))
    if damage == "cut":
        content = real_log_bytes[:at]
    elif damage == "flip":
        content = (
            real_log_bytes[:at] + bytes([real_log_bytes[at] ^ 0xFF]) + real_log_bytes[at + 1 :]
        )
    else:
        span = data.draw(st.integers(1, 512))
        content = real_log_bytes[:at] + bytes(span) + real_log_bytes[at + span :]
    path = tmp_path / "damaged.npz"
    path.write_bytes(content)
    html = tmp_path / "replay.html"
    code = main(["replay", str(path), "--html", str(html)])
    if code == 0:  # a flip inside compressed padding can leave the log whole: it replayed
        assert html.is_file()
        capsys.readouterr()
        return
    line = _one_error_line(capsys, code)
    assert "damaged.npz" in line
