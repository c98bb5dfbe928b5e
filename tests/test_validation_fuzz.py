"""Fuzz the scenario input: wrong keys, types and values never escape as a traceback.

Every generated scenario (a TOML file plus ``--set`` overrides) holds at least one bad entry,
so the CLI must reject it before building a robot: exit code 2, one ``error:`` line.
"""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fr5_admittance.cli import main
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA

SETTINGS = list(POLISH_SCHEMA.settings.values())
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
bad_number = st.builds(
    lambda s, value: (s.key, _toml(value)),
    st.sampled_from(NUMERIC),
    st.sampled_from([-1.0, -1e9, float("nan"), float("inf"), float("-inf")]),
)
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
    argv = ["polish", "--scenario", str(path), "--json", "--out", str(tmp_path / "out")]
    for key, value in sets:
        argv += ["--set", f"{key}={value}"]
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert captured.out == ""
    assert not (tmp_path / "out").exists()
