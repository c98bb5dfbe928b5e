"""The kinematic plant: the servo model, FK of the actual joints, a spring contact, a sensor.

The world the controller was designed on: the joints follow the command through a servo
model (ideal, or a first-order lag, with a transport delay); the tool tip of the actual
joints meets the real surface through a unilateral spring with damping and friction; the
contact's wrench, carried to the sensor, is read by the F/T sensor model (noise, bias, drift,
delay, low-pass). Its truth is the spring's force and the actual tip.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from ..config import setting
from ..robot import RobotModel
from ..robot.tool import PolishingTool
from ..sim.sensor import ForceTorqueSensor
from ..sim.servo import JointServo
from ..world import HardSpot, PaperStiffness, SpringContact, wrench_about
from .plant import Observation, Truth, new_observation, new_truth
from .registry import register_plant

#: Standard gravity [m/s^2] (the value MuJoCo and Pinocchio use).
STANDARD_GRAVITY = 9.81

__all__ = ["KinematicPlant", "contact_from", "sensor_from", "servo_from", "stiffness_from"]


class KinematicPlant:
    """Servo, kinematics, spring contact and F/T sensor (see the module doc).

    Args:
        robot: the arm's model (the plant keeps its own kinematics data).
        contact: the spring contact on the real surface.
        sensor: the F/T sensor model (``sensor.corrupt`` injects faults).
        servo: the joint servo model.
        dt: control period [s].
        tool_frame: the frame of the tool tip (where the contact acts).
        sensor_frame: the frame of the F/T sensor.
        tool_weight: ``(mass [kg], centre of mass (3,) [m] in the sensor frame)`` of the tool
            below the sensor, whose weight and inertia the reading then includes as a real
            sensor's does: ``m g - m a``, ``a`` the centre of mass's acceleration (its second
            difference over the period, the actual joints' kinematics; the tool's rotational
            inertia left out); ``None``: the reading is the contact alone.
    """

    def __init__(
        self,
        robot: RobotModel,
        contact: SpringContact,
        sensor: ForceTorqueSensor,
        servo: JointServo,
        dt: float,
        tool_frame: str = "tool_tip",
        sensor_frame: str = "ft_sensor",
        tool_weight: tuple[float, object] | None = None,
    ) -> None:
        self.robot, self.contact, self.sensor, self.servo = robot, contact, sensor, servo
        self.tool_weight = None
        if tool_weight is not None:
            mass, com = tool_weight
            self.tool_weight = (float(mass), np.array(com, dtype=float).reshape(3))
        self.dt = dt
        self._model = robot.model
        self._data = robot.model.createData()
        self._tool_id = robot.frame_id(tool_frame)
        self._sensor_id = robot.frame_id(sensor_frame)
        self.truth: Truth | None = None
        self._k = 0
        self.metadata = {
            "plant": "kinematic",
            "servo": servo.kind,
            "tool_weight_kg": None if self.tool_weight is None else self.tool_weight[0],
        }

    def _frames(self, q: np.ndarray) -> None:
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateFramePlacement(self._model, self._data, self._tool_id)
        pin.updateFramePlacement(self._model, self._data, self._sensor_id)

    def reset(self, q0: np.ndarray) -> Observation:
        """Put the joints at rest at ``q0`` [rad]; return the reading at time 0."""
        self.servo.reset(q0)
        self._q = np.array(q0, dtype=float)
        self._k = 0
        self._frames(self._q)
        # live views into the kinematics data: every FK refreshes them
        tool, sensor = self._data.oMf[self._tool_id], self._data.oMf[self._sensor_id]
        self._p_tip, self._R_tool = tool.translation, tool.rotation
        self._p_sensor, self._R_sensor = sensor.translation, sensor.rotation
        self._previous = self._p_tip.tolist()
        if self.tool_weight is None:
            self.sensor.reset()
        else:  # the delay line and filter start holding the weight, as at rest
            self._com_history = [self._com()] * 2
            f, m = np.split(np.array(self._weight()), 2)
            R = self._R_sensor
            self.sensor.reset(np.concatenate((R.T @ f, R.T @ m)))
        return self._observe()

    def _com(self) -> np.ndarray:
        """The tool's centre of mass in the world [m]."""
        return self._p_sensor + self._R_sensor @ self.tool_weight[1]

    def _weight(self) -> tuple[float, ...]:
        """The tool's weight as a wrench (world axes, about the sensor) [N, N m]."""
        weight = (0.0, 0.0, -self.tool_weight[0] * STANDARD_GRAVITY)
        return wrench_about(weight, self._com(), self._p_sensor)

    def _tool_load(self) -> tuple[float, ...]:
        """Weight less inertia, ``m g - m a`` (world axes, about the sensor) [N, N m]."""
        mass = self.tool_weight[0]
        c = self._com()
        c1, c2 = self._com_history
        self._com_history = [c, c1]
        a = (c - 2.0 * c1 + c2) / (self.dt * self.dt)
        ax, ay, az = a.tolist()
        load = (-mass * ax, -mass * ay, -mass * (az + STANDARD_GRAVITY))
        return wrench_about(load, c, self._p_sensor)

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Send ``q_cmd`` [rad] to the servo for one period; return the next reading."""
        self._q = self.servo.step(q_cmd)
        self._k += 1
        return self._observe()

    def _observe(self) -> Observation:
        t = self._k * self.dt
        model, data = self._model, self._data  # _frames(), inline: once a tick
        pin.forwardKinematics(model, data, self._q)
        pin.updateFramePlacement(model, data, self._tool_id)
        pin.updateFramePlacement(model, data, self._sensor_id)
        x, y, z = tip = self._p_tip.tolist()
        px, py, pz = self._previous
        inv_dt = 1.0 / self.dt
        v_tip = ((x - px) * inv_dt, (y - py) * inv_dt, (z - pz) * inv_dt)
        self._previous = tip
        state = self.contact.wrench(t, self._p_tip, v_tip)
        wrench = wrench_about(state.force_world, tip, self._p_sensor)
        (_, _, zx), (_, _, zy), (_, _, zz) = self._R_tool.tolist()
        along_tool = -(wrench[0] * zx + wrench[1] * zy + wrench[2] * zz)
        if self.tool_weight is not None:  # the sensor reads the tool, the part does not
            wrench = tuple(a + b for a, b in zip(wrench, self._tool_load(), strict=True))
        reading = self.sensor.measure(wrench, self._R_sensor)
        self.truth = new_truth(
            (
                state.force_world,
                state.normal_force,
                along_tool,
                state.stiffness,
                tip,
                state.normal_world,
            )
        )
        return new_observation((t, self._q, reading, None))

    def close(self) -> None:
        """Nothing to release."""


def contact_from(settings: Mapping[str, Any], workpiece) -> SpringContact:
    """Return the spring contact of the settings on the workpiece's real surface."""
    return SpringContact(
        workpiece.actual,
        stiffness_from(settings, workpiece),
        settings["env.damping"],
        settings["env.friction"],
    )


