"""The MuJoCo plant on real MuJoCo (no mocks): geometry, sensor sign, stiffness, servo."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fr5_admittance.errors import InvalidParameter, UnstableSettings
from fr5_admittance.plants import NO_TRUTH, Plant
from fr5_admittance.plants.mujoco import MujocoPlant, MujocoSettings
from fr5_admittance.plants.mujoco.measure import (
    measure_step_response,
    measure_stiffness,
    tool_down_joints,
)
from fr5_admittance.plants.mujoco.model import (
    MANUAL_MASSES,
    contact_compliance,
    lag_gains,
    t63_ratio,
)
from fr5_admittance.robot import FR5_HOME, load_fr5
from fr5_admittance.sim.sensor import ForceTorqueSensor
from fr5_admittance.sim.servo import JointServo
from fr5_admittance.world import (
    CylinderSection,
    HeightMap,
    InclinedPlane,
    PaperStiffness,
    Plane,
    SineSurface,
    SpringContact,
)

G = 9.81
K_E = 6000.0


def part_at(z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (0.45, 0.0, z)
    return T


def plane(z: float = 0.25) -> Plane:
    return Plane(part_at(z))


@pytest.fixture(scope="module")
def air_plant():
    """Tool in the air everywhere near home: the part is 25 cm below the tip."""
    return MujocoPlant(plane(0.0), settings=MujocoSettings(servo_tau=0.004))


@pytest.fixture(scope="module")
def plane_plant():
    return MujocoPlant(plane(), settings=MujocoSettings(servo_tau=0.004, friction=0.3))


# ---- settings ------------------------------------------------------------------------------


def test_timing_is_derived_and_checked():
    s = MujocoSettings(dt=0.008)
    assert (s.timestep, s.substeps) == (0.001, 8)
    s = MujocoSettings(dt=0.002, timestep=0.0005)
    assert s.substeps == 4
    s = MujocoSettings(dt=0.004, substeps=2)
    assert s.timestep == pytest.approx(0.002)
    assert MujocoSettings(dt=0.001, servo_tau=0.0).tau == pytest.approx(0.002)  # 2 steps
    with pytest.raises(InvalidParameter, match="timestep"):
        MujocoSettings(dt=0.001, timestep=0.0004, substeps=2)
    with pytest.raises(InvalidParameter, match="timestep"):
        MujocoSettings(dt=0.001, timestep=0.0003)
    with pytest.raises(InvalidParameter, match="inertia"):
        MujocoSettings(inertia="cad")
    with pytest.raises(InvalidParameter, match="tip_mass"):
        MujocoSettings(tool_mass=0.01)


def test_a_tip_too_light_for_the_timestep_is_refused():
    with pytest.raises(UnstableSettings, match="tip_mass"):
        MujocoPlant(plane(), settings=MujocoSettings(tip_mass=0.001))


@pytest.mark.parametrize(
    "sets, named",
    [
        # the tip is the pad's far end: 0.5 kg of the 1.2 kg tool leaves no physical rest
        (["mujoco.tip_mass=0.5"], ("mujoco.tip_mass = 0.5 is not allowed", "< 0.39")),
        # a stiff part rings the light tip at the 1 ms step
        (["env.stiffness=100000"], ("mujoco.tip_mass", "mujoco.timestep")),
    ],
)
def test_tip_settings_the_plant_cannot_build_are_refused_naming_the_setting(
    tmp_path, capsys, sets, named
):
    from fr5_admittance.cli import main

    argv = ["polish", "--scenario", "fr5-experiment", "--plant", "mujoco"]
    for value in sets:
        argv += ["--set", value]
    code = main([*argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("error: "), err
    assert all(part in err[0] for part in named), err[0]
    assert not (tmp_path / "out").exists()


def test_gain_rule_places_the_slow_pole_at_tau():
    # continuous two-pole check of the rule: 63 % at tau_d = h / (1 - exp(-h / tau))
    tau, h, inertia = 0.01, 1e-4, np.array([2.0])
    kp, kv = lag_gains(inertia, tau, h)
    tau_d = h / (1.0 - math.exp(-h / tau))
    poles = np.roots([inertia[0], kv[0], kp[0]])
    slow, fast = sorted(-poles.real)
    assert fast / slow == pytest.approx(10.0)
    assert t63_ratio(10.0) / slow == pytest.approx(tau_d, rel=1e-9)
    assert kv[0] / kp[0] == pytest.approx(tau, rel=0.02)  # tau_s + tau_f


# ---- the model against the project's kinematics ----------------------------------------------


def test_tool_frames_match_pinocchio(air_plant):
    robot = load_fr5()
    m, ix = air_plant.model, air_plant.index
    data = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for q in [FR5_HOME, *(FR5_HOME + rng.uniform(-0.5, 0.5, 6) for _ in range(3))]:
        data.qpos[ix.arm_qpos] = q
        mujoco.mj_kinematics(m, data)
        robot.update(q)
        for site, frame in ((ix.tip_site, "tool_tip"), (ix.sensor_site, "ft_sensor")):
            pose = robot.data.oMf[robot.frame_id(frame)]
            np.testing.assert_allclose(data.site_xpos[site], pose.translation, atol=1e-12)
            np.testing.assert_allclose(
                data.site_xmat[site].reshape(3, 3), pose.rotation, atol=1e-12
            )


def test_link_masses_urdf_and_manual():
    urdf = MujocoPlant(plane(0.0))
    manual = MujocoPlant(plane(0.0), settings=MujocoSettings(inertia="manual"))
    for name, mass in MANUAL_MASSES.items():
        a, b = urdf.model.body(name), manual.model.body(name)
        assert manual.model.body_mass[b.id] == pytest.approx(mass)
        ratio = mass / urdf.model.body_mass[a.id]
        np.testing.assert_allclose(  # same centre of mass, tensor scaled by the mass ratio
            manual.model.body_inertia[b.id], ratio * urdf.model.body_inertia[a.id], rtol=1e-9
        )
        np.testing.assert_allclose(manual.model.body_ipos[b.id], urdf.model.body_ipos[a.id])
    arm = [urdf.model.body(n).id for n in MANUAL_MASSES]
    assert urdf.model.body_mass[arm].sum() + 1.6185 == pytest.approx(31.9, abs=0.05)
    tool = [urdf.model.body("tool").id, urdf.model.body("tip").id]
    assert urdf.model.body_mass[tool].sum() == pytest.approx(1.2)


def test_is_a_plant(air_plant):
    assert isinstance(air_plant, Plant)
    obs = air_plant.reset(FR5_HOME)
    assert obs.t == 0.0 and obs.q.shape == (6,) and obs.wrench.shape == (6,)
    obs = air_plant.step(FR5_HOME)
    assert obs.t == pytest.approx(air_plant.dt)
    assert air_plant.truth.force_normal == 0.0 and air_plant.truth.stiffness == 0.0


# ---- F/T sensor: sign, frame, payload ---------------------------------------------------------


def test_sensor_reads_the_tool_weight_in_our_convention(air_plant):
    mass, com = air_plant.payload
    assert mass == pytest.approx(1.2)
    obs = air_plant.reset(FR5_HOME)  # tool straight down: its weight along the tool +z
    np.testing.assert_allclose(obs.wrench, [0, 0, mass * G, 0, 0, 0], atol=1e-9)
    rng = np.random.default_rng(1)
    poses = [FR5_HOME + rng.uniform(-0.6, 0.6, 6) for _ in range(5)]
    data = mujoco.MjData(air_plant.model)
    for q, reading in zip(poses, air_plant.static_readings(poses), strict=True):
        data.qpos[air_plant.index.arm_qpos] = q
        mujoco.mj_kinematics(air_plant.model, data)
        R = data.site_xmat[air_plant.index.sensor_site].reshape(3, 3)
        weight = R.T @ np.array([0.0, 0.0, -mass * G])  # gravity on the tool, sensor frame
        np.testing.assert_allclose(reading[:3], weight, atol=1e-9)
        np.testing.assert_allclose(reading[3:], np.cross(com, weight), atol=1e-9)


def test_sensor_reads_the_inertia_of_the_motion_that_happened(air_plant):
    """In motion the reading is the tool's weight less m a, a of the motion MuJoCo integrated.

    A 50 Hz wrist oscillation in the air: the force on the tool (tool body and sprung tip,
    world axes) against (m_tool + m_tip) (g - a) of their common centre of mass, ``a`` its
    second difference over the period. MuJoCo's own sensors, evaluated with the explicit
    accelerations, read 6.7x this inertia under the damping-dominated servo.
    """
    m, d, ix = air_plant.model, air_plant.data, air_plant.index
    bodies = [ix.tip_body - 1, ix.tip_body]  # the tool, then its sprung tip
    masses = m.body_mass[bodies]
    assert masses.sum() == pytest.approx(air_plant.payload[0])
    q = FR5_HOME.copy()
    air_plant.reset(q)
    centres, forces = [], []
    for k in range(300):
        q[4] = FR5_HOME[4] + 0.002 * math.sin(2.0 * math.pi * 50.0 * k * air_plant.dt)
        obs = air_plant.step(q)
        R = d.site_xmat[ix.sensor_site].reshape(3, 3)
        centres.append(masses @ d.xipos[bodies] / masses.sum())
        forces.append(R @ obs.wrench[:3])
    centres, forces = np.array(centres), np.array(forces)
    a = np.diff(centres, 2, axis=0) / air_plant.dt**2
    expected = masses.sum() * (np.array([0.0, 0.0, -G]) - a)
    error = forces[2:] - expected
    swing = expected - expected.mean(axis=0)
    rows = slice(100, None)  # past the start's transient
    assert np.sqrt(np.mean(swing[rows] ** 2)) > 10.0  # [N] a motion with inertia to read
    assert np.sqrt(np.mean(error[rows] ** 2)) < 0.05 * np.sqrt(np.mean(swing[rows] ** 2))


def test_static_readings_identify_the_payload(air_plant):
    # least squares of F = R^T m g + b, M = c x F + b_M on the plant's own readings
    rng = np.random.default_rng(2)
    poses = [FR5_HOME + rng.uniform(-0.7, 0.7, 6) for _ in range(6)]
    readings = air_plant.static_readings(poses)
    data = mujoco.MjData(air_plant.model)
    rows_f, rhs_f, rows_m, rhs_m = [], [], [], []
    for q, w in zip(poses, readings, strict=True):
        data.qpos[air_plant.index.arm_qpos] = q
        mujoco.mj_kinematics(air_plant.model, data)
        g_s = data.site_xmat[air_plant.index.sensor_site].reshape(3, 3).T @ [0, 0, -G]
        rows_f.append(np.column_stack((g_s, np.eye(3))))
        rhs_f.append(w[:3])
        F = w[:3]
        skew = np.array([[0, F[2], -F[1]], [-F[2], 0, F[0]], [F[1], -F[0], 0]])  # c x F
        rows_m.append(np.column_stack((skew, np.eye(3))))
        rhs_m.append(w[3:])
    mass = np.linalg.lstsq(np.vstack(rows_f), np.concatenate(rhs_f), rcond=None)[0][0]
    com = np.linalg.lstsq(np.vstack(rows_m), np.concatenate(rhs_m), rcond=None)[0][:3]
    assert mass == pytest.approx(air_plant.payload[0], rel=1e-9)
    np.testing.assert_allclose(com, air_plant.payload[1], atol=1e-9)


def test_static_readings_refuse_a_pose_in_contact(plane_plant):
    with pytest.raises(InvalidParameter, match="air"):
        plane_plant.static_readings([tool_down_joints(plane_plant, (0.45, 0.0, 0.249))])


def test_pressing_reads_fz_negative_and_agrees_with_the_contacts(plane_plant):
    """The tool resting on the part: the reading drops by the contact force along the tool z."""
    air = plane_plant.static_readings([tool_down_joints(plane_plant, (0.45, 0.0, 0.26))])[0]
    plane_plant.reset(tool_down_joints(plane_plant, (0.45, 0.0, 0.2485)))  # 1.5 mm deep
    for _ in range(100):
        obs = plane_plant.step(tool_down_joints(plane_plant, (0.45, 0.0, 0.2485)))
    truth = plane_plant.truth
    assert truth.force_normal == pytest.approx(K_E * 0.0015, rel=0.01)
    assert truth.force_world[2] > 0.0  # the part pushes the tool up, out of the part
    assert truth.force_tool == pytest.approx(truth.force_normal, rel=1e-6)
    contact = obs.wrench - air
    assert contact[2] < 0.0  # pressing reads Fz < 0
    assert -contact[2] == pytest.approx(truth.force_tool, rel=1e-3)
    np.testing.assert_allclose(plane_plant.summed_contact_force(), truth.force_world, atol=1e-9)


def test_reading_goes_through_the_sensor_model():
    """bias + 2 ticks of delay on the site reading: the same pipeline as the kinematic plant."""
    bias = np.array([0.5, 0.0, -1.0, 0.0, 0.0, 0.1])
    sensor = ForceTorqueSensor(1e-3, bias=bias, delay_ticks=2)
    settings = MujocoSettings(servo_tau=0.004)
    plain, biased = (
        MujocoPlant(plane(), settings=settings),
        MujocoPlant(plane(), settings=settings, sensor=sensor),
    )
    q0 = tool_down_joints(plain, (0.45, 0.0, 0.26))
    first = biased.reset(q0)
    np.testing.assert_allclose(first.wrench, [0.5, 0, 1.2 * G - 1.0, 0, 0, 0.1], atol=1e-9)
    raw, read = [plain.reset(q0).wrench], [first.wrench]
    for k in range(1, 200):  # press down to 1 mm
        q = tool_down_joints(plain, (0.45, 0.0, 0.26 - 0.011 * min(1.0, k / 100)))
        raw.append(plain.step(q).wrench)
        read.append(biased.step(q).wrench)
    for k in range(3, 200):
        np.testing.assert_allclose(read[k], raw[k - 2] + bias, atol=1e-9)
    assert raw[-1][2] == pytest.approx(1.2 * G - K_E * 0.001, abs=0.1)
    with pytest.raises(InvalidParameter, match="sensor"):
        MujocoPlant(plane(), sensor=ForceTorqueSensor(8e-3))


# ---- contact stiffness, friction, surfaces ----------------------------------------------------


@pytest.mark.parametrize(
    "surface",
    [
        plane(),
        CylinderSection(0.3, T_world_part=part_at(0.25)),
        CylinderSection(0.3, convex=False, T_world_part=part_at(0.25)),
    ],
    ids=["plane", "cylinder", "trough"],
)
def test_measured_stiffness_is_the_set_one(surface):
    plant = MujocoPlant(surface, settings=MujocoSettings(contact_stiffness=K_E))
    result = measure_stiffness(plant)
    assert result.stiffness == pytest.approx(K_E, rel=0.05)
    assert result.stiffness == pytest.approx(K_E, rel=0.005)  # measured: -0.17 %, -0.03 %
    assert result.expected == pytest.approx(K_E, rel=1e-6)
    assert result.depth == pytest.approx(0.002, rel=0.01)


def test_stiffness_along_the_normal_of_a_part_tilted_under_the_tool_is_the_set_one():
    """The tip's spring along the tool is k_s cos^2(theta): along the normal the contact is k.

    ``k_s = k / (1 - k c)``: the stiffness asked for with the contact's own compliance ``c``
    taken off. As the kinematic plant's spring contact; held at k it would be k / cos^2 (+3 %
    at 10 deg).
    """
    surface = InclinedPlane.from_angle(math.radians(10.0), T_world_part=part_at(0.25))
    plant = MujocoPlant(surface)
    result = measure_stiffness(plant)
    assert result.expected == pytest.approx(K_E, rel=1e-6)
    assert result.stiffness == pytest.approx(K_E, rel=0.03)  # sphere vs point (+1.3 %)
    spring = plant.model.jnt_stiffness[plant.index.tip_joint]
    k_s = K_E / (1.0 - K_E * contact_compliance(plant.model, plant.index, plant.dt))
    assert spring == pytest.approx(k_s * math.cos(math.radians(10.0)) ** 2, rel=1e-3)


def test_the_tip_holds_the_misregistered_cylinder_when_the_tool_jitters():
    """Shaken at the control rate, the sprung tip stays on the part: no drop and rebound.

    ``freeform-misregistered``'s part (a cylinder of 0.3 m turned 5 degrees, the normal 11
    degrees off the tool), pressed to 20 N with 8000 N/m, then the wrist commanded +-0.3 mrad
    about its mean every tick (the orientation compliance's jitter on that scenario). A
    massless spring's force would follow ``k`` times the tip's depth (it moves +-0.08 N
    here); the sprung tip's force may differ from it by its own inertia, ``m_tip |a|`` with
    ``a`` the tool tip's acceleration, and by nothing else. A contact that let the tip go for
    one physics step read 0 N and then 44 N (measured before the contact's impedance was
    made flat with a 5 ms time constant: 0 to 43.9 N, 23.8 N off the spring's).
    """
    k, mass = 8000.0, 0.05
    T = part_at(0.15)
    T[:3, 3] = (0.45, -0.1, 0.15)
    turn = math.radians(5.0)
    T[:3, :3] = [
        [math.cos(turn), 0, math.sin(turn)],
        [0, 1, 0],
        [-math.sin(turn), 0, math.cos(turn)],
    ]
    surface = CylinderSection(0.3, (1.0, 0.0), True, T)
    plant = MujocoPlant(
        surface,
        (-0.05, 0.05, -0.05, 0.05),
        MujocoSettings(contact_stiffness=k, friction=0.2, tip_mass=mass),
    )
    p = surface.point_world(0.0, 0.03)
    n = surface.normal_world(p)
    top, bottom = p + [0.0, 0.0, 0.005], p - [0.0, 0.0, 0.0025 / n[2]]
    plant.reset(tool_down_joints(plant, top))
    for i in range(1, 201):
        s = 0.5 - 0.5 * math.cos(math.pi * i / 200)
        plant.step(tool_down_joints(plant, top + s * (bottom - top)))
    q = tool_down_joints(plant, bottom)
    for _ in range(100):
        plant.step(q)
    held = plant.truth.force_normal
    assert held == pytest.approx(20.0, rel=0.02)
    forces, springs, tips = [], [], []
    for i in range(200):
        jitter = np.zeros(6)
        jitter[3:5] = 3e-4 if i % 2 else -3e-4
        plant.step(q + jitter)
        truth = plant.truth
        forces.append(truth.force_normal)
        springs.append(-k * surface.signed_distance(np.array(truth.p_tip)))
        tips.append(truth.p_tip)
    forces, springs = np.array(forces), np.array(springs)
    acceleration = np.diff(np.array(tips), 2, axis=0) / plant.dt**2
    inertia = mass * float(np.linalg.norm(acceleration, axis=1).max())  # measured: 3.9 N
    assert np.ptp(springs) < 0.5  # the jitter barely moves a massless spring (0.16 N)
    assert forces.min() > 0.5 * held  # measured: 17.4 N
    assert np.abs(forces - springs).max() < inertia  # measured: 3.1 N


def test_height_fields_are_the_surface():
    """Sine and height map as MuJoCo height fields: the tip rests where the surface is."""
    sine = SineSurface(0.004, 0.08, phase=math.pi / 2, T_world_part=part_at(0.25))  # a crest
    hmap = HeightMap.from_function(
        lambda x, y: 0.01 * np.exp(-(x**2 + y**2) / 0.005),
        (0.2, 0.2),
        0.005,
        (-0.1, -0.1),
        T_world_part=part_at(0.25),
    )
    for surface in (sine, hmap):
        plant = MujocoPlant(surface)
        top = surface.point_world(0.0, 0.0)
        result = measure_stiffness(plant, top, depth=0.001)
        assert result.point[2] == pytest.approx(top[2], abs=1e-9)
        assert result.stiffness == pytest.approx(K_E, rel=0.02)


def test_friction_opposes_sliding_with_the_coulomb_law(plane_plant):
    z = 0.25 - 10.0 / K_E  # 10 N
    plane_plant.reset(tool_down_joints(plane_plant, (0.45, 0.0, z)))
    for k in range(300):
        obs = plane_plant.step(tool_down_joints(plane_plant, (0.45 + 0.02 * k * 1e-3, 0.0, z)))
    fx, fy, fz = plane_plant.truth.force_world
    assert fz == pytest.approx(10.0, rel=0.01)
    assert fx == pytest.approx(-0.3 * fz, rel=0.01)  # sliding along +x at 20 mm/s
    assert abs(fy) < 1e-3
    assert obs.wrench[0] == pytest.approx(fx, rel=0.01)  # sensor x = world x, tool down


def test_contact_damping_adds_b_times_the_pressing_speed():
    b, speed = 200.0, 0.01  # [N s/m], [m/s] into the part
    with pytest.raises(UnstableSettings, match="tip_mass"):  # b h / m = 4: it oscillates
        MujocoPlant(plane(), settings=MujocoSettings(contact_damping=b))
    settings = MujocoSettings(servo_tau=0.004, contact_damping=b, tip_mass=0.2)
    plant = MujocoPlant(plane(), settings=settings)
    z0 = 0.2495
    plant.reset(tool_down_joints(plant, (0.45, 0.0, z0)))
    for k in range(1, 121):
        plant.step(tool_down_joints(plant, (0.45, 0.0, z0 - speed * k * 1e-3)))
        if k > 60:  # the servo lag has settled into the ramp
            depth = 0.25 - plant.truth.p_tip[2]
            assert plant.truth.force_normal == pytest.approx(K_E * depth + b * speed, abs=0.1)


def test_time_varying_stiffness_follows_the_law():
    law = PaperStiffness(6000.0, 2000.0, 0.4)
    plant = MujocoPlant(plane(), settings=MujocoSettings(contact_stiffness=law))
    q = tool_down_joints(plant, (0.45, 0.0, 0.248))
    plant.reset(q)
    for k in range(400):
        plant.step(q)
        truth = plant.truth
        depth = 0.25 - truth.p_tip[2]
        if k > 20:
            # the law at the start of the period acted over it
            assert truth.force_normal == pytest.approx(law(k * 1e-3, None) * depth, rel=0.01)


# ---- the joint servo ---------------------------------------------------------------------------


@pytest.mark.parametrize("tau", [0.004, 0.02])
def test_step_response_of_each_joint_is_the_lag(air_plant, tau):
    plant = (
        air_plant
        if tau == 0.004
        else MujocoPlant(plane(0.0), settings=MujocoSettings(servo_tau=tau))
    )
    for joint in range(6):
        response = measure_step_response(plant, joint)
        assert response.t63 == pytest.approx(tau, rel=0.2), joint
        assert response.t63 == pytest.approx(tau, rel=0.05), joint  # measured: +3 %, +0.7 %
        assert response.overshoot < 0.02
        assert response.final == pytest.approx(1.0, abs=0.01)


def test_tracking_matches_the_kinematic_lag(air_plant):
    dt, q0 = air_plant.dt, FR5_HOME
    air_plant.reset(q0)
    servo = JointServo(dt, q0, kind="lag", tau=air_plant.settings.tau)
    amplitude = np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
    gap, lag = np.zeros(6), np.zeros(6)
    for k in range(1, 701):
        t = k * dt
        q_cmd = q0 + amplitude * math.sin(2 * math.pi * t) * (1.0 - math.exp(-t / 0.05))
        q, q_lag = air_plant.step(q_cmd).q, servo.step(q_cmd)
        gap, lag = np.maximum(gap, np.abs(q - q_lag)), np.maximum(lag, np.abs(q_cmd - q_lag))
    assert np.all(gap < 0.05 * lag)  # measured: 1-2.4 % of the lag itself


def test_servo_delay_holds_the_command(air_plant):
    plant = MujocoPlant(plane(0.0), settings=MujocoSettings(servo_tau=0.004, servo_delay_ticks=3))
    plant.reset(FR5_HOME)
    q_cmd = FR5_HOME + 0.001
    moved = [float(np.max(np.abs(plant.step(q_cmd).q - FR5_HOME))) for _ in range(5)]
    assert max(moved[:3]) < 1e-9 and moved[3] > 1e-5


def test_dynamics_agree_with_the_kinematic_plant_pressing_10_newtons():
    """Same joint trajectory into the MuJoCo plant and a kinematic model (lag + FK + spring)."""
    settings = MujocoSettings(servo_tau=0.004, friction=0.2)
    plant = MujocoPlant(plane(), settings=settings)
    robot = load_fr5()
    contact = SpringContact(plane(), K_E, friction=0.2)
    z_press = 0.25 - 10.0 / K_E
    start = np.array((0.42, 0.0, 0.253))
    q0 = tool_down_joints(plant, start)
    plant.reset(q0)
    servo = JointServo(settings.dt, q0, kind="lag", tau=settings.tau)
    tip_id = robot.frame_id("tool_tip")
    previous, diffs, forces = None, [], []
    for k in range(900):
        s = min(1.0, k / 300)
        x = 0.42 + max(0.0, (k - 300) * 1e-3) * 0.05
        q_cmd = tool_down_joints(plant, (x, 0.0, start[2] + s * (z_press - start[2])))
        plant.step(q_cmd)
        q_kin = servo.step(q_cmd)
        robot.update(q_kin)
        tip = np.array(robot.data.oMf[tip_id].translation)
        v = (0, 0, 0) if previous is None else (tip - previous) / settings.dt
        previous = tip
        f_kin = contact.wrench(k * settings.dt, tip, v).force_world
        if k >= 350:
            diffs.append(np.array(plant.truth.force_world) - f_kin)
            forces.append(plant.truth.force_normal)
    diffs = np.array(diffs)
    assert np.mean(forces) == pytest.approx(10.0, rel=0.02)
    assert np.max(np.abs(diffs)) < 0.2  # [N], all three axes


def test_close_releases_the_model():
    plant = MujocoPlant(plane(0.0))
    plant.reset(FR5_HOME)
    plant.close()
    assert plant.model is None
    with pytest.raises(InvalidParameter, match="close"):
        plant.reset(FR5_HOME)


def test_truth_before_reset_is_none():
    assert MujocoPlant(plane(0.0)).truth == NO_TRUTH


def test_flange_wrench_is_what_mujocos_force_and_torque_sensors_compute(air_plant):
    """The plant writes the F/T sensors from cfrc_int itself; MuJoCo's own gives the same."""
    m, d, ix = air_plant.model, air_plant.data, air_plant.index
    air_plant.reset(FR5_HOME)
    rng = np.random.default_rng(3)
    for _ in range(5):
        air_plant.step(FR5_HOME + rng.uniform(-0.01, 0.01, 6))
        d.qacc[:] = rng.normal(size=m.nv)  # any acceleration: the two must agree on it
        mujoco.mj_rnePostConstraint(m, d)
        mujoco.mj_sensorAcc(m, d)
        own = d.sensordata[ix.force_adr : ix.force_adr + 6]
        np.testing.assert_allclose(air_plant.flange_wrench(), own, rtol=0.0, atol=1e-9)
