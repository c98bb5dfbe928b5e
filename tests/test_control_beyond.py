"""The controllers beyond the paper: AVIC, VSAAC, IAC, SPAC and the ILC wrapper.

Each: outputs are finite for any finite input, rest gives no motion, it composes with the TD
and the wrapper, and its stability check rejects settings that diverge in simulation (the
1-D loop of ``_loop1d`` with the arm's servo and sensor models and the stack's estimator)
and accepts ones that converge.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _loop1d import diverged, run_1d
from fr5_admittance.control.controller import uses_estimate
from fr5_admittance.control.registry import build_controller, check_controller, parse_kind
from fr5_admittance.errors import ConfigError, UnstableSettings
from fr5_admittance.estimation import ContactEstimate
from fr5_admittance.runs import load_scenario

NEW = ("AVIC", "VSAAC", "IAC", "SPAC")
KINDS = NEW + tuple("TD+" + k for k in NEW) + ("IAC+ILC", "TD+SPAC+ILC", "TD+AAC+ILC")
DT = 0.008


def _config(kind: str, **overrides):
    return load_scenario("fr5-experiment", kind, overrides)


def _controller(kind: str, **overrides):
    config = _config(kind, **overrides)
    return build_controller(kind, config, config["sim.dt"])


def _estimate(position=0.0, force=10.0, k=6000.0, surface=None, rate=0.0, contact=True, arc=0.01):
    surface = position + force / k if surface is None else surface
    return ContactEstimate(
        0.0, position, force, contact, k, k, surface, rate, 0.0, (0.0, 0.0, 1.0), 0.0, arc, 0, 1
    )


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=40, deadline=None)
@given(
    forces=st.lists(st.tuples(finite, finite), min_size=1, max_size=30),
    k=st.floats(1e2, 1e7),
    rate=st.floats(-0.1, 0.1),
    contact=st.booleans(),
)
def test_outputs_are_finite_for_finite_inputs(kind, forces, k, rate, contact):
    controller = _controller(kind)
    for f_desired, f_measured in forces:
        if uses_estimate(controller):
            controller.observe(_estimate(controller.e, f_measured, k, rate=rate, contact=contact))
        e = controller.step(f_desired, f_measured)
        assert math.isfinite(e) and math.isfinite(controller.e_dot)
        controller.realised(e * 0.5)
        assert math.isfinite(controller.e)


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=25, deadline=None)
@given(k=st.floats(1e2, 1e7), ticks=st.integers(1, 200), contact=st.booleans())
def test_rest_gives_no_motion(kind, k, ticks, contact):
    """No set force and none felt: the correction stays exactly where it is (zero)."""
    controller = _controller(kind)
    for _ in range(ticks):
        if uses_estimate(controller):
            controller.observe(_estimate(controller.e, 0.0, k, surface=0.0, contact=contact))
        assert controller.step(0.0, 0.0) == 0.0
    assert controller.e == 0.0 and controller.e_dot == 0.0


@pytest.mark.parametrize("kind", KINDS)
def test_at_the_set_force_on_a_still_part_the_correction_stays(kind):
    """After settling on a still spring (ideal servo, exact sensor), the tool holds still."""
    controller = _controller(kind)
    run = run_1d(controller, seconds=20.0)  # the paper's AAC integral (0.25 1/s) is slow
    assert abs(run["force"][-1] - 10.0) < 1e-3
    assert np.ptp(run["e"][-50:]) < 1e-8


def test_the_new_controllers_are_registered_and_compose():
    for kind in KINDS:
        shaped, name, wrappers = parse_kind(kind)
        controller = _controller(kind)
        assert controller.name == kind
        assert uses_estimate(controller) == (name != "VSAAC" or bool(wrappers))
    with pytest.raises(ConfigError, match="not a registered wrapper"):
        parse_kind("IAC+XYZ")


def _radius_fails(kind: str, seconds: float, **overrides) -> tuple[bool, bool]:
    """(the check refuses, the 1-D simulation diverges) for the fr5-experiment settings."""
    config = _config(kind, **overrides)
    dt = config["sim.dt"]
    try:
        check_controller(kind, config, dt, (6000.0, 6000.0))
        refused = False
    except UnstableSettings:
        refused = True
    controller = build_controller(kind, config, dt)
    run = run_1d(
        controller,
        seconds=seconds,
        servo_delay=config["servo.delay_ticks"],
        servo_tau=config["servo.tau"],
        sensor_cutoff=config["sensor.cutoff_hz"],
    )
    return refused, diverged(run, seconds, dt)


@pytest.mark.parametrize(
    "kind, unstable, stable",
    [
        # the admittance the adaptive laws act through, too light for its damping at 8 ms
        ("AVIC", {"controller.m": 0.05}, {}),
        ("VSAAC", {"controller.m": 0.05}, {}),
        # the force integral too fast for 4 ticks of servo delay
        ("IAC", {"iac.integral_gain": 0.6, "servo.delay_ticks": 4}, {"servo.delay_ticks": 4}),
        # the predicted admittance's loop gain past its sampled bound
        ("SPAC", {"spac.loop_gain": 0.6}, {"servo.delay_ticks": 4}),
        # a wrapper is checked as its inner controller
        ("IAC+ILC", {"iac.integral_gain": 0.6, "servo.delay_ticks": 4}, {}),
    ],
)
def test_the_stability_check_rejects_what_diverges_in_simulation(kind, unstable, stable):
    refused, diverges = _radius_fails(kind, 3.0, **unstable)
    assert refused and diverges
    refused, diverges = _radius_fails(kind, 3.0, **stable)
    assert not refused and not diverges


@pytest.mark.parametrize("kind", ["IAC", "SPAC", "TD+IAC", "TD+SPAC"])
@pytest.mark.parametrize("k", [1e3, 1e4, 1e5])
def test_one_tuning_holds_from_1e3_to_1e5(kind, k):
    """The scheduled controllers reach the set force on any of these springs, delay 2 ticks."""
    controller = _controller(kind)
    run = run_1d(controller, seconds=3.0, k=k, servo_delay=2, servo_tau=0.004, noise=0.0)
    assert not diverged(run, 3.0, DT)
    tail = run["force"][-100:]
    assert np.max(np.abs(tail - 10.0)) < 0.05


@pytest.mark.parametrize("rate", [0.0, 0.02])
@pytest.mark.parametrize("delay", [0, 2, 4])
def test_spac_prediction_through_its_filter_is_exact_for_the_modelled_chain(delay, rate):
    """With the model equal to the plant and the stiffness and the surface's rate right, the
    filtered prediction is the force at the commanded correction, tick by tick (the filter
    only acts on what the model does not explain: noise)."""
    k = 8000.0
    controller = _controller("SPAC", **{"servo.delay_ticks": delay, "sensor.delay_ticks": 1})
    chain = controller.chain
    plant = type(controller.model)(chain)  # the plant's chain: the model's
    seen_surface = type(controller.model)(type(chain)(chain.dt, 0, 0.0, 1, chain.sensor_cutoff_hz))
    surface, force = 0.0, 0.0
    for tick in range(300):
        controller.observe(
            _estimate(controller.e, force, k, surface=surface, rate=rate, contact=tick > 0)
        )
        e_before = controller.e
        controller.step(10.0, force)
        if tick > 2:
            assert controller.predicted == pytest.approx(k * (surface - e_before), abs=1e-9)
        surface += chain.dt * rate
        plant.step(controller.e)
        seen_surface.step(surface)
        force = k * (seen_surface.seen - plant.seen)
