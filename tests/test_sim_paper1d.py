import math

import numpy as np
import pytest

from fr5_admittance.analysis import force_metrics
from fr5_admittance.control import make_controller
from fr5_admittance.errors import InvalidParameter, UnstableSettings
from fr5_admittance.sim.paper1d import (
    CONTROLLERS,
    SURFACES,
    Servo,
    Stiffness,
    Surface,
    check_settings,
    prepare,
    run,
    simulate,
)

DT = 1e-4
F_D = 50.0
PAPER = dict(m=1.0, b=125.0, dt=DT, sigma=0.002, r0=500.0)


def ac(dt=DT):
    return make_controller("AC", m=1.0, b=125.0, dt=dt)


def test_surfaces_follow_their_formulas():
    t = np.array([0.0, 0.5, 1.0, 1.5])
    assert np.array_equal(Surface("plane").position(t), np.zeros(4))
    assert np.allclose(Surface("slope", slope_rate=0.01).position(t), 0.01 * t)
    sine = Surface("sine", sine_amplitude=0.01, sine_period=2.0).position(t)
    assert np.allclose(sine, [0.0, 0.01, 0.0, -0.01], atol=1e-15)


def test_default_stiffness_is_the_papers():
    k = Stiffness()
    # k_e = 6000 + 200 sin(pi t / 4): 6200 at t = 2 s, 5800 at t = 6 s
    assert k(np.array([0.0, 2.0, 6.0])) == pytest.approx([6000.0, 6200.0, 5800.0])
    assert k.bounds == (5800.0, 6200.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: Surface("cube"),
        lambda: Surface("sine", sine_period=0.0),
        lambda: Stiffness(mean=100.0, amplitude=100.0),
        lambda: Stiffness(mean=-1.0),
        lambda: Servo(tau=-0.1),
        lambda: Servo(delay_ticks=1.5),
    ],
)
def test_bad_models_are_rejected(make):
    with pytest.raises(InvalidParameter):
        make()


def test_contact_is_a_unilateral_spring_and_the_run_starts_at_rest_touching():
    r = simulate(ac(), f_desired=F_D, duration=0.5, surface=Surface("sine"))
    assert r.x[0] == 0.0 and r.x_e[0] == 0.0 and r.force[0] == 0.0
    expected = r.k_e * np.maximum(0.0, r.x_e - r.x)
    assert np.array_equal(r.force, expected)
    assert r.t.size == 5000 and r.t[1] == pytest.approx(DT)
    assert np.array_equal(r.desired, np.full(r.t.size, F_D))


def test_ideal_servo_puts_the_tool_at_the_last_command():
    r = simulate(ac(), f_desired=F_D, duration=0.1)
    assert np.array_equal(r.x[1:], r.e[:-1])


def test_transport_delay_shifts_the_command_by_whole_ticks():
    r = simulate(ac(), f_desired=F_D, duration=0.1, servo=Servo(delay_ticks=3))
    assert np.array_equal(r.x[4:], r.e[:-4])
    assert np.array_equal(r.x[:4], np.zeros(4))


def test_first_order_lag_is_the_exact_discretisation():
    tau = 0.005
    r = simulate(ac(), f_desired=F_D, duration=0.1, servo=Servo(tau=tau))
    alpha = 1.0 - math.exp(-DT / tau)
    assert np.allclose(r.x[1:], r.x[:-1] + alpha * (r.e[:-1] - r.x[:-1]), rtol=0, atol=1e-15)


def test_initial_gap_approaches_from_free_space():
    gap = 0.002
    r = simulate(ac(), f_desired=F_D, duration=0.5, initial_gap=gap)
    assert r.x[0] == gap
    touching = np.flatnonzero(r.force > 0.0)
    assert touching.size > 0
    first = touching[0]
    # free flight until the tool has covered the gap, then pressing
    assert first > 0 and np.all(r.force[:first] == 0.0)
    assert r.x[first] < 0.0 <= r.x[first - 1]


