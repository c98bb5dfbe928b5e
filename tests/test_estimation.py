"""Online estimation: RLS on the contact, the normal from the F/T reading, and on the arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fr5_admittance.control.td import TrackingDifferentiator
from fr5_admittance.errors import ConfigError
from fr5_admittance.estimation import (
    ContactEstimator,
    ContactRLS,
    NormalEstimator,
    SlopeTracker,
)
from fr5_admittance.runs import load_scenario
from fr5_admittance.sim.scenario import build

#: The criteria of the estimation: within 0.5 s of the first contact, the stiffness within
#: 10 % and the surface's position within 0.2 mm of the truth.
SETTLE = 0.5
STIFFNESS_TOLERANCE = 0.10
SURFACE_TOLERANCE = 2e-4
#: ... checked over this window after SETTLE [s] (see test_arm_estimate_converges).
WINDOW = 0.5


def _ramp(kind: str, rls: ContactRLS, k: float = 6000.0, seconds: float = 2.0):
    """Feed the RLS a TD-shaped press on a plane, a slope or a sine; return (t, k, x_e) rows."""
    td = TrackingDifferentiator(500.0, rls.dt)
    td.reset(0.0, 0.0)
    rows = []
    for i in range(int(seconds / rls.dt)):
        t = i * rls.dt
        surface = {"plane": 0.0, "slope": 0.01 * t}[kind]
        rate = {"plane": 0.0, "slope": 0.01}[kind]
        force = td.step(50.0)
        rls.update(surface - force / k, force, rate=rate)
        rows.append((t, rls.stiffness, rls.surface, surface))
    return np.array(rows)


@pytest.mark.parametrize("kind", ["plane", "slope"])
def test_rls_recovers_stiffness_and_surface_exactly_from_a_press(kind):
    rows = _ramp(kind, ContactRLS(1e-4))
    late = rows[rows[:, 0] > 0.5]
    assert np.max(np.abs(late[:, 1] - 6000.0)) < 1e-3 * 6000.0
    assert np.max(np.abs(late[:, 2] - late[:, 3])) < 5e-6


def test_rls_holds_out_of_contact_and_restarts_the_surface_at_a_touch_down():
    rls = ContactRLS(1e-3)
    _ramp("plane", rls, k=8000.0, seconds=1.0)
    k = rls.stiffness
    assert not rls.update(0.01, 0.0)  # lifted off: no contact, nothing learnt
    assert rls.stiffness == k and not rls.in_contact
    assert rls.update(-0.002, 10.0)  # a touch-down elsewhere: the surface where the force says
    assert rls.surface == pytest.approx(-0.002 + 10.0 / k)
    assert rls.stiffness == k


def test_a_steady_noisy_force_does_not_move_the_stiffness():
    rng = np.random.default_rng(1)
    rls = ContactRLS(0.008)
    _ramp("plane", rls, seconds=3.0)
    k = rls.stiffness
    for _ in range(5000):  # held at the press's end, 50 N, with noise in force and position
        rls.update(
            -50.0 / 6000.0 + 1e-6 * rng.standard_normal(), 50.0 + 0.1 * rng.standard_normal()
        )
    assert rls.stiffness == pytest.approx(k, rel=1e-9)
    assert not rls.excited


def test_the_stiffness_stays_in_its_physical_range_whatever_the_data():
    rng = np.random.default_rng(2)
    rls = ContactRLS(1e-3, stiffness_min=500.0, stiffness_max=2e5)
    for _ in range(3000):
        rls.update(float(rng.normal(0.0, 0.01)), float(rng.uniform(0.5, 500.0)))
        assert 500.0 <= rls.stiffness <= 2e5
        assert math.isfinite(rls.surface) and math.isfinite(rls.surface_rate)


def test_one_noisy_tick_moves_the_stiffness_by_at_most_its_step():
    rls = ContactRLS(1e-3, excitation_force=0.0)
    rls.update(0.0, 1.0)
    before = rls.stiffness
    rls.update(-1e-7, 100.0)  # a huge force for a tiny motion: the data say "infinitely stiff"
    assert rls.stiffness <= 4.0 * before + 1e-9
    rls.update(-2e-7, 1.0)  # and back: "soft"
    assert rls.stiffness >= rls.stiffness_min


def _tilted(angle: float) -> tuple[float, float, float]:
    return (0.0, math.sin(angle), math.cos(angle))


def test_the_normal_is_the_force_direction_without_friction():
    normal = NormalEstimator(1e-3, friction=0.0)
    n = _tilted(math.radians(12.0))
    force = tuple(10.0 * c for c in n)
    for _ in range(500):
        out = normal.update(force, (0.02, 0.0, 0.0), (0.0, 0.0, 1.0))
    cosine = min(1.0, sum(a * b for a, b in zip(out, n, strict=True)))
    assert math.degrees(math.acos(cosine)) < 0.01


def test_friction_is_learnt_in_steady_sliding_and_removed_from_the_normal():
    """A 20 % friction turns the reading by 11 degrees; learnt, the normal is within 0.2."""
    normal = NormalEstimator(1e-3)
    v = (0.03, 0.0, 0.0)  # sliding along x on a flat part
    force = (-0.2 * 10.0, 0.0, 10.0)  # normal +z, friction against the sliding
    assert normal.confidence == 1.0
    out = normal.update(force, v, (0.0, 0.0, 1.0), steady=False)
    assert normal.confidence == 0.0  # sliding, friction unknown: the slope is not to be trusted
    for _ in range(3000):
        out = normal.update(force, v, (0.0, 0.0, 1.0), steady=True)
    assert normal.friction == pytest.approx(0.2, abs=1e-3)
    assert normal.confidence > 0.99
    assert math.degrees(math.acos(out[2])) < 0.2


def test_out_of_contact_the_normal_is_the_planned_one():
    normal = NormalEstimator(1e-3)
    assert normal.update((0.0, 0.01, 0.0), (0.0, 0.0, 0.0), (0.0, 0.6, 0.8)) == (0.0, 0.6, 0.8)
    assert not normal.in_contact


def test_the_stiffness_is_held_once_the_press_has_settled():
    """Learnt while the force moves, held within about a memory of its settling."""
    rls = ContactRLS(1e-3)
    excited = []
    for i in range(2000):  # 0 to 50 N in 0.5 s, then held
        force = min(100.0 * i * 1e-3, 50.0)
        rls.update(-force / 6000.0, max(force, 0.6))
        excited.append(rls.excited)
    assert any(excited[100:500])
    assert not any(excited[1200:])  # 0.7 s after the ramp's end (its spread: 1.3 s later)


def test_a_given_friction_is_held_not_learnt():
    normal = NormalEstimator(1e-3, friction=0.0)
    force = (-0.2 * 10.0, 0.0, 10.0)  # a reading tilted along the sliding, steady
    for _ in range(2000):
        normal.update(force, (0.03, 0.0, 0.0), (0.0, 0.0, 1.0), steady=True)
    assert normal.friction == 0.0 and normal.confidence == 1.0
    assert normal.reading == pytest.approx(tuple(c / math.hypot(2.0, 10.0) for c in force))


def _tracked(tracker, slope_of_t, seconds, slide):
    """Feed ``tracker`` the normals of a slope ``(s_y(t), ds_y/dt(t))``; return the last rows."""
    rows = []
    for i in range(int(seconds / tracker.dt)):
        s, rate = slope_of_t(i * tracker.dt)
        n = (0.0, -s, 1.0)
        size = math.sqrt(1.0 + s * s)
        tracker.update(tuple(c / size for c in n), (0.0, 0.0, 1.0), slide)
        rows.append((tracker.slope[1], tracker.rate[1], s, rate))
    return np.array(rows)


@pytest.mark.parametrize("order", [1, 2])
def test_the_slope_is_tracked_without_lag_on_a_steady_turn(order):
    """A slope turning at a steady rate (or with a steady second derivative) has no lag."""
    tracker = SlopeTracker(1e-3, 0.2, 0.002, 0.17)
    if order == 1:
        rows = _tracked(tracker, lambda t: (0.1 * t, 0.1), 1.0, 1e-4)
    else:
        rows = _tracked(tracker, lambda t: (0.05 * t * t, 0.1 * t), 1.0, 1e-4)
    slope, rate, truth, truth_rate = rows[-1]
    assert slope == pytest.approx(truth, abs=1e-6)
    assert rate == pytest.approx(truth_rate, abs=1e-4)


def test_the_slope_of_a_tool_at_rest_is_averaged_over_the_memory():
    rng = np.random.default_rng(3)
    tracker = SlopeTracker(1e-3, 0.2, 0.002, 0.17)
    rows = _tracked(tracker, lambda t: (0.01 * rng.standard_normal(), 0.0), 2.0, 0.0)
    assert np.std(rows[1000:, 0]) < 0.3 * 0.01  # a reading's noise, much reduced
    tracker.reset()
    assert not tracker.tracking and tracker.slope == (0.0, 0.0, 0.0)


def test_the_estimate_on_a_curved_part_under_a_deep_spring_is_the_truth():
    """The paper's sine under an 8 mm deflection: the tangent plane at the foot turns.

    Exact readings (no noise, no friction) of a tool sliding at 0.1 m/s over a 10 mm, 0.2 m
    wave while pressing 50 N into a 6000 N/m spring: the plane's turn about the foot is up to
    2 mm/s along the planned normal; without it the stiffness comes out 8 % off and the
    surface 0.8 mm (measured), with it 0.1 % and 0.02 mm (the wave's curvature between the
    plane and the surface).
    """
    dt, k, amp, wave, feed = 1e-4, 6000.0, 0.01, 0.2, 0.1
    estimator = ContactEstimator(
        dt, ContactRLS(dt, stiffness_initial=k), NormalEstimator(dt, friction=0.0)
    )
    estimator.reset((0.0, 0.0, 1.0))
    td = TrackingDifferentiator(500.0, dt)
    td.reset(0.0, 0.0)
    w = 2.0 * math.pi / wave
    previous, rows = None, []
    for i in range(int(1.5 / dt)):
        t = i * dt
        pressing = td.step(50.0)
        foot_y = feed * t
        slope = amp * w * math.cos(w * foot_y)
        n = np.array((0.0, -slope, 1.0)) / math.hypot(1.0, slope)
        tip = np.array((0.0, foot_y, amp * math.sin(w * foot_y))) - (pressing / k) * n
        velocity = (0.0, 0.0, 0.0) if previous is None else tuple((tip - previous) / dt)
        previous = tip
        estimate = estimator.update(
            t,
            float(tip[2]),
            pressing * float(n[2]),
            tuple(pressing * n),
            velocity,
            (0.0, 0.0, 1.0),
            (0.0, 0.0, 1.0),
        )
        rows.append((t, estimate.stiffness, estimate.surface, amp * math.sin(w * tip[1])))
    late = np.array(rows)[int(0.5 / dt) :]
    assert np.max(np.abs(late[:, 1] / k - 1.0)) < 0.005
    assert np.max(np.abs(late[:, 2] - late[:, 3])) < 5e-5


def _truth_surface(surface, point, normal) -> float:
    """Where the planned normal line through the planned point meets the real surface [m]."""
    s = 0.0
    for _ in range(12):
        d, nx, ny, nz = surface.distance_normal_xyz(*(point + s * normal).tolist())
        s -= d / (nx * normal[0] + ny * normal[1] + nz * normal[2])
    return s


_ESTIMATING: dict = {}


def _estimating_run(scenario: str):
    """The scenario with TD+AAC and the estimator on (TD+AAC alone does not read it)."""
    if scenario not in _ESTIMATING:
        loop = build(load_scenario(scenario, "TD+AAC", {"estimation.enabled": "on"}))
        loop.run()
        _ESTIMATING[scenario] = loop
    return _ESTIMATING[scenario]


def _errors(scenario: str, start: float, stop: float):
    loop = _estimating_run(scenario)
    log = loop.log.view()
    t, force = log["t"], log["force_tool"]
    first = t[np.flatnonzero(force > 0.5)[0]]
    rows = np.flatnonzero((t >= first + start) & (t <= first + stop))[::25]
    surface = loop.workpiece.actual
    truth = np.array(
        [_truth_surface(surface, log["p_tip_planned"][i], log["n_planned"][i]) for i in rows]
    )
    k_error = np.abs(log["stiffness_est"][rows] / log["stiffness"][rows] - 1.0)
    x_error = np.abs(log["surface_est"][rows] - truth)
    return float(np.max(k_error)), float(np.max(x_error))


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("estimating_runs")  # shares _estimating_run's runs
@pytest.mark.parametrize("scenario", ["paper-plane", "paper-slope", "paper-sine"])
def test_arm_estimate_converges_within_half_a_second_of_contact(scenario):
    """Stiffness within 10 % and the surface within 0.2 mm from 0.5 s after the first touch.

    Checked over the following 0.5 s; later the paper's stiffness keeps changing (6000 +- 200
    N/m over 8 s) under a force held still, which no estimator can tell from the surface
    moving (the test below says how far that goes).
    """
    k_error, x_error = _errors(scenario, SETTLE, SETTLE + WINDOW)
    assert k_error <= STIFFNESS_TOLERANCE
    assert x_error <= SURFACE_TOLERANCE


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("estimating_runs")  # shares _estimating_run's runs
@pytest.mark.parametrize("scenario", ["paper-plane", "paper-slope", "paper-sine"])
def test_arm_estimate_over_the_whole_run_stays_near(scenario):
    """To the run's end: the stiffness within 10 %, the surface within 0.6 mm."""
    k_error, x_error = _errors(scenario, SETTLE, 1e9)
    assert k_error <= STIFFNESS_TOLERANCE
    assert x_error <= 6e-4


