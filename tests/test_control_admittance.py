"""AC, AAC, TD-shaped composition, factory and the anti-windup hook, on a 1-D spring."""

import math

import numpy as np
import pytest

from fr5_admittance.control import (
    AdaptiveAdmittanceController,
    AdmittanceController,
    ForceController,
    SetpointShapedController,
    TrackingDifferentiator,
    make_controller,
)
from fr5_admittance.errors import InvalidParameter

M, B = 1.0, 125.0  # the paper's simulation admittance [kg], [N s/m]
DT = 1e-3  # [s]
K_E = 6000.0  # environment stiffness [N/m]
F_D = 50.0  # [N]
KI = 20.0  # integral gain [1/s]


def _contact(x_e: float, e: float, k_e: float = K_E) -> float:
    """Unilateral spring: force [N] when the tool at e is below the surface at x_e."""
    return k_e * max(0.0, x_e - e)


def _run(controller, seconds, x_e=lambda t: 0.0, f_d=F_D, clamp=None, tell=True):
    """1-D loop starting at rest, touching the surface; returns the force trace [N].

    ``clamp = (low, high)`` limits the correction the robot can realise [m]; with ``tell`` the
    controller hears about it through ``realised``.
    """
    ticks = int(round(seconds / controller.dt))
    force = np.empty(ticks)
    e_robot = controller.e
    for i in range(ticks):
        t = i * controller.dt
        f = _contact(x_e(t), e_robot)
        force[i] = f
        e_robot = controller.step(f_d, f)
        if clamp is not None:
            e_robot = min(max(e_robot, clamp[0]), clamp[1])
            if tell:
                controller.realised(e_robot)
    return force


def test_one_tick_matches_semi_implicit_euler():
    c = AdmittanceController(2.0, 10.0, 0.01, k=3.0)
    c.e, c.e_dot = 0.1, 0.5
    e_dd = (7.0 - 5.0 - 10.0 * 0.5 - 3.0 * 0.1) / 2.0
    e = c.step(5.0, 7.0)
    assert c.e_dot == pytest.approx(0.5 + 0.01 * e_dd)
    assert e == c.e == pytest.approx(0.1 + 0.01 * c.e_dot)
    assert c.setpoint == 5.0


def test_too_much_force_moves_the_tool_away():
    c = AdmittanceController(M, B, DT)
    assert c.step(F_D, F_D + 10.0) > 0.0
    c.reset()
    assert c.step(F_D, F_D - 10.0) < 0.0


def test_ac_reaches_the_setpoint_on_a_plane():
    force = _run(AdmittanceController(M, B, DT), 3.0)
    assert force[-1] == pytest.approx(F_D, abs=1e-6)


def test_ac_with_stiffness_keeps_the_eq5_error():
    k = 2000.0
    force = _run(AdmittanceController(M, B, DT, k=k), 3.0)
    # eq. 5 with x_e - x_d = 0: F - F_d = k/(k + k_e) * (-F_d)
    assert force[-1] - F_D == pytest.approx(-k / (k + K_E) * F_D, rel=1e-6)


@pytest.mark.parametrize("v", [0.01, -0.005])
def test_aac_removes_the_b_v_error_on_a_moving_surface(v):
    ac = _run(AdmittanceController(M, B, DT), 6.0, x_e=lambda t: v * t)
    aac = _run(AdaptiveAdmittanceController(M, B, DT, ki=KI), 6.0, x_e=lambda t: v * t)
    assert ac[-1] - F_D == pytest.approx(B * v, rel=1e-3)
    assert abs(aac[-1] - F_D) < 1e-3 * abs(B * v)


def test_aac_phi_uses_the_previous_tick_and_is_an_integral():
    sigma = 0.002
    c = AdaptiveAdmittanceController(M, B, DT, sigma=sigma)
    errors = []
    for f in (0.0, 10.0, 30.0, 45.0, 52.0):
        c.step(F_D, f)
        # phi holds every error except this tick's: b*phi = sigma*sum(F_d - F) so far.
        assert c.b * c.phi == pytest.approx(sigma * sum(errors))
        errors.append(F_D - f)
    assert c.ki == pytest.approx(sigma / DT)


