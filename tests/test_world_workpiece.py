import math

import numpy as np
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.world import InclinedPlane, Plane, SineSurface, Workpiece


def test_exact_workpiece_uses_one_surface():
    plane = Plane()
    piece = Workpiece.exact(plane)
    assert piece.nominal is piece.actual is plane


def test_registration_offset_moves_the_real_surface_along_the_normal():
    piece = Workpiece.with_registration_error(Plane(), offset=0.002)
    p = np.array([0.1, 0.2, 0.0])
    assert piece.nominal.signed_distance(p) == pytest.approx(0.0)
    assert piece.actual.signed_distance(p) == pytest.approx(-0.002)


def test_registration_tilt_rotates_the_real_surface():
    piece = Workpiece.with_registration_error(Plane(), tilt=0.01, tilt_axis=(0.0, 1.0))
    n = piece.actual.normal_world(np.zeros(3))
    assert math.acos(n[2]) == pytest.approx(0.01)
    assert n[0] > 0.0  # right-hand rotation about +y tips +z towards +x
    # real surface height along x: -x * tan(tilt) for a tilt about +y
    p = np.array([0.1, 0.0, 0.0])
    assert piece.actual.signed_distance(p) == pytest.approx(0.1 * math.sin(0.01), rel=1e-6)


def test_paper_slope_rises_at_the_rate_under_the_feed():
    feed = 0.02
    piece = Workpiece.paper_case("slope", feed_speed=feed)
    assert isinstance(piece.nominal, Plane)
    assert isinstance(piece.actual, InclinedPlane)
    t = 3.0
    assert piece.actual.height(feed * t, 0.0) == pytest.approx(0.01 * t)


def test_paper_sine_has_the_period_in_time_under_the_feed():
    feed = 0.02
    piece = Workpiece.paper_case("sine", feed_speed=feed, direction=(0.0, 1.0))
    assert isinstance(piece.actual, SineSurface)
    for t in (0.0, 0.5, 1.3):
        expected = 0.01 * math.sin(2.0 * math.pi * t / 2.0)
        assert piece.actual.height(0.0, feed * t) == pytest.approx(expected, abs=1e-15)


def test_paper_plane_is_exact():
    piece = Workpiece.paper_case("plane", feed_speed=0.01)
    assert piece.actual is piece.nominal


def test_paper_case_rejects_unknown_kind():
    with pytest.raises(InvalidParameter):
        Workpiece.paper_case("wavy", feed_speed=0.01)
    with pytest.raises(InvalidParameter):
        Workpiece.paper_case("sine", feed_speed=0.0)
