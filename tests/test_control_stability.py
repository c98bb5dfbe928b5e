"""Stability of the sampled AAC loop: eq. 22, Routh, the exact discrete bound, and simulation."""

import numpy as np
import pytest

from fr5_admittance.control import (
    AdaptiveAdmittanceController,
    StabilityReport,
    check_stability,
    discrete_loop_matrices,
    discrete_spectral_radius,
    max_stable_sigma,
    paper_sigma_bound,
    routh_ki_bound,
)
from fr5_admittance.errors import InvalidParameter, UnstableSettings

M, B, DT = 1.0, 125.0, 1e-3  # paper's simulation admittance at a 1 kHz loop
K_E_RANGE = (5800.0, 6200.0)  # the paper's k_e = 6000 + 200 sin(pi t/4) [N/m]
F_D = 50.0  # [N]


def _force_error(sigma: float, seconds: float, k_e: float = 6000.0) -> np.ndarray:
    """|F - F_d| [N] of the AAC against a linear spring (tool stays in contact)."""
    c = AdaptiveAdmittanceController(M, B, DT, sigma=0.01)
    # The constructor refuses sigma at or past the Routh bound, which is what these tests
    # justify; set it afterwards to simulate such settings anyway.
    c.sigma = sigma
    x_e = 0.0
    errors = np.empty(int(round(seconds / DT)))
    for i in range(errors.size):
        f = k_e * (x_e - c.e)
        errors[i] = abs(f - F_D)
        c.step(F_D, f)
    return errors


def test_paper_and_routh_bounds_for_the_paper_setting():
    assert paper_sigma_bound(M, B, DT) == pytest.approx(0.1111, abs=1e-4)
    assert routh_ki_bound(M, B) * DT == pytest.approx(0.125)


def test_exact_bound_lies_above_eq22_and_at_the_routh_bound():
    exact = max_stable_sigma(M, B, DT, *K_E_RANGE)
    assert paper_sigma_bound(M, B, DT) < 0.120 < exact
    # For this integration scheme the sampled bound coincides with dt*b/m.
    assert exact == pytest.approx(routh_ki_bound(M, B) * DT, rel=1e-6)


@pytest.mark.parametrize(("m", "b", "dt"), [(5.0, 50.0, 0.008), (1.0, 125.0, 1e-4)])
def test_exact_bound_for_other_settings(m, b, dt):
    exact = max_stable_sigma(m, b, dt, 1000.0, 10000.0)
    assert exact == pytest.approx(dt * b / m, rel=1e-6)
    assert exact > paper_sigma_bound(m, b, dt)


def test_report_for_the_notes_numbers():
    inside = check_stability(M, B, DT, 0.120, *K_E_RANGE)
    outside = check_stability(M, B, DT, 0.126, *K_E_RANGE)
    assert isinstance(inside, StabilityReport)
    assert inside.stable and inside.spectral_radius < 1.0
    assert not outside.stable and outside.spectral_radius > 1.0
    assert inside.ki == pytest.approx(120.0)
    assert inside.paper_bound == pytest.approx(paper_sigma_bound(M, B, DT))
    assert inside.routh_sigma_bound == pytest.approx(0.125)
    assert inside.exact_sigma_bound == pytest.approx(0.125, rel=1e-6)
    assert K_E_RANGE[0] <= inside.worst_k_e <= K_E_RANGE[1]
    assert "0.12" in inside.message and "stable" in inside.message
    assert "UNSTABLE" in outside.message
    inside.raise_if_unstable()
    with pytest.raises(UnstableSettings):
        outside.raise_if_unstable()


def test_simulation_just_inside_the_exact_bound_converges():
    exact = max_stable_sigma(M, B, DT, *K_E_RANGE)
    errors = _force_error(0.96 * exact, 20.0)
    assert errors[-1000:].max() < 1e-3
    assert check_stability(M, B, DT, 0.96 * exact, *K_E_RANGE).stable


def test_simulation_just_outside_the_exact_bound_diverges():
    exact = max_stable_sigma(M, B, DT, *K_E_RANGE)
    errors = _force_error(1.02 * exact, 20.0)
    assert errors[-1000:].max() > 10.0 * errors[:1000].max()


def test_notes_claim_sigma_0_120_stable_and_0_125_not():
    assert _force_error(0.120, 20.0)[-1000:].max() < 1e-3
    at_bound = _force_error(0.125, 20.0)
    # Marginal: the oscillation neither decays nor lets the error settle.
    assert at_bound[-1000:].max() > 0.5 * at_bound[1000:2000].max()