def test_the_same_controller_object_gives_the_same_run_twice():
    controller = make_controller("TD+AAC", m=1.0, b=125.0, dt=DT, sigma=0.002, r0=500.0)
    a = simulate(controller, f_desired=F_D, duration=0.3, surface=Surface("slope"))
    b = simulate(controller, f_desired=F_D, duration=0.3, surface=Surface("slope"))
    assert np.array_equal(a.force, b.force)


def test_td_shapes_the_setpoint_and_plain_controllers_use_the_raw_one():
    shaped = run("TD+AAC", f_desired=F_D, duration=0.3, **PAPER)
    assert shaped.setpoint[0] < 1.0 and np.all(np.diff(shaped.setpoint) >= 0.0)
    plain = run("AAC", f_desired=F_D, duration=0.3, **PAPER)
    assert np.array_equal(plain.setpoint, plain.desired)


def test_ac_on_the_slope_lags_by_b_times_v():
    # m e'' + b e' = F - F_d with the surface rising at v: steady F - F_d = b*v (= 1.25 N)
    r = run("AC", f_desired=F_D, duration=3.0, surface=Surface("slope", slope_rate=0.01), **PAPER)
    late = r.t > 2.0
    assert np.mean(r.force[late] - F_D) == pytest.approx(125.0 * 0.01, rel=0.03)


@pytest.mark.parametrize("surface", SURFACES)
def test_contact_peaks_aac_above_ac_and_td_aac_below_aac(surface):
    peaks = {
        kind: np.max(
            run(kind, f_desired=F_D, duration=1.0, surface=Surface(surface), **PAPER).force
        )
        for kind in CONTROLLERS
    }
    assert peaks["AAC"] > peaks["AC"]
    assert peaks["TD+AAC"] < peaks["AAC"]
    assert peaks["TD+AAC"] < F_D + 1.0  # r0 = 500 N/s^2 keeps the overshoot within ~1 N


# m = 0.005 kg with b = 125 N s/m at 0.1 ms: b*dt/m = 2.5, outside semi-implicit Euler's range.
UNSTABLE = dict(PAPER, m=0.005)


def test_unstable_settings_are_rejected_before_running():
    with pytest.raises(UnstableSettings, match="unstable.*allow_unstable"):
        prepare("AC", m=0.005, b=125.0, dt=DT)
    with pytest.raises(UnstableSettings):
        run("AAC", f_desired=F_D, duration=1.0, **UNSTABLE)


def test_stable_settings_pass_the_check():
    report = check_settings("AAC", m=1.0, b=125.0, dt=DT, sigma=0.002, stiffness=Stiffness())
    assert report.stable
    assert report.ki == pytest.approx(20.0)


def test_allow_unstable_runs_and_shows_the_divergence():
    r = run("AAC", f_desired=F_D, duration=1.0, allow_unstable=True, **UNSTABLE)
    assert r.stability is not None and not r.stability.stable
    assert r.diverged_at is not None and r.diverged_at < 1.0
    assert r.t.size == r.force.size == r.e.size < 10_000
    assert r.t[-1] == r.diverged_at
    assert abs(r.e[-1]) > 1.0  # past DIVERGENCE_DISTANCE
    assert np.all(np.isfinite(r.force))


def test_a_stable_run_does_not_diverge():
    r = run("TD+AAC", f_desired=F_D, duration=2.0, surface=Surface("sine"), **PAPER)
    assert r.diverged_at is None
    m = force_metrics(r.t, r.force, F_D, steady_window=0.5)
    assert m.peak < 2 * F_D


def test_bad_run_arguments_name_the_setting():
    with pytest.raises(InvalidParameter, match="setpoint.force"):
        simulate(ac(), f_desired=0.0, duration=1.0)
    with pytest.raises(InvalidParameter, match="sim.duration"):
        simulate(ac(), f_desired=F_D, duration=DT)
    with pytest.raises(InvalidParameter, match="sim.initial_gap"):
        simulate(ac(), f_desired=F_D, duration=1.0, initial_gap=-1.0)
    with pytest.raises(InvalidParameter, match="controller"):
        prepare("PID", m=1.0, b=125.0, dt=DT)