def test_aac_sigma_and_ki_are_the_same_setting():
    by_sigma = AdaptiveAdmittanceController(M, B, DT, sigma=0.02)
    by_ki = AdaptiveAdmittanceController(M, B, DT, ki=20.0)
    assert by_sigma.sigma == pytest.approx(by_ki.sigma)
    assert by_sigma.ki == pytest.approx(by_ki.ki)
    np.testing.assert_allclose(_run(by_sigma, 0.5), _run(by_ki, 0.5), rtol=1e-12)


def test_aac_with_equal_ki_is_rate_invariant():
    fine = AdaptiveAdmittanceController(M, B, 1e-4, ki=KI)
    coarse = AdaptiveAdmittanceController(M, B, 1e-3, ki=KI)
    surface = lambda t: 0.01 * math.sin(2 * math.pi * t / 2.0)  # noqa: E731
    f_fine = _run(fine, 3.0, x_e=surface)[::10]
    f_coarse = _run(coarse, 3.0, x_e=surface)
    late = slice(len(f_coarse) // 2, None)
    band_fine = np.max(np.abs(f_fine[late] - F_D))
    band_coarse = np.max(np.abs(f_coarse[late] - F_D))
    assert band_coarse == pytest.approx(band_fine, rel=0.03)


def test_reset_forgets_everything():
    c = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    _run(c, 0.2)
    c.reset()
    assert (c.e, c.e_dot, c.phi, c.setpoint) == (0.0, 0.0, 0.0, 0.0)
    c.step(F_D, 0.0)
    assert c.phi == 0.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"m": 0.0}, "m"),
        ({"b": -1.0}, "b"),
        ({"dt": 0.0}, "dt"),
        ({"k": -1.0}, "k"),
        ({"m": math.inf}, "m"),
    ],
)
def test_ac_rejects_bad_settings(kwargs, name):
    settings = {"m": M, "b": B, "dt": DT} | kwargs
    with pytest.raises(InvalidParameter) as info:
        AdmittanceController(**settings)
    assert info.value.name == name


def test_td_shaped_aac_uses_the_shaped_setpoint():
    td = TrackingDifferentiator(1000.0, DT)
    inner = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    c = SetpointShapedController(td, inner)
    assert c.name == "TD+AAC"
    assert isinstance(c, ForceController)
    reference_td = TrackingDifferentiator(1000.0, DT)
    reference = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    for i in range(300):
        f = 40.0 * min(1.0, i / 100)
        shaped = reference_td.step(F_D)
        assert c.step(F_D, f) == reference.step(shaped, f)
        assert c.setpoint == shaped
    assert (c.e, c.e_dot, c.dt) == (inner.e, inner.e_dot, DT)
    c.reset()
    assert (td.value, td.rate, inner.e, inner.phi) == (0.0, 0.0, 0.0, 0.0)


def test_td_shaped_aac_overshoots_less_than_aac_at_contact():
    aac = _run(AdaptiveAdmittanceController(M, B, 1e-4, ki=KI), 2.0)
    td_aac = _run(make_controller("TD+AAC", m=M, b=B, dt=1e-4, ki=KI, r0=500.0), 2.0)
    assert td_aac.max() - F_D < 0.5 * (aac.max() - F_D)
    assert td_aac[-1] == pytest.approx(F_D, abs=0.05)


def test_shaped_rejects_mismatched_periods():
    with pytest.raises(InvalidParameter) as info:
        SetpointShapedController(TrackingDifferentiator(10.0, 0.01), AdmittanceController(M, B, DT))
    assert info.value.name == "shaper.dt"


