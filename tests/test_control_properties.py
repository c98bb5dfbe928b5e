"""Property tests: finite in, finite out; rest stays rest; the TD stays within its targets."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from fr5_admittance.control import (
    AdaptiveAdmittanceController,
    AdmittanceController,
    SetpointShapedController,
    TrackingDifferentiator,
)

forces = st.floats(-1e4, 1e4, allow_nan=False)  # [N]
masses = st.floats(0.1, 20.0)  # [kg]
dampings = st.floats(1.0, 1000.0)  # [N s/m]
periods = st.floats(1e-4, 1e-2)  # [s]
ki_fractions = st.floats(1e-4, 0.99)  # K_I as a fraction of the Routh bound b/m
speed_factors = st.floats(1.0, 1e4)  # TD r0 [N/s^2]
force_pairs = st.lists(st.tuples(forces, forces), min_size=1, max_size=60)


def _controllers(m, b, dt, fraction, r0, initial=0.0):
    ki = fraction * b / m
    return [
        AdmittanceController(m, b, dt),
        AdaptiveAdmittanceController(m, b, dt, ki=ki),
        SetpointShapedController(
            TrackingDifferentiator(r0, dt, initial=initial),
            AdaptiveAdmittanceController(m, b, dt, ki=ki),
        ),
    ]


@settings(max_examples=60, deadline=None)
@given(masses, dampings, periods, ki_fractions, speed_factors, force_pairs)
def test_finite_inputs_give_finite_outputs(m, b, dt, fraction, r0, pairs):
    for controller in _controllers(m, b, dt, fraction, r0):
        for f_desired, f_measured in pairs:
            e = controller.step(f_desired, f_measured)
            assert math.isfinite(e) and math.isfinite(controller.e_dot)
            assert math.isfinite(controller.setpoint)


@settings(max_examples=60, deadline=None)
@given(speed_factors, periods, forces, st.lists(forces, min_size=1, max_size=60))
def test_td_finite(r0, dt, initial, targets):
    td = TrackingDifferentiator(r0, dt, initial=initial)
    for target in targets:
        assert math.isfinite(td.step(target)) and math.isfinite(td.rate)


@settings(max_examples=60, deadline=None)
@given(masses, dampings, periods, ki_fractions, speed_factors, forces)
def test_zero_force_error_at_rest_gives_zero_motion(m, b, dt, fraction, r0, force):
    for controller in _controllers(m, b, dt, fraction, r0, initial=force):
        for _ in range(200):
            assert controller.step(force, force) == 0.0
        assert controller.e_dot == 0.0


@settings(max_examples=80, deadline=None)
@given(
    speed_factors,
    periods,
    forces,
    st.lists(st.tuples(forces, st.integers(1, 400)), min_size=1, max_size=5),
)
def test_td_stays_within_its_targets(r0, dt, initial, segments):
    """The TD never leaves the span of its start and its targets, by more than r*dt^2/4.

    Han's discrete TD has no overshoot in the time-optimal sense, but its last step lands
    anywhere inside the linear zone around the target; that zone is d0 = r*h^2 wide, and the
    landing error observed over many random runs stays below d0/8.
    """
    td = TrackingDifferentiator(r0, dt, initial=initial)
    targets = [target for target, _ in segments]
    low, high = min(initial, *targets), max(initial, *targets)
    margin = 0.25 * td.r * dt * dt
    for target, ticks in segments:
        for _ in range(ticks):
            value = td.step(target)
            assert low - margin <= value <= high + margin