def _simulate_states(sigma, k, k_e, x_e, ticks):
    """States [e, e_dot, phi, F_d - F] of the controller after each tick against a spring."""
    c = AdaptiveAdmittanceController(M, B, DT, sigma=0.01, k=k)
    c.sigma = sigma  # sigma = 0 (pure AC) is refused by the constructor
    states = []
    for _ in range(ticks):
        f = k_e * (x_e - c.e)
        c.step(F_D, f)
        states.append([c.e, c.e_dot, c.phi, F_D - f])
    return np.array(states)


# Per-state tolerance: F_d - F cancels two ~50 N numbers, so it is only good to ~1e-12 N.
_ATOL = np.array([1e-15, 1e-15, 1e-15, 1e-11])


def _assert_close(actual, expected, rtol, atol):
    excess = np.abs(actual - expected) - (atol + rtol * np.abs(expected))
    assert np.all(excess <= 0.0), f"{actual} != {expected}"


@pytest.mark.parametrize(("sigma", "k"), [(0.05, 0.0), (0.002, 300.0), (0.0, 0.0)])
def test_one_tick_is_the_affine_map(sigma, k):
    k_e, x_e = 6000.0, 0.004
    A, Bu = discrete_loop_matrices(M, B, DT, sigma, k_e, k)
    states = _simulate_states(sigma, k, k_e, x_e, 400)
    predicted = np.zeros(4)
    for state in states:
        predicted = A @ predicted + Bu @ np.array([F_D, x_e])
        _assert_close(state, predicted, 1e-9, _ATOL)


@pytest.mark.parametrize(("sigma", "k"), [(0.05, 0.0), (0.1, 0.0), (0.002, 300.0)])
def test_deviation_from_the_fixed_point_follows_matrix_powers(sigma, k):
    k_e, x_e = 6000.0, 0.004
    A, Bu = discrete_loop_matrices(M, B, DT, sigma, k_e, k)
    fixed = np.linalg.solve(np.eye(4) - A, Bu @ np.array([F_D, x_e]))
    states = _simulate_states(sigma, k, k_e, x_e, 600)
    for n in (1, 10, 100, 599):
        expected = fixed + np.linalg.matrix_power(A, n + 1) @ (np.zeros(4) - fixed)
        _assert_close(states[n], expected, 1e-8, 10.0 * _ATOL)
    # The fixed point is the force setpoint reached with zero rate.
    assert k_e * (x_e - fixed[0]) == pytest.approx(F_D)
    assert fixed[3] == pytest.approx(0.0, abs=1e-9)


def test_spectral_radius_tracks_the_bound_for_any_stiffness():
    for k_e in (100.0, 6000.0, 1e5):
        assert discrete_spectral_radius(M, B, DT, 0.124, k_e) < 1.0
        assert discrete_spectral_radius(M, B, DT, 0.126, k_e) > 1.0


def test_max_stable_sigma_raises_when_even_ac_is_unstable():
    with pytest.raises(UnstableSettings) as info:
        max_stable_sigma(M, B, 0.05, 1e5, 2e5)
    assert "k_e" in str(info.value)


def test_check_stability_rejects_bad_ranges():
    with pytest.raises(InvalidParameter) as info:
        check_stability(M, B, DT, 0.01, 6000.0, 5000.0)
    assert info.value.name == "k_e_max"
    with pytest.raises(InvalidParameter) as info:
        check_stability(M, B, DT, -0.01, 5000.0, 6000.0)
    assert info.value.name == "sigma"


@pytest.mark.parametrize("sigma", [0.0, -0.001, 0.125, 0.2])
def test_controller_rejects_sigma_outside_the_routh_range(sigma):
    with pytest.raises(InvalidParameter) as info:
        AdaptiveAdmittanceController(M, B, DT, sigma=sigma)
    assert info.value.name == "sigma"
    assert repr(sigma) in str(info.value)
    assert "0.125" in str(info.value) or "> 0" in str(info.value)


@pytest.mark.parametrize("ki", [0.0, 125.0, 500.0])
def test_controller_rejects_ki_outside_the_routh_range(ki):
    with pytest.raises(InvalidParameter) as info:
        AdaptiveAdmittanceController(M, B, DT, ki=ki)
    assert info.value.name == "ki"


def test_controller_needs_exactly_one_gain():
    with pytest.raises(InvalidParameter):
        AdaptiveAdmittanceController(M, B, DT)
    with pytest.raises(InvalidParameter):
        AdaptiveAdmittanceController(M, B, DT, sigma=0.002, ki=2.0)
