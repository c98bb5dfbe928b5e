"""What the controller stack drives: a plant steps one control period per joint command.

The stack (path, force controller, supervisor, IK) is the product; a plant is whatever turns
a joint command into what the sensors read one period later: the kinematic arm with a spring
contact, a physics engine, or the real FR5 through its controller. The stack sees only
:class:`Observation`; a plant's :class:`Truth` (the real contact force, the real tip) is
for metrics and logs, and the stack never reads it.

Sign and frame conventions: joints in rad; the wrench is what the environment exerts on the
tool, in the F/T sensor's frame, ``[Fx, Fy, Fz, Mx, My, Mz]`` [N, N m], moments about the
sensor origin; the tool's z axis points into the part, so pressing reads ``Fz < 0``.

A plant that talks to a machine (a robot controller) may end a run it cannot go on with by
raising :class:`PlantFault` from ``reset`` or ``step``: it names the run's status (one of
:data:`~fr5_admittance.status.PLANT_STATUSES`) and says why. A plant stepped against the wall
clock says so with a true ``wall_clock`` attribute (optional; a plant without one is stepped
as fast as it answers).
"""

from __future__ import annotations

from functools import partial
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

__all__ = ["NO_TRUTH", "TRUTH_CHANNELS", "Observation", "Plant", "PlantFault", "Truth"]


class Observation(NamedTuple):
    """What the stack reads at a tick.

    Attributes:
        t: time since the run started [s].
        q: measured joint positions (nq,) [rad].
        wrench: F/T reading (6,) in the sensor frame [N, N m] (see the module doc).
        dq: measured joint velocities (nq,) [rad/s] at the end of the period, for a plant
            that measures them (``None``: the stack differences the joints where it needs a
            velocity).
    """

    t: float
    q: np.ndarray
    wrench: np.ndarray
    dq: np.ndarray | None = None


class Truth(NamedTuple):
    """A plant's ground truth at the tick of its last observation (metrics only).

    Attributes:
        force_world: contact force on the tool (3,), world frame [N].
        force_normal: its normal part, >= 0, pressing positive [N].
        force_tool: the contact force along the tool's z axis, pressing positive [N].
        stiffness: contact stiffness at the contact [N/m] (0 out of contact).
        p_tip: the real tool-tip position (3,), world frame [m].
        normal: the real surface's outward normal (3,) nearest the tip, world frame (NaN
            for a plant that does not know it).
    """

    force_world: tuple[float, float, float]
    force_normal: float
    force_tool: float
    stiffness: float
    p_tip: tuple[float, float, float]
    normal: tuple[float, float, float] = (float("nan"),) * 3


#: ``new_observation((t, q, wrench, dq))`` and ``new_truth((...))``: the named tuples from
#: every field by position, for a plant's per-tick path. A NamedTuple's own constructor is a
#: Python-level call (about 1,200 instructions, a third of a percent of a whole-arm tick);
#: this is the C-level ``tuple.__new__`` it ends in.
new_observation = partial(tuple.__new__, Observation)
new_truth = partial(tuple.__new__, Truth)

#: Log channels of :class:`Truth`: name -> (shape per tick, unit), in its field order.
TRUTH_CHANNELS: dict[str, tuple[tuple[int, ...], str]] = {
    "force_world": ((3,), "N"),
    "force_normal": ((), "N"),
    "force_tool": ((), "N"),
    "stiffness": ((), "N/m"),
    "p_tip_true": ((3,), "m"),
    "normal_true": ((3,), ""),
}
#: The truth of a plant that has none (a real robot): NaN in every channel.
NO_TRUTH = Truth((float("nan"),) * 3, float("nan"), float("nan"), float("nan"), (float("nan"),) * 3)


class PlantFault(Exception):
    """A plant cannot go on: the run ends with ``status`` (the plant sends nothing more).

    Attributes:
        status: the run's status, e.g. ``"safety_stop"`` or ``"connection_lost"``.
        reason: what happened, in words (the machine's own code and its meaning, if any).
    """

    def __init__(self, status: str, reason: str) -> None:
        self.status, self.reason = status, reason
        super().__init__(f"{status}: {reason}")


@runtime_checkable
class Plant(Protocol):
    """A plant: reset to joints, then one control period per joint command.

    Attributes:
        dt: the control period it is stepped at [s].
        truth: :class:`Truth` at the last observation (``NO_TRUTH`` if it has none).
    """

    dt: float
    truth: Truth

    def reset(self, q0: np.ndarray) -> Observation:
        """Put the arm at rest at ``q0`` [rad] (time 0); return the first observation."""

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Command joints ``q_cmd`` [rad] for one period; return the observation after it."""

    def close(self) -> None:
        """Release what the plant holds (a connection, a physics model)."""
