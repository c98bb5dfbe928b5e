"""Online estimation: RLS on the contact, the normal from the F/T reading, and on the arm."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fr5_admittance.control.td import TrackingDifferentiator
from fr5_admittance.errors import ConfigError
from fr5_admittance.estimation import ContactRLS, NormalEstimator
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


#: Not met on the arm's sine (measured with benchmarks/beyond_done_means.py): the stiffness
#: off by up to 14 % and the surface by 1.3 mm from 0.5 s to 1.0 s after contact (27 % and
#: 3.3 mm to the run's end), likely because the real part tilts by up to 17 degrees under the
#: vertical tool while the estimator models the contact along the planned normal only.
SINE_NOT_MET = pytest.param(
    "paper-sine",
    marks=pytest.mark.xfail(strict=True, reason="estimation target not met on the arm's sine"),
)


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("estimating_runs")  # shares _estimating_run's runs
@pytest.mark.parametrize("scenario", ["paper-plane", "paper-slope", SINE_NOT_MET])
def test_arm_estimate_converges_within_half_a_second_of_contact(scenario):
    """Stiffness within 10 % and the surface within 0.2 mm from 0.5 s after the first touch.

    Checked over the following 0.5 s, while the force still varies enough to tell the
    stiffness; later the paper's stiffness keeps changing (6000 +- 200 N/m over 8 s) under a
    force held still, which no estimator can tell from the surface moving (the test below
    says how far that goes).
    """
    k_error, x_error = _errors(scenario, SETTLE, SETTLE + WINDOW)
    assert k_error <= STIFFNESS_TOLERANCE
    assert x_error <= SURFACE_TOLERANCE


@pytest.mark.slow
@pytest.mark.long  # minutes of CPU: `make test-long`
@pytest.mark.xdist_group("estimating_runs")  # shares _estimating_run's runs
@pytest.mark.parametrize("scenario", ["paper-plane", "paper-slope", SINE_NOT_MET])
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
