import math

import numpy as np
import pinocchio as pin
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.world import (
    CylinderSection,
    HeightMap,
    InclinedPlane,
    Plane,
    SineSurface,
)


def tilted_frame(seed=0):
    rng = np.random.default_rng(seed)
    return pin.SE3(pin.exp3(rng.normal(size=3) * 0.4), rng.normal(size=3) * 0.2)


def all_surfaces(T=None):
    sine_ref = SineSurface(0.004, 0.05, (1.0, 1.0), 0.3)
    return [
        Plane(T),
        InclinedPlane(0.3, (1.0, 2.0), T),
        SineSurface(0.004, 0.05, (1.0, 1.0), 0.3, T),
        CylinderSection(0.5, (0.0, 1.0), True, T),
        CylinderSection(0.5, (1.0, 0.0), False, T),
        HeightMap.from_function(sine_ref.height, (0.3, 0.3), 0.002, (-0.15, -0.15), T),
    ]


def surface_ids():
    return ["plane", "inclined", "sine", "cyl-convex", "cyl-concave", "heightmap"]


@pytest.mark.parametrize("index", range(6), ids=surface_ids())
@pytest.mark.parametrize("T", [None, tilted_frame()], ids=["identity", "tilted"])
def test_points_along_normal_have_that_signed_distance(index, T):
    surface = all_surfaces(T)[index]
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, y = rng.uniform(-0.1, 0.1, 2)
        p_surf = surface.point_world(x, y)
        n = surface.normal_world_at(x, y)
        assert abs(np.linalg.norm(n) - 1.0) < 1e-12
        assert abs(surface.signed_distance(p_surf)) < 1e-12
        for d in (1e-3, -1e-3):
            p = p_surf + d * n
            # height fields: one refinement of the vertical projection (the sine's curvature
            # reaches 63 1/m, its slope 0.5); closed forms are exact (next test)
            assert surface.signed_distance(p) == pytest.approx(d, abs=1e-8)
            np.testing.assert_allclose(surface.normal_world(p), n, atol=1e-3)
            np.testing.assert_allclose(surface.project(p), p_surf, atol=1e-9)


@pytest.mark.parametrize("index", [0, 1, 3, 4], ids=["plane", "inclined", "cvx", "ccv"])
def test_distance_is_exact_for_closed_form_surfaces(index):
    surface = all_surfaces(tilted_frame(2))[index]
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, y = rng.uniform(-0.1, 0.1, 2)
        p = surface.point_world(x, y) + 0.05 * surface.normal_world_at(x, y)
        assert surface.signed_distance(p) == pytest.approx(0.05, abs=1e-12)


def test_plane_in_world_frame_is_z():
    plane = Plane()
    assert plane.signed_distance(np.array([0.3, -2.0, 0.25])) == pytest.approx(0.25)
    np.testing.assert_allclose(plane.normal_world(np.zeros(3)), [0, 0, 1])
    np.testing.assert_allclose(plane.project(np.array([1.0, 2.0, -0.5])), [1, 2, 0])


def test_part_frame_translation_and_rotation_are_applied():
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(math.pi / 2, 0.0, 0.0)  # part z = world -y
    T[:3, 3] = [0.0, 1.0, 0.0]
    plane = Plane(T)
    np.testing.assert_allclose(plane.normal_world(np.zeros(3)), [0, -1, 0], atol=1e-12)
    assert plane.signed_distance(np.array([0.0, 0.7, 0.0])) == pytest.approx(0.3)


def test_inclined_plane_slope_and_angle():
    plane = InclinedPlane.from_angle(math.radians(30.0), (0.0, 1.0))
    assert plane.height(0.0, 0.2) == pytest.approx(0.2 * math.tan(math.radians(30.0)))
    n = plane.normal_world(np.zeros(3))
    assert math.degrees(math.acos(n[2])) == pytest.approx(30.0)
    assert n[1] < 0.0  # the normal leans away from the rising direction


def test_sine_height_and_wavelength():
    sine = SineSurface(0.01, 0.04)
    assert sine.height(0.01, 5.0) == pytest.approx(0.01)
    assert sine.height(0.05, 0.0) == pytest.approx(0.01)
    assert sine.height(0.02, 0.0) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("index", range(6), ids=surface_ids())
def test_gradient_matches_finite_differences_and_fast_path(index):
    surface = all_surfaces()[index]
    rng = np.random.default_rng(4)
    x, y = rng.uniform(-0.12, 0.12, (2, 30))
    step = 1e-6
    hx, hy = surface.gradient(x, y)
    fd_x = (surface.height(x + step, y) - surface.height(x - step, y)) / (2 * step)
    fd_y = (surface.height(x, y + step) - surface.height(x, y - step)) / (2 * step)
    np.testing.assert_allclose(hx, fd_x, atol=1e-5)
    np.testing.assert_allclose(hy, fd_y, atol=1e-5)
    for i in range(x.size):
        h, gx, gy = surface._height_gradient(float(x[i]), float(y[i]))
        assert h == pytest.approx(float(surface.height(x[i], y[i])), abs=1e-15)
        assert (gx, gy) == pytest.approx((float(hx[i]), float(hy[i])), abs=1e-12)


