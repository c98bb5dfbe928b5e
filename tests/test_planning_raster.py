import math

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.planning import (
    IN_CONTACT_PHASES,
    Phase,
    pass_count,
    plan_line,
    plan_raster,
)
from fr5_admittance.world import CylinderSection, Plane, SineSurface, Workpiece

DT = 1e-3
FEED = 0.02  # [m/s]
ACCEL = 0.5  # [m/s^2]
TILTED = pin.SE3(pin.exp3(np.array([0.2, -0.3, 0.5])), np.array([0.4, 0.1, 0.05]))
STEPOVER = 0.008
PATCH = (0.06, 0.03)


def surfaces():
    return {
        "plane": Plane(),
        "tilted-plane": Plane(TILTED),
        "sine": SineSurface(0.003, 0.08, (1.0, 0.5), T_world_part=TILTED),
        "cylinder": CylinderSection(0.3, (0.0, 1.0)),
    }


@pytest.fixture(scope="module", params=list(surfaces()))
def planned(request):
    surface = surfaces()[request.param]
    path = plan_raster(
        surface,
        (-0.03, -0.015),
        PATCH,
        STEPOVER,
        FEED,
        DT,
        lead_in=0.01,
        lead_out=0.01,
        contact_dwell=0.5,
        max_accel=ACCEL,
    )
    return surface, path


def test_pass_count_and_real_stepover(planned):
    _, path = planned
    assert path.n_passes == math.ceil(PATCH[1] / STEPOVER) + 1 == 5
    assert path.stepover == pytest.approx(PATCH[1] / 4) and path.stepover <= STEPOVER
    assert pass_count(0.0, STEPOVER) == 1
    assert pass_count(0.016, 0.008) == 3


def test_polish_covers_the_patch_on_the_nominal_surface(planned):
    surface, path = planned
    polish = path.mask(Phase.POLISH)
    p_part = surface.to_part(path.p_world[polish])
    passes_y = np.unique(np.round(p_part[:, 1], 9))
    np.testing.assert_allclose(passes_y, -0.015 + path.stepover * np.arange(5), atol=1e-9)
    for y in passes_y:
        on_pass = np.abs(p_part[:, 1] - y) < 1e-9
        assert p_part[on_pass, 0].min() == pytest.approx(-0.03, abs=FEED * DT)
        assert p_part[on_pass, 0].max() == pytest.approx(0.03, abs=FEED * DT)
    touching = path.mask(*IN_CONTACT_PHASES)
    distance = [surface.signed_distance(p) for p in path.p_world[touching][::50]]
    np.testing.assert_allclose(distance, 0.0, atol=1e-9)


def test_tool_z_is_the_inward_normal_and_rotations_are_proper(planned):
    surface, path = planned
    touching = path.mask(*IN_CONTACT_PHASES)
    for k in np.flatnonzero(touching)[::37]:
        R = path.R_world_tool[k]
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(R[:, 2], -surface.normal_world(path.p_world[k]), atol=1e-9)


def test_tool_x_is_along_the_feed_on_the_passes(planned):
    _, path = planned
    moving = path.mask(Phase.POLISH, Phase.LEAD_IN, Phase.LEAD_OUT)
    speed = np.linalg.norm(path.v_world, axis=1)
    check = moving & (speed > 1e-4)
    feed_direction = path.v_world[check] / speed[check, None]
    np.testing.assert_allclose(path.R_world_tool[check, :, 0], feed_direction, atol=1e-6)


def test_speed_is_limited_and_velocity_is_continuous(planned):
    surface, path = planned
    speed = np.linalg.norm(path.v_world, axis=1)
    assert speed.max() <= FEED + 1e-9
    assert speed[0] == 0.0 and speed[-1] == 0.0
    # the feed's own acceleration plus the centripetal part v^2 * curvature of the surface
    curvature = 0.003 * (2 * math.pi / 0.08) ** 2 if isinstance(surface, SineSurface) else 1 / 0.3
    jump = np.linalg.norm(np.diff(path.v_world, axis=0), axis=1)
    assert jump.max() <= (ACCEL + FEED**2 * curvature) * DT * (1 + 1e-6)


def test_velocity_matches_the_positions(planned):
    _, path = planned
    central = (path.p_world[2:] - path.p_world[:-2]) / (2 * DT)
    # central differences err by jerk * dt^2 / 6; the slow, turn-limited stepovers ramp in
    # ~7.5 ms, a jerk of ~210 m/s^3, so about 3.5e-5 m/s
    np.testing.assert_allclose(central, path.v_world[1:-1], atol=5e-5)