def stiffness_from(settings: Mapping[str, Any], workpiece):
    """Return the contact stiffness law ``k(t, p)`` [N/m] of the settings (``env.*``)."""
    stiffness = PaperStiffness(
        settings["env.stiffness"],
        settings["env.stiffness_amplitude"],
        settings["env.stiffness_period"],
    )
    if settings["env.hard_spot_factor"] != 1.0:
        stiffness = HardSpot(
            stiffness,
            (settings["env.hard_spot_s"], 0.0),
            settings["env.hard_spot_radius"],
            settings["env.hard_spot_factor"],
            workpiece.nominal.T_world_part,
        )
    return stiffness


def sensor_from(settings: Mapping[str, Any]) -> ForceTorqueSensor:
    """Return the F/T sensor model of the settings (``sensor.*``, ``sim.seed``)."""
    bias = np.zeros(6)
    bias[2] = -settings["sensor.bias"]  # a positive bias reads as extra pressing force (-F_z)
    return ForceTorqueSensor(
        settings["sim.dt"],
        noise_std_force=settings["sensor.noise_std"],
        bias=bias,
        delay_ticks=settings["sensor.delay_ticks"],
        cutoff_hz=settings["sensor.cutoff_hz"] or None,
        seed=settings["sim.seed"],
    )


def servo_from(settings: Mapping[str, Any], q0: np.ndarray) -> JointServo:
    """Return the joint servo model of the settings (``servo.*``), at rest at ``q0``."""
    return JointServo(
        settings["sim.dt"],
        q0,
        settings["servo.kind"],
        settings["servo.tau"] or None,
        settings["servo.delay_ticks"],
    )


def tool_weight_from(settings: Mapping[str, Any]) -> tuple[float, np.ndarray]:
    """The tool below the sensor: ``(mass [kg], centre of mass in the sensor frame [m])``."""
    inertia = PolishingTool(settings["robot.tool_offset"], settings["robot.tool_mass"]).inertia()
    return float(inertia.mass), np.array(inertia.lever)


def _build(settings: Mapping[str, Any], robot: RobotModel, workpiece) -> KinematicPlant:
    return KinematicPlant(
        robot,
        contact_from(settings, workpiece),
        sensor_from(settings),
        servo_from(settings, robot.home),
        settings["sim.dt"],
        tool_weight=tool_weight_from(settings) if settings["sensor.tool_weight"] else None,
    )


#: The settings only the kinematic plant reads.
KINEMATIC_SETTINGS = (
    setting(
        "sensor.tool_weight",
        False,
        "",
        "the reading includes the tool's weight and inertia (robot.tool_mass), as a real "
        "sensor's does",
        kind="bool",
    ),
)

register_plant(
    "kinematic",
    _build,
    KINEMATIC_SETTINGS,
    doc="kinematic arm, servo model, spring contact, F/T model",
    reads_tool_weight=lambda settings: bool(settings["sensor.tool_weight"]),
)