@pytest.mark.parametrize(
    ("kind", "cls", "inner"),
    [
        ("AC", AdmittanceController, None),
        ("AAC", AdaptiveAdmittanceController, None),
        ("TD+AAC", SetpointShapedController, AdaptiveAdmittanceController),
        ("TD+AC", SetpointShapedController, AdmittanceController),
    ],
)
def test_factory_builds_each_kind(kind, cls, inner):
    c = make_controller(kind, m=M, b=B, dt=DT, sigma=0.002, r0=100.0)
    assert type(c) is cls
    assert c.name == kind
    if inner is not None:
        assert type(c.controller) is inner
        assert c.shaper.r == 100.0


def test_factory_passes_td_units():
    c = make_controller("TD+AAC", m=5.0, b=50.0, dt=0.008, sigma=0.002, r0=0.05,
                        r0_unit="per_sample")  # fmt: skip
    assert c.shaper.r == pytest.approx(0.05 / 0.008**2)


def test_factory_rejects_unknown_kind_and_missing_r0():
    with pytest.raises(InvalidParameter) as info:
        make_controller("PID", m=M, b=B, dt=DT)
    assert info.value.name == "controller.kind"
    assert "TD+AAC" in info.value.allowed
    with pytest.raises(InvalidParameter) as info:
        make_controller("TD+AAC", m=M, b=B, dt=DT, sigma=0.002)
    assert info.value.name == "td.r0"


def test_realised_sets_e_and_stops_the_blocked_rate():
    c = AdmittanceController(M, B, DT)
    c.step(F_D, 0.0)  # wants to press in: e < 0, e_dot < 0
    assert c.e_dot < 0.0
    c.realised(c.e + 1e-6)  # inward motion was blocked
    assert c.e == pytest.approx(-(DT**2) * F_D / M + 1e-6)
    assert c.e_dot == 0.0


def test_realised_keeps_a_rate_leaving_the_limit():
    c = AdmittanceController(M, B, DT)
    c.step(F_D, 0.0)
    rate = c.e_dot
    c.realised(c.e - 1e-6)  # realised further inward than asked: outward was "blocked"
    assert c.e_dot == rate
    c.realised(c.e)  # nothing blocked
    assert c.e_dot == rate


def test_aac_does_not_wind_up_against_an_unreachable_setpoint():
    e_min = -0.005  # deepest correction the robot can realise [m]: at most 30 N
    clamped = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    force = _run(clamped, 4.0, f_d=100.0, clamp=(e_min, 1.0))
    assert force.max() <= K_E * -e_min + 1e-9
    phi_early = clamped.phi
    _run(clamped, 4.0, f_d=100.0, clamp=(e_min, 1.0))
    assert clamped.phi == phi_early  # frozen while blocked
    assert clamped.e == e_min
    # Without the hook the integral grows without bound.
    free = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    _run(free, 8.0, f_d=100.0, clamp=(e_min, 1.0), tell=False)
    assert abs(free.phi) > 50.0 * abs(clamped.phi)


def test_aac_recovers_fast_once_the_setpoint_is_reachable():
    e_min = -0.005
    c = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    _run(c, 4.0, f_d=100.0, clamp=(e_min, 1.0))
    force = _run(c, 1.0, f_d=20.0, clamp=(e_min, 1.0))
    assert force[-1] == pytest.approx(20.0, abs=0.5)
    # A controller that was never told keeps pressing at the limit for much longer.
    wound = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    _run(wound, 4.0, f_d=100.0, clamp=(e_min, 1.0), tell=False)
    force = _run(wound, 1.0, f_d=20.0, clamp=(e_min, 1.0), tell=False)
    assert force[-1] > 25.0


def test_realised_releases_the_integral_when_the_error_reverses():
    c = AdaptiveAdmittanceController(M, B, DT, ki=KI)
    c.step(F_D, 0.0)
    c.realised(c.e + 1e-6)  # blocked inward while the error also pushes inward: freeze
    c.step(F_D, 60.0)
    assert c.phi == 0.0
    c.realised(c.e)  # not blocked: integrate next tick
    c.step(F_D, 60.0)
    assert c.phi == pytest.approx(c.sigma * (F_D - 60.0) / B)


def test_realised_rejects_non_finite():
    with pytest.raises(InvalidParameter):
        AdmittanceController(M, B, DT).realised(math.nan)
