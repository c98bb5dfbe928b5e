"""The paper's 1-D loop on the arm's own surfaces, stiffness, servo and sensor models."""

import math

import numpy as np
import pytest

from fr5_admittance.analysis import force_metrics
from fr5_admittance.control import make_controller
from fr5_admittance.control.registry import check_controller
from fr5_admittance.errors import InvalidParameter, UnstableSettings
from fr5_admittance.paper import CONTROLLERS, SURFACES, paper_surface, simulate
from fr5_admittance.paper.loop import surface_position
from fr5_admittance.sim.sensor import ForceTorqueSensor
from fr5_admittance.sim.servo import JointServo
from fr5_admittance.world import PaperStiffness

DT = 1e-4
F_D = 50.0
PAPER = dict(m=1.0, b=125.0, dt=DT, sigma=0.002, r0=500.0)


def ac(dt=DT):
    return make_controller("AC", m=1.0, b=125.0, dt=dt)


def controller(kind, **options):
    args = dict(PAPER, **options)
    if kind == "AC":
        args.pop("sigma")
    if not kind.startswith("TD+"):
        args.pop("r0")
    return make_controller(kind, **args)


def test_surfaces_are_the_arms_in_time():
    t = np.array([0.0, 0.5, 1.0, 1.5])
    assert np.array_equal(surface_position(paper_surface("plane"), t), np.zeros(4))
    assert np.allclose(surface_position(paper_surface("slope", slope_rate=0.01), t), 0.01 * t)
    sine = surface_position(paper_surface("sine", sine_amplitude=0.01, sine_period=2.0), t)
    assert np.allclose(sine, [0.0, 0.01, 0.0, -0.01], atol=1e-15)


def test_default_stiffness_is_the_papers():
    k = PaperStiffness()
    # k_e = 6000 + 200 sin(pi t / 4): 6200 at t = 2 s, 5800 at t = 6 s
    assert [k(t) for t in (0.0, 2.0, 6.0)] == pytest.approx([6000.0, 6200.0, 5800.0])
    assert k.bounds == (5800.0, 6200.0)


@pytest.mark.parametrize(
    "make",
    [
        lambda: paper_surface("cube"),
        lambda: paper_surface("sine", sine_period=0.0),
        lambda: PaperStiffness(100.0, 200.0),
        lambda: PaperStiffness(-1.0),
        lambda: JointServo(DT, 0.0, "lag", -0.1),
        lambda: JointServo(DT, 0.0, delay_ticks=1.5),
    ],
)
def test_bad_models_are_rejected(make):
    with pytest.raises(InvalidParameter):
        make()


def test_contact_is_a_unilateral_spring_and_the_run_starts_at_rest_touching():
    r = simulate(ac(), f_desired=F_D, duration=0.5, surface=paper_surface("sine"))
    assert r.x[0] == 0.0 and r.x_e[0] == 0.0 and r.force[0] == 0.0
    expected = r.k_e * np.maximum(0.0, r.x_e - r.x)
    assert np.array_equal(r.force, expected)
    assert np.array_equal(r.measured, r.force)  # no sensor model: exact readings
    assert r.t.size == 5000 and r.t[1] == pytest.approx(DT)
    assert np.array_equal(r.desired, np.full(r.t.size, F_D))


def test_ideal_servo_puts_the_tool_at_the_last_command():
    r = simulate(ac(), f_desired=F_D, duration=0.1)
    assert np.array_equal(r.x[1:], r.e[:-1])


def test_transport_delay_shifts_the_command_by_whole_ticks():
    servo = JointServo(DT, 0.0, delay_ticks=3)
    r = simulate(ac(), f_desired=F_D, duration=0.1, servo=servo)
    assert np.array_equal(r.x[4:], r.e[:-4])
    assert np.array_equal(r.x[:4], np.zeros(4))


def test_first_order_lag_is_the_exact_discretisation():
    tau = 0.005
    r = simulate(ac(), f_desired=F_D, duration=0.1, servo=JointServo(DT, 0.0, "lag", tau))
    alpha = 1.0 - math.exp(-DT / tau)
    assert np.allclose(r.x[1:], r.x[:-1] + alpha * (r.e[:-1] - r.x[:-1]), rtol=0, atol=1e-15)


