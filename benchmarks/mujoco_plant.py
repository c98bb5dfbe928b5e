"""Measured numbers of the MuJoCo plant (``python benchmarks/mujoco_plant.py [--json]``).

Not a test. Prints: the effective contact stiffness on a plane, a cylinder and a trough; the
joint step-response time constants; the real-time factor of a 1 kHz control / 1 ms physics
polishing-like run (physics vs the rest); the agreement of forces with a kinematic model fed
the same joint trajectory, pressing 10 N on a plane and sliding.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from fr5_admittance.plants.mujoco import MujocoPlant, MujocoSettings
from fr5_admittance.plants.mujoco.measure import (
    measure_step_response,
    measure_stiffness,
    tool_down_joints,
)
from fr5_admittance.robot import load_fr5
from fr5_admittance.sim.servo import JointServo
from fr5_admittance.world import CylinderSection, Plane, SpringContact

K_E = 6000.0  # [N/m]
G = 9.81  # [m/s^2]


def part_at(z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (0.45, 0.0, z)
    return T


def stiffness() -> dict:
    surfaces = {
        "plane": Plane(part_at(0.25)),
        "cylinder R=0.3": CylinderSection(0.3, T_world_part=part_at(0.25)),
        "trough R=0.3": CylinderSection(0.3, convex=False, T_world_part=part_at(0.25)),
    }
    rows = {}
    for name, surface in surfaces.items():
        result = measure_stiffness(MujocoPlant(surface, settings=MujocoSettings()))
        rows[name] = {
            "k_set_N_per_m": K_E,
            "k_measured_N_per_m": result.stiffness,
            "error_percent": 100.0 * (result.stiffness / K_E - 1.0),
            "force_N": result.force,
            "depth_mm": 1e3 * result.depth,
        }
    return rows


def step_responses() -> dict:
    rows = {}
    for dt, tau in ((1e-3, 0.0), (1e-3, 0.004), (1e-3, 0.02), (8e-3, 0.032)):
        plant = MujocoPlant(Plane(part_at(0.0)), settings=MujocoSettings(dt=dt, servo_tau=tau))
        tau_used = plant.settings.tau
        responses = [measure_step_response(plant, j) for j in range(6)]
        rows[f"dt={dt * 1e3:g} ms, tau={tau_used * 1e3:g} ms"] = {
            "t63_ms": [round(1e3 * float(r.t63), 3) for r in responses],
            "t63_over_tau": [round(float(r.t63) / tau_used, 3) for r in responses],
            "overshoot_percent": [round(100 * max(0.0, r.overshoot), 3) for r in responses],
            "coupling_percent": [round(100 * r.coupling, 1) for r in responses],
            "kp_N_m_per_rad": [round(float(k)) for k in plant.kp],
            "kv_N_m_s_per_rad": [round(float(k), 1) for k in plant.kv],
        }
    return rows


def polishing_commands(plant: MujocoPlant, seconds: float, feed: float = 0.02) -> list:
    """Tool down: 0.3 s onto the part to 10 N, then back and forth along x at ``feed``."""
    z_press = 0.25 - 10.0 / K_E
    ticks = round(seconds / plant.dt)
    commands = []
    for k in range(ticks):
        t = k * plant.dt
        s = min(1.0, t / 0.3)
        z = 0.252 + s * (z_press - 0.252)
        travel = max(0.0, t - 0.3) * feed
        x = 0.40 + (travel % 0.1 if int(travel / 0.1) % 2 == 0 else 0.1 - travel % 0.1)
        commands.append(tool_down_joints(plant, (x, 0.0, z)))
    return commands


def real_time(dt: float = 1e-3, timestep: float = 1e-3, seconds: float = 5.0) -> dict:
    import mujoco

    settings = MujocoSettings(dt=dt, timestep=timestep, servo_tau=0.004, friction=0.2)
    plant = MujocoPlant(Plane(part_at(0.25)), settings=settings)
    commands = polishing_commands(plant, seconds)
    plant.reset(commands[0])
    start = time.perf_counter()
    for q in commands:
        plant.step(q)
    wall = time.perf_counter() - start
    # the physics alone: the same commands, bare mj_step calls on a fresh state
    plant.reset(commands[0])
    m, d = plant.model, plant.data
    start = time.perf_counter()
    for q in commands:
        d.ctrl[:] = q
        for _ in range(settings.substeps):
            mujoco.mj_step(m, d)
    physics = time.perf_counter() - start
    ticks = len(commands)
    return {
        "control_period_ms": 1e3 * dt,
        "physics_step_ms": 1e3 * timestep,
        "simulated_s": ticks * dt,
        "wall_s": wall,
        "real_time_factor": ticks * dt / wall,
        "per_tick_us": 1e6 * wall / ticks,
        "physics_us_per_tick": 1e6 * physics / ticks,
        "rest_us_per_tick": 1e6 * (wall - physics) / ticks,
        "physics_share_percent": 100.0 * physics / wall,
        "mean_normal_force_N": plant.truth.force_normal,
    }


def agreement(dt: float = 1e-3, tau: float = 0.004, seconds: float = 3.0) -> dict:
    """MuJoCo vs the kinematic model (lag servo + FK + spring contact) on the same commands."""
    friction = 0.2
    settings = MujocoSettings(dt=dt, servo_tau=tau, friction=friction)
    plant = MujocoPlant(Plane(part_at(0.25)), settings=settings)
    robot = load_fr5()
    tip_id, sensor_id = robot.frame_id("tool_tip"), robot.frame_id("ft_sensor")
    contact = SpringContact(Plane(part_at(0.25)), K_E, friction=friction)
    commands = polishing_commands(plant, seconds)
    plant.reset(commands[0])
    servo = JointServo(dt, commands[0], kind="lag", tau=settings.tau)
    mass, com = plant.payload
    previous = None
    rows = []
    for k, q_cmd in enumerate(commands):
        obs = plant.step(q_cmd)
        q_kin = servo.step(q_cmd)
        robot.update(q_kin)
        tip = np.array(robot.data.oMf[tip_id].translation)
        v = (0.0, 0.0, 0.0) if previous is None else (tip - previous) / dt
        previous = tip
        state = contact.wrench((k + 1) * dt, tip, v)
        # payload compensation of the MuJoCo reading with the true payload, at its own pose
        robot.update(obs.q)
        R = robot.data.oMf[sensor_id].rotation
        weight = R.T @ np.array([0.0, 0.0, -mass * G])
        pressing_mj = -(obs.wrench[2] - weight[2])
        R_kin = np.array(robot.data.oMf[sensor_id].rotation)
        pressing_kin = -(R_kin.T @ state.force_world)[2]
        truth = plant.truth
        rows.append(
            (
                (k + 1) * dt,
                truth.force_normal,
                state.normal_force,
                *(np.array(truth.force_world) - state.force_world),
                pressing_mj,
                pressing_kin,
            )
        )
    a = np.array(rows)
    sliding = a[a[:, 0] > 0.6]  # pressed and sliding
    return {
        "control_period_ms": 1e3 * dt,
        "servo_tau_ms": 1e3 * settings.tau,
        "mean_normal_force_mujoco_N": float(sliding[:, 1].mean()),
        "mean_normal_force_kinematic_N": float(sliding[:, 2].mean()),
        "normal_force_rms_diff_N": float(np.sqrt(np.mean((sliding[:, 1] - sliding[:, 2]) ** 2))),
        "normal_force_max_diff_N": float(np.max(np.abs(sliding[:, 1] - sliding[:, 2]))),
        "force_world_max_diff_N": float(np.max(np.abs(sliding[:, 3:6]))),
        "approach_max_diff_N": float(
            np.max(np.abs(a[a[:, 0] <= 0.6][:, 1] - a[a[:, 0] <= 0.6][:, 2]))
        ),
        "sensor_pressing_rms_diff_N": float(np.sqrt(np.mean((sliding[:, 6] - sliding[:, 7]) ** 2))),
        "sensor_pressing_max_diff_N": float(np.max(np.abs(sliding[:, 6] - sliding[:, 7]))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--seconds", type=float, default=5.0, help="length of the timed run [s]")
    args = parser.parse_args()
    import mujoco

    results = {
        "mujoco_version": mujoco.__version__,
        "stiffness": stiffness(),
        "step_response": step_responses(),
        "real_time": {
            "1 kHz control, 1 ms physics": real_time(1e-3, 1e-3, args.seconds),
            "125 Hz control, 1 ms physics": real_time(8e-3, 1e-3, args.seconds),
        },
        "agreement_10N_plane": {
            "dt=1 ms": agreement(1e-3, 0.004),
            "dt=8 ms": agreement(8e-3, 0.004),
        },
    }
    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"MuJoCo {results['mujoco_version']}")
    print("\nEffective contact stiffness (static press, 2 mm):")
    for name, row in results["stiffness"].items():
        print(
            f"  {name:16s} set {row['k_set_N_per_m']:.0f} N/m  measured "
            f"{row['k_measured_N_per_m']:.1f} N/m ({row['error_percent']:+.2f} %)  "
            f"{row['force_N']:.2f} N at {row['depth_mm']:.3f} mm"
        )
    print("\nJoint step responses (j1..j6), small steps from home:")
    for name, row in results["step_response"].items():
        print(f"  {name}: t63 = {row['t63_ms']} ms")
        print(f"      t63/tau = {row['t63_over_tau']}, overshoot % = {row['overshoot_percent']}")
        print(f"      other joints moved (% of step) = {row['coupling_percent']}")
    print("\nReal-time factor, polishing-like run (press 10 N, slide 20 mm/s, mu = 0.2):")
    for name, row in results["real_time"].items():
        print(
            f"  {name}: {row['real_time_factor']:.1f}x real time, {row['per_tick_us']:.1f} us "
            f"per tick = physics {row['physics_us_per_tick']:.1f} us "
            f"({row['physics_share_percent']:.0f} %) + the rest {row['rest_us_per_tick']:.1f} us"
        )
    print("\nAgreement with the kinematic model (same joint commands, 10 N on a plane):")
    for name, row in results["agreement_10N_plane"].items():
        print(
            f"  {name}, tau {row['servo_tau_ms']:g} ms: mean Fn "
            f"{row['mean_normal_force_mujoco_N']:.3f} vs {row['mean_normal_force_kinematic_N']:.3f}"
            " N; Fn diff rms "
            f"{row['normal_force_rms_diff_N']:.4f} max {row['normal_force_max_diff_N']:.4f} N; "
            f"force vector max diff {row['force_world_max_diff_N']:.4f} N; approach max diff "
            f"{row['approach_max_diff_N']:.3f} N; payload-compensated sensor vs kinematic rms "
            f"{row['sensor_pressing_rms_diff_N']:.4f} max {row['sensor_pressing_max_diff_N']:.4f} N"
        )


if __name__ == "__main__":
    main()
