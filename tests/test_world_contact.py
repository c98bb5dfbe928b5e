import math

import numpy as np
import pytest

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.world import (
    ConstantStiffness,
    HardSpot,
    InclinedPlane,
    PaperStiffness,
    Plane,
    SpringContact,
    wrench_about,
)

K = 6000.0  # [N/m]
STILL = np.zeros(3)


def test_no_force_when_not_touching():
    contact = SpringContact(Plane(), K, damping=50.0, friction=0.5)
    state = contact.wrench(0.0, np.array([0.0, 0.0, 1e-6]), np.array([0.1, 0.0, -1.0]))
    assert not state.in_contact
    assert state.normal_force == 0.0
    np.testing.assert_array_equal(state.force_world, np.zeros(3))


@pytest.mark.parametrize("depth", [1e-4, 1e-3, 3e-3])
def test_force_is_linear_in_depth_and_pushes_the_tool_out(depth):
    surface = InclinedPlane(0.4, (1.0, 0.0))
    contact = SpringContact(surface, K)
    n = surface.normal_world(np.zeros(3))
    state = contact.wrench(0.0, np.array([0.0, 0.0, 0.0]) - depth * n, STILL)
    assert state.in_contact
    assert state.depth == pytest.approx(depth)
    assert state.normal_force == pytest.approx(K * depth)
    np.testing.assert_allclose(state.force_world, K * depth * n)
    np.testing.assert_allclose(state.normal_world, n)


def test_damping_adds_while_pressing_in_and_never_pulls():
    contact = SpringContact(Plane(), K, damping=100.0)
    p = np.array([0.0, 0.0, -1e-3])
    pressing = contact.wrench(0.0, p, np.array([0.0, 0.0, -0.01]))
    assert pressing.normal_force == pytest.approx(K * 1e-3 + 100.0 * 0.01)
    leaving_fast = contact.wrench(0.0, p, np.array([0.0, 0.0, 1.0]))
    assert leaving_fast.in_contact
    assert leaving_fast.normal_force == 0.0
    np.testing.assert_array_equal(leaving_fast.force_world, np.zeros(3))


def test_friction_opposes_tangential_velocity_and_is_bounded_by_mu_fn():
    mu = 0.3
    contact = SpringContact(Plane(), K, friction=mu)
    p = np.array([0.0, 0.0, -1e-3])
    v = np.array([0.05, -0.02, 0.0])
    state = contact.wrench(0.0, p, v)
    tangential = state.force_world[:2]
    assert tangential @ v[:2] < 0.0
    np.testing.assert_allclose(np.cross(np.append(tangential, 0), v), 0.0, atol=1e-12)
    fn = K * 1e-3
    assert np.linalg.norm(tangential) <= mu * fn
    assert np.linalg.norm(tangential) == pytest.approx(mu * fn, rel=1e-3)  # fast: full mu
    assert state.force_world[2] == pytest.approx(fn)


def test_friction_fades_to_zero_at_rest():
    contact = SpringContact(Plane(), K, friction=0.3)
    p = np.array([0.0, 0.0, -1e-3])
    slow = contact.wrench(0.0, p, np.array([1e-6, 0.0, 0.0]))
    assert abs(slow.force_world[0]) < 1e-3 * 0.3 * K * 1e-3
    still = contact.wrench(0.0, p, STILL)
    assert still.force_world[0] == 0.0


def test_paper_stiffness_is_6000_plus_200_sin_pi_t_over_4():
    k = PaperStiffness()
    for t in (0.0, 1.0, 2.0, 3.3, 6.0):
        assert k(t, STILL) == pytest.approx(6000.0 + 200.0 * math.sin(math.pi * t / 4.0))


def test_contact_uses_time_varying_stiffness():
    contact = SpringContact(Plane(), PaperStiffness())
    state = contact.wrench(2.0, np.array([0.0, 0.0, -1e-3]), STILL)
    assert state.normal_force == pytest.approx(6.2)
    assert state.stiffness == pytest.approx(6200.0)


def test_hard_spot_scales_inside_and_blends_smoothly():
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.1]
    spot = HardSpot(ConstantStiffness(K), (0.1, 0.0), radius=0.02, factor=3.0, T_world_part=T)
    centre_world = np.array([0.6, 0.0, 0.1])
    assert spot(0.0, centre_world) == pytest.approx(3.0 * K)
    assert spot(0.0, centre_world + [0.05, 0.0, 0.0]) == pytest.approx(K)
    radii = np.linspace(0.0, 0.04, 401)
    values = np.array([spot(0.0, centre_world + [r, 0.0, 0.0]) for r in radii])
    assert np.all(np.diff(values) <= 1e-9)  # monotone from 3K down to K
    # no jump at the edge: the smoothstep's steepest slope is 1.5 * (3K - K) / edge_width
    edge_width = 0.2 * 0.02
    max_step = 1.5 * 2.0 * K * (radii[1] - radii[0]) / edge_width
    assert np.max(np.abs(np.diff(values))) <= max_step * (1 + 1e-9)


def test_wrench_about_gives_moment_of_point_force():
    w = wrench_about(np.array([0.0, 0.0, 10.0]), np.array([0.0, 0.0, 0.0]), np.array([0, 0, 0.1]))
    np.testing.assert_allclose(w, [0, 0, 10, 0, 0, 0])
    w = wrench_about(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0]), np.array([0, 0, 0.1]))
    np.testing.assert_allclose(w, [1, 0, 0, 0, -0.1, 0])


@pytest.mark.parametrize(
    "make",
    [
        lambda: SpringContact(Plane(), -1.0),
        lambda: SpringContact(Plane(), K, damping=-1.0),
        lambda: SpringContact(Plane(), K, friction=-0.1),
        lambda: PaperStiffness(k0=100.0, amplitude=200.0),
        lambda: HardSpot(K, (0.0, 0.0), radius=0.0, factor=2.0),
        lambda: HardSpot(K, (0.0, 0.0), radius=0.01, factor=0.0),
    ],
)
def test_bad_settings_raise(make):
    with pytest.raises(InvalidParameter):
        make()