def test_a_sensor_model_feeds_the_controller_and_the_truth_is_kept():
    sensor = ForceTorqueSensor(DT, noise_std_force=0.5, seed=3)
    r = simulate(ac(), f_desired=F_D, duration=0.2, sensor=sensor)
    assert not np.array_equal(r.measured, r.force)
    assert np.std(r.measured[100:] - r.force[100:]) == pytest.approx(0.5, rel=0.2)


def test_contact_damping_opposes_the_closing_speed():
    plain = simulate(ac(), f_desired=F_D, duration=0.05)
    damped = simulate(ac(), f_desired=F_D, duration=0.05, damping=200.0)
    approaching = np.diff(plain.x) < 0.0  # the tool moves into the part at the start
    assert approaching[:20].all()
    assert damped.force[5] > plain.force[5]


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
    shaped = controller("TD+AAC")
    a = simulate(shaped, f_desired=F_D, duration=0.3, surface=paper_surface("slope"))
    b = simulate(shaped, f_desired=F_D, duration=0.3, surface=paper_surface("slope"))
    assert np.array_equal(a.force, b.force)


def test_td_shapes_the_setpoint_and_plain_controllers_use_the_raw_one():
    shaped = simulate(controller("TD+AAC"), f_desired=F_D, duration=0.3)
    assert shaped.setpoint[0] < 1.0 and np.all(np.diff(shaped.setpoint) >= 0.0)
    plain = simulate(controller("AAC"), f_desired=F_D, duration=0.3)
    assert np.array_equal(plain.setpoint, plain.desired)


def test_ac_on_the_slope_lags_by_b_times_v():
    # m e'' + b e' = F - F_d with the surface rising at v: steady F - F_d = b*v (= 1.25 N)
    slope = paper_surface("slope", slope_rate=0.01)
    r = simulate(controller("AC"), f_desired=F_D, duration=3.0, surface=slope)
    late = r.t > 2.0
    assert np.mean(r.force[late] - F_D) == pytest.approx(125.0 * 0.01, rel=0.03)


@pytest.mark.parametrize("surface", SURFACES)
def test_contact_peaks_aac_above_ac_and_td_aac_below_aac(surface):
    peaks = {
        kind: np.max(
            simulate(
                controller(kind), f_desired=F_D, duration=1.0, surface=paper_surface(surface)
            ).force
        )
        for kind in CONTROLLERS
    }
    assert peaks["AAC"] > peaks["AC"]
    assert peaks["TD+AAC"] < peaks["AAC"]
    assert peaks["TD+AAC"] < F_D + 1.0  # r0 = 500 N/s^2 keeps the overshoot within ~1 N


SETTINGS = {
    "controller.m": 1.0,
    "controller.b": 125.0,
    "controller.k": 0.0,
    "controller.sigma": 0.002,
    "controller.ki": 0.0,
}


def test_an_unstable_loop_is_rejected_naming_the_setting_at_fault():
    unstable = dict(SETTINGS, **{"controller.m": 0.005})  # b*dt/m = 2.5: outside Euler's range
    with pytest.raises(UnstableSettings, match="controller.m = 0.005 kg is too small"):
        check_controller("AAC", unstable, DT, PaperStiffness().bounds, ["controller.m"])
    assert check_controller("TD+AAC", SETTINGS, DT, PaperStiffness().bounds)


def test_an_unstable_loop_diverges_and_the_run_says_when():
    r = simulate(controller("AAC", m=0.005), f_desired=F_D, duration=1.0)
    assert r.diverged_at is not None and r.diverged_at < 1.0
    assert r.t.size == r.force.size == r.e.size < 10_000
    assert r.t[-1] == r.diverged_at
    assert abs(r.e[-1]) > 1.0  # past DIVERGENCE_DISTANCE
    assert np.all(np.isfinite(r.force))


def test_a_stable_run_does_not_diverge():
    r = simulate(controller("TD+AAC"), f_desired=F_D, duration=2.0, surface=paper_surface("sine"))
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
    with pytest.raises(InvalidParameter, match="controller.kind"):
        make_controller("PID", m=1.0, b=125.0, dt=DT)
