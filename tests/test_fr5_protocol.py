"""The FR5 interface's facts: addresses, ServoJ's three wire forms, error codes in words."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from fr5_admittance.plants.fr5_protocol import (
    DEFAULT_PORT,
    SERVOJ_FORMS,
    deg,
    meaning,
    parse_robot_url,
    rad,
    servoj_args,
    servoj_joints,
)


@pytest.mark.parametrize(
    ("url", "expected"),
    [
        ("fr5://192.168.58.2", ("192.168.58.2", DEFAULT_PORT)),
        ("fr5://127.0.0.1:40123", ("127.0.0.1", 40123)),
        ("fr5://robot-1.lab", ("robot-1.lab", DEFAULT_PORT)),
    ],
)
def test_robot_urls(url, expected):
    assert parse_robot_url(url) == expected


@pytest.mark.parametrize(
    ("url", "says"),
    [
        ("http://192.168.58.2", "fr5://HOST[:PORT]"),
        ("fr5://", "host"),
        ("fr5://a b", "host"),
        ("fr5://10.0.0.1:", "port is empty"),
        ("fr5://10.0.0.1:0", "1..65535"),
        ("fr5://10.0.0.1:70000", "1..65535"),
        ("fr5://10.0.0.1:8x", "1..65535"),
    ],
)
def test_bad_robot_urls_say_what_is_expected(url, says):
    with pytest.raises(ValueError) as error:
        parse_robot_url(url)
    assert says in str(error.value)


joints = st.lists(st.floats(-360.0, 360.0, allow_nan=False), min_size=6, max_size=6)


@given(joints, st.sampled_from(sorted(SERVOJ_FORMS)), st.integers(0, 2**31 - 1))
def test_every_servoj_form_reads_back(q_deg, form, command_id):
    args = servoj_args(form, q_deg, 0.008, command_id)
    assert len(args) == int(form)
    assert servoj_joints(args) == (q_deg, 0.008)


def test_servoj_arguments_the_controller_refuses():
    good = servoj_args("8", [0.0] * 6, 0.008, 1)
    assert servoj_joints(good[:5]) == 3  # no form has 5 arguments
    assert servoj_joints((*good, 0)) == 3
    assert servoj_joints(([0.0] * 5, *good[1:])) == 4  # five joints
    assert servoj_joints((["a"] * 6, *good[1:])) == 4
    assert servoj_joints((good[0], good[1], float("nan"), *good[3:])) == 4
    assert servoj_joints((*good[:-1], 1.5)) == 4  # the id is an integer


def test_degrees_round_trip():
    q = [0.1, -1.2, 2.9, -3.1, 1e-9, 0.0]
    assert rad(deg(q)) == pytest.approx(q, abs=1e-15)
    assert deg([math.pi]) == [180.0]


def test_error_codes_in_words():
    assert "fault" in meaning(14) and "web interface" in meaning(14)
    assert "safety" in meaning(99)
    assert "joint" in meaning(29)
    assert meaning(12345) == "unknown error code 12345"