SHORT = {"path.kind": "line", "path.length": 0.01, "path.dwell": 0.3, "sim.steady_window": 0.3}


def test_a_controller_that_does_not_read_the_estimate_runs_without_it_and_the_same():
    runs = {}
    for mode in ("auto", "on"):
        loop = build(
            load_scenario("fr5-experiment", "TD+AAC", {**SHORT, "estimation.enabled": mode})
        )
        loop.run()
        runs[mode] = loop.log.view()
    assert np.isnan(runs["auto"]["stiffness_est"]).all()
    assert np.isfinite(runs["on"]["stiffness_est"]).any()
    for channel in ("force_measured", "correction", "q_cmd", "tool_axis"):
        assert np.array_equal(runs["auto"][channel], runs["on"][channel]), channel


def test_estimation_off_is_refused_for_a_controller_that_reads_it():
    with pytest.raises(ConfigError, match="estimation.enabled = 'off'.*'IAC'"):
        build(load_scenario("fr5-experiment", "IAC", {**SHORT, "estimation.enabled": "off"}))


def _ticks_to_learn(rls: ContactRLS, k: float = 1e5) -> int | None:
    """Ticks of a smooth 0.1 mm press (40 ticks) until the stiffness is within 10 % of ``k``."""
    for tick in range(60):
        x = -1e-4 * (1.0 - math.cos(math.pi * min(tick, 40) / 40)) / 2.0
        rls.update(x, k * -x + 0.6)
        if abs(rls.stiffness / k - 1.0) < 0.1:
            return tick
    return None


def test_a_first_contact_on_a_part_much_stiffer_than_its_rating_is_learnt_while_pressing():
    """A 6000 N/m rating on a 1e5 N/m part: learnt before the press ends (tick 40); with the
    uncertainty of a stiffness already learnt it would take past the press's end."""
    first = ContactRLS(0.008, stiffness_initial=6000.0)
    ticks = _ticks_to_learn(first)
    assert ticks is not None and ticks < 30
    assert not first.learnt  # still pressing: the first transient is not over
    taught = ContactRLS(0.008, stiffness_initial=6000.0)
    taught.learnt = True
    assert (_ticks_to_learn(taught) or 60) > 40
