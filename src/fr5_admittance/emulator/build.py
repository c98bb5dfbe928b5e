"""An emulated FR5 from a scenario's settings: the plant the scenario names, at its start.

:func:`emulator_for` builds the run a scenario describes (with ``plant.kind`` any simulated
plant: ``kinematic``, or another registered one) and puts its plant behind an
:class:`~.controller.EmulatedFr5`, standing at the run's start pose, with the model's joint
limits as the controller's soft limits. Emulate the scenario and settings the driver is run
with: the emulated part, contact and sensor are the scenario's.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..config import Config
from ..errors import InvalidParameter
from .controller import EmulatedFr5
from .faults import ScheduledFault

__all__ = ["emulator_for"]


def emulator_for(
    config: Config,
    q_start: Sequence[float] | None = None,
    faults: Iterable[ScheduledFault] = (),
    address: str = "127.0.0.1",
) -> EmulatedFr5:
    """Return an emulated FR5 over the plant of ``config`` (see the module doc).

    Args:
        config: checked settings of a whole-arm scenario (``plant.kind`` a simulated plant).
        q_start: joints the arm stands at [rad]; ``None``: the run's start pose.
        faults: the fault schedule.
        address: what ``GetControllerIP`` reports.

    Raises:
        InvalidParameter: ``plant.kind`` is a plant paced in wall-clock time (a real robot),
            or ``q_start`` is not one value per joint inside the limits.
    """
    from ..sim.scenario import build

    runner = build(config)
    plant = runner.plant
    if getattr(plant, "wall_clock", False):
        raise InvalidParameter(
            "plant.kind", config["plant.kind"], "a simulated plant to emulate (e.g. 'kinematic')"
        )
    limits = runner.robot.limits
    soft = np.column_stack((limits.lower, limits.upper))
    q = runner.q0 if q_start is None else np.asarray(q_start, dtype=float)
    if q.shape != limits.lower.shape or np.any(q < limits.lower) or np.any(q > limits.upper):
        raise InvalidParameter(
            "start joints",
            np.round(np.degrees(q), 3).tolist(),
            f"{limits.lower.size} joint angles inside the joint limits [deg]",
        )
    return EmulatedFr5(plant, config["sim.dt"], q, soft, faults, address)
