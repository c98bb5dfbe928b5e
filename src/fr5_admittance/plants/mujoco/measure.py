"""Measurements on a :class:`~.mujoco.MujocoPlant`: contact stiffness and joint step responses.

Both drive the plant only through its public protocol (``reset``/``step``) and read its
truth, so they measure what a run would see. The FR5's closed-form tool-down configurations
(:func:`~fr5_admittance.robot.fr5_tool_down_configuration`) place the tool.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..._checks import count, finite_array, positive
from ...errors import InvalidParameter
from ...robot.fr5 import FR5_HOME, fr5_tool_down_configuration

__all__ = [
    "StepResponse",
    "StiffnessMeasurement",
    "measure_step_response",
    "measure_stiffness",
    "tool_down_joints",
]


def tool_down_joints(plant, p_tip_world: object) -> np.ndarray:
    """FR5 joints [rad] with the tool pointing straight down and its tip at ``p_tip_world``."""
    p = finite_array("p_tip_world", p_tip_world, (3,))
    return fr5_tool_down_configuration(p + np.array([0.0, 0.0, plant.tool.offset]))


@dataclass(frozen=True)
class StiffnessMeasurement:
    """A static press.

    Attributes:
        stiffness: normal force / penetration [N/m].
        force: the mean normal force [N].
        depth: the mean penetration of the (undeflected) tip into the surface [m].
        point: the surface point pressed (3,) [m], world.
        expected: the plant's own stiffness there (``Truth.stiffness``) [N/m].
    """

    stiffness: float
    force: float
    depth: float
    point: tuple[float, float, float]
    expected: float


def measure_stiffness(
    plant,
    point: object = None,
    depth: float = 0.002,
    ramp: float = 0.2,
    hold: float = 0.1,
) -> StiffnessMeasurement:
    """Press the tool (pointing down) into the part at ``point`` and return the stiffness.

    The tip starts 5 mm above the point, descends vertically over ``ramp`` [s] until it is
    ``depth`` [m] deep along the surface normal, and holds for ``hold`` [s]; the force and
    the penetration (``-signed_distance`` of the tip) are averaged over the second half of
    the hold. The plant is reset (its state is lost).

    Args:
        plant: a :class:`~.mujoco.MujocoPlant`.
        point: a world point on (or above) the surface [m]; ``None``: the part frame origin's
            point on the surface.
        depth: the penetration to press to [m].
        ramp: descent time [s].
        hold: hold time [s].
    """
    surface = plant.surface
    depth = positive("depth", depth, "m")
    if point is None:
        point = surface.point_world(0.0, 0.0)
    p = surface.project(finite_array("point", point, (3,)))
    n = surface.normal_world(p)
    if n[2] < 0.5:
        raise InvalidParameter("point", p.tolist(), "a point where the surface faces up")
    top = p + np.array([0.0, 0.0, 0.005])
    bottom = p - np.array([0.0, 0.0, depth / n[2]])
    plant.reset(tool_down_joints(plant, top))
    ramp_ticks = max(1, round(positive("ramp", ramp, "s") / plant.dt))
    hold_ticks = max(2, round(positive("hold", hold, "s") / plant.dt))
    for k in range(1, ramp_ticks + 1):
        s = 0.5 - 0.5 * math.cos(math.pi * k / ramp_ticks)  # smooth start and stop
        plant.step(tool_down_joints(plant, top + s * (bottom - top)))
    q_hold = tool_down_joints(plant, bottom)
    forces, depths, expected = [], [], []
    for k in range(hold_ticks):
        plant.step(q_hold)
        if k >= hold_ticks // 2:
            truth = plant.truth
            forces.append(truth.force_normal)
            depths.append(-surface.signed_distance(np.array(truth.p_tip)))
            expected.append(truth.stiffness)
    force, pressed = float(np.mean(forces)), float(np.mean(depths))
    if not pressed > 0.0 or not force > 0.0:
        raise InvalidParameter("point", p.tolist(), "a point the tool can press", "no contact")
    return StiffnessMeasurement(
        force / pressed, force, pressed, tuple(p.tolist()), float(np.mean(expected))
    )


@dataclass(frozen=True)
class StepResponse:
    """One joint's response to a small step of its command.

    Attributes:
        joint: the joint index (0..5).
        step: the step [rad].
        t63: time to 63 % of the step [s] (linear between ticks).
        overshoot: the largest excursion past the step, as a fraction of it.
        final: where the joint is at the end, as a fraction of the step.
        coupling: the largest motion of any other joint, as a fraction of the step.
    """

    joint: int
    step: float
    t63: float
    overshoot: float
    final: float
    coupling: float


def measure_step_response(
    plant,
    joint: int,
    step: float = 1e-3,
    q0: object = None,
    duration: float | None = None,
) -> StepResponse:
    """Step joint ``joint``'s command by ``step`` [rad] from rest at ``q0`` and time it.

    Args:
        plant: a :class:`~.mujoco.MujocoPlant` (reset here; pick ``q0`` with the tool in
            the air).
        joint: 0..5.
        step: the step [rad] (small, so the response is the linear loop's).
        q0: the joints to start from [rad]; ``None``: :data:`~fr5_admittance.robot.FR5_HOME`.
        duration: how long to record [s]; ``None``: ``8 * tau``.
    """
    joint = count("joint", joint, 0)
    if joint >= 6:
        raise InvalidParameter("joint", joint, "0..5")
    q0 = np.array(FR5_HOME if q0 is None else finite_array("q0", q0, (6,)), dtype=float)
    tau = plant.settings.tau
    duration = 8.0 * tau if duration is None else positive("duration", duration, "s")
    plant.reset(q0)
    q_cmd = q0.copy()
    q_cmd[joint] += step
    ticks = max(2, math.ceil(duration / plant.dt))
    y, others = [0.0], 0.0
    for _ in range(ticks):
        q = plant.step(q_cmd).q
        y.append((q[joint] - q0[joint]) / step)
        others = max(others, float(np.max(np.abs(np.delete(q - q0, joint)))) / abs(step))
    y = np.array(y)
    level = 1.0 - math.exp(-1.0)
    above = np.flatnonzero(y >= level)
    if above.size == 0 or above[0] == 0:
        t63 = math.nan
    else:
        i = int(above[0])
        t63 = plant.dt * (i - 1 + (level - y[i - 1]) / (y[i] - y[i - 1]))
    return StepResponse(joint, step, t63, float(y.max() - 1.0), float(y[-1]), others)