def test_phase_sequence_and_dwell(planned):
    surface, path = planned
    codes = path.phase
    changes = codes[np.r_[True, codes[1:] != codes[:-1]]].tolist()
    expected = [Phase.APPROACH, Phase.CONTACT, Phase.LEAD_IN, Phase.POLISH]
    expected += [Phase.STEPOVER, Phase.POLISH] * 4 + [Phase.LEAD_OUT, Phase.RETRACT]
    assert changes == [int(p) for p in expected]
    assert np.count_nonzero(codes == Phase.CONTACT) * DT == pytest.approx(0.5, abs=DT)
    first = path.sample(0).p_world
    contact = path.p_world[np.argmax(codes == Phase.CONTACT)]
    n = surface.normal_world(contact)
    np.testing.assert_allclose(first, contact + 0.02 * n, atol=1e-12)  # straight above
    approach = path.p_world[codes == Phase.APPROACH]
    off_line = np.cross(approach - contact, n)
    np.testing.assert_allclose(off_line, 0.0, atol=1e-12)


def test_stepover_turn_rate_is_limited_on_a_plane():
    path = plan_raster(Plane(), (0, 0), PATCH, STEPOVER, FEED, DT, max_turn_rate=1.5)
    w = np.linalg.norm(path.w_world, axis=1)
    assert w.max() <= 1.5 * (1 + 1e-3)
    polish = path.mask(Phase.POLISH)
    inside = polish[1:-1] & polish[:-2] & polish[2:]  # central differences see no stepover
    assert w[1:-1][inside].max() < 1e-9


def test_fixed_heading_keeps_tool_x_constant_on_a_plane():
    path = plan_raster(Plane(), (0, 0), PATCH, STEPOVER, FEED, DT, heading="fixed")
    np.testing.assert_allclose(path.R_world_tool[:, :, 0], np.tile([1.0, 0, 0], (len(path), 1)))
    np.testing.assert_allclose(path.R_world_tool[:, :, 2], np.tile([0, 0, -1.0], (len(path), 1)))
    assert np.abs(path.w_world).max() < 1e-9


def test_sample_clamps_and_holds_the_end():
    path = plan_line(Plane(), (0.0, 0.0), 0.05, FEED, DT, contact_dwell=0.1)
    end = path.sample(len(path) + 100)
    assert end.phase == Phase.RETRACT
    np.testing.assert_array_equal(end.v_world, np.zeros(3))
    assert path.sample(-3).phase == Phase.APPROACH
    T = path.T_world_tool(10)
    np.testing.assert_allclose(T[:3, 3], path.p_world[10])
    assert path.duration == path.t[-1]
    with pytest.raises(ValueError):
        path.p_world[0, 0] = 1.0  # the arrays are read-only


def test_line_on_paper_sine_sees_the_period_in_time():
    feed, period = 0.02, 2.0
    piece = Workpiece.paper_case("sine", feed_speed=feed, period=period)
    path = plan_line(piece, (0.0, 0.0), 0.2, feed, DT, lead_in=0.01, contact_dwell=0.2)
    assert path.n_passes == 1
    polish = np.flatnonzero(path.mask(Phase.POLISH))
    speed = np.linalg.norm(path.v_world[polish], axis=1)
    cruise = polish[np.abs(speed - feed) < 1e-12]
    heights = piece.actual.height(path.p_world[cruise, 0], path.p_world[cruise, 1])
    shift = int(round(period / DT))
    np.testing.assert_allclose(heights[shift:], heights[:-shift], atol=1e-12)
    assert np.ptp(heights) == pytest.approx(0.02, abs=1e-6)
    np.testing.assert_allclose(path.p_world[path.mask(Phase.POLISH), 2], 0.0, atol=1e-15)


def test_line_along_a_direction():
    path = plan_line(Plane(), (0.1, 0.2), 0.05, FEED, DT, direction=(0.0, -1.0))
    polish = path.p_world[path.mask(Phase.POLISH)]
    assert polish[0, 1] == pytest.approx(0.2) and polish[-1, 1] == pytest.approx(0.15)
    np.testing.assert_allclose(polish[:, 0], 0.1)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"stepover": 0.0},
        {"feed_speed": -0.01},
        {"dt": 0.0},
        {"patch_size": (0.0, 0.0)},
        {"patch_size": (-0.1, 0.0)},
        {"heading": "sideways"},
        {"lead_in": -0.01},
        {"pass_direction": (0.0, 0.0)},
    ],
)
def test_bad_settings_raise(kwargs):
    settings = dict(
        surface=Plane(),
        patch_origin_xy=(0, 0),
        patch_size=PATCH,
        stepover=STEPOVER,
        feed_speed=FEED,
        dt=DT,
    )
    settings.update(kwargs)
    with pytest.raises(InvalidParameter):
        plan_raster(**settings)