def test_height_map_interpolates_samples_and_approximates_function():
    sine = SineSurface(0.004, 0.05, (1.0, 1.0), 0.3)
    hmap = HeightMap.from_function(sine.height, (0.2, 0.1), 0.002)
    np.testing.assert_allclose(hmap.height(0.02, 0.04), sine.height(0.02, 0.04), atol=1e-15)
    rng = np.random.default_rng(5)
    x, y = rng.uniform(0.0, 0.2, 200), rng.uniform(0.0, 0.1, 200)
    # Catmull-Rom is third order: error ~ spacing^3 * h_xxx ~ 1e-5 m, 0.3 % of the amplitude
    np.testing.assert_allclose(hmap.height(x, y), sine.height(x, y), atol=2e-5)
    gx, gy = hmap.gradient(x, y)
    sx, sy = sine.gradient(x, y)
    # slopes are second order: ~ spacing^2 * h_xxx ~ 2e-3, under 1 % of the 0.5 peak slope
    np.testing.assert_allclose(gx, sx, atol=5e-3)
    np.testing.assert_allclose(gy, sy, atol=5e-3)


def test_height_map_is_flat_beyond_its_border():
    hmap = HeightMap(np.array([[0.0, 0.01], [0.0, 0.01]]), 0.1)
    assert hmap.height(0.5, 0.05) == pytest.approx(0.01)
    hx, hy = hmap.gradient(0.5, 0.05)
    assert hx == 0.0 and hy == pytest.approx(0.0)


def test_height_map_normal_is_continuous_across_cells():
    rng = np.random.default_rng(6)
    hmap = HeightMap(rng.normal(scale=1e-3, size=(6, 6)), 0.01)
    edge = 0.02  # a cell border along x
    left = hmap.normal_part(edge - 1e-9, 0.023)
    right = hmap.normal_part(edge + 1e-9, 0.023)
    np.testing.assert_allclose(left, right, atol=1e-6)


def test_cylinder_exact_geometry():
    cyl = CylinderSection(0.2, (0.0, 1.0))
    p = np.array([0.1, 0.3, 0.05])
    centre = np.array([0.0, 0.3, -0.2])
    r = np.linalg.norm(p - centre)
    assert cyl.signed_distance(p) == pytest.approx(r - 0.2)
    np.testing.assert_allclose(cyl.normal_world(p), (p - centre) / r)
    np.testing.assert_allclose(cyl.project(p), centre + 0.2 * (p - centre) / r)
    trough = CylinderSection(0.2, (0.0, 1.0), convex=False)
    assert trough.signed_distance(np.array([0.0, 0.0, 0.01])) == pytest.approx(0.01)
    assert trough.height(0.1, 0.0) > 0.0


def test_mesh_shape_and_outward_faces():
    surface = SineSurface(0.01, 0.1, T_world_part=tilted_frame(7))
    vertices, faces = surface.mesh((-0.1, 0.1, -0.05, 0.05), (10, 5))
    assert vertices.shape == (11 * 6, 3)
    assert faces.shape == (2 * 10 * 5, 3)
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    face_normals = np.cross(b - a, c - a)
    centroids = (a + b + c) / 3.0
    reference = np.array([surface.normal_world(p) for p in centroids])
    assert np.all(np.einsum("ij,ij->i", face_normals, reference) > 0.0)
    for p in vertices[:5]:
        assert abs(surface.signed_distance(p)) < 1e-12


def test_with_frame_moves_a_copy():
    plane = Plane()
    T = np.eye(4)
    T[2, 3] = 0.1
    raised = plane.with_frame(T)
    assert raised.signed_distance(np.array([0, 0, 0.1])) == pytest.approx(0.0)
    assert plane.signed_distance(np.array([0, 0, 0.1])) == pytest.approx(0.1)


@pytest.mark.parametrize(
    "make",
    [
        lambda: SineSurface(0.01, 0.0),
        lambda: SineSurface(-0.01, 0.1),
        lambda: CylinderSection(0.0),
        lambda: InclinedPlane(0.1, (0.0, 0.0)),
        lambda: HeightMap(np.zeros((1, 5)), 0.01),
        lambda: Plane(np.diag([1.0, 1.0, -1.0, 1.0])),
        lambda: Plane(np.ones((3, 3))),
    ],
)
def test_bad_settings_raise_invalid_parameter(make):
    with pytest.raises(InvalidParameter):
        make()
