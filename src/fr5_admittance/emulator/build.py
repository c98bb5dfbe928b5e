"""An emulated FR5 from a scenario's settings: the plant the scenario names, at its start.

:class:`EmulatedScenario` builds the run a scenario describes (with ``plant.kind`` any
simulated plant: ``kinematic``, or another registered one) once; each
:meth:`EmulatedScenario.emulator` puts a fresh plant of it behind an
:class:`~.controller.EmulatedFr5`, standing at the run's start pose, with the model's joint
limits as the controller's soft limits. Emulate the scenario and settings the driver is run
with: the emulated part, contact and sensor are the scenario's.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..config import Config
from ..errors import InvalidParameter
from ..plants.registry import PLANTS
from .controller import EmulatedFr5
from .faults import ScheduledFault

__all__ = ["EmulatedScenario", "emulator_for"]


class EmulatedScenario:
    """A scenario's arm, part and start pose, built once, to emulate (see the module doc).

    Args:
        config: checked settings of a whole-arm scenario (``plant.kind`` a simulated plant).

    Attributes:
        q0: the run's start pose [rad].
        soft_limits: the model's joint limits (n, 2) [rad].

    Raises:
        InvalidParameter: ``plant.kind`` is a plant paced in wall-clock time (a real robot).
    """

    def __init__(self, config: Config) -> None:
        from ..sim.scenario import build

        runner = build(config)
        if getattr(runner.plant, "wall_clock", False):
            raise InvalidParameter(
                "plant.kind",
                config["plant.kind"],
                "a simulated plant to emulate (e.g. 'kinematic')",
            )
        self.config, self.robot, self.workpiece = config, runner.robot, runner.workpiece
        self.q0 = runner.q0.copy()
        limits = runner.robot.limits
        self.soft_limits = np.column_stack((limits.lower, limits.upper))

    def emulator(
        self,
        q_start: Sequence[float] | None = None,
        faults: Iterable[ScheduledFault] = (),
        address: str = "127.0.0.1",
    ) -> EmulatedFr5:
        """Return an emulated FR5 over a fresh plant of the scenario.

        Args:
            q_start: joints the arm stands at [rad]; ``None``: the run's start pose.
            faults: the fault schedule.
            address: what ``GetControllerIP`` reports.

        Raises:
            InvalidParameter: ``q_start`` is not one value per joint inside the limits.
        """
        lower, upper = self.soft_limits[:, 0], self.soft_limits[:, 1]
        q = self.q0 if q_start is None else np.asarray(q_start, dtype=float)
        if q.shape != lower.shape or np.any(q < lower) or np.any(q > upper):
            raise InvalidParameter(
                "start joints",
                np.round(np.degrees(q), 3).tolist(),
                f"{lower.size} joint angles inside the joint limits [deg]",
            )
        plant = PLANTS.get(self.config["plant.kind"]).builder(
            self.config, self.robot, self.workpiece
        )
        return EmulatedFr5(plant, self.config["sim.dt"], q, self.soft_limits, faults, address)


def emulator_for(
    config: Config,
    q_start: Sequence[float] | None = None,
    faults: Iterable[ScheduledFault] = (),
    address: str = "127.0.0.1",
) -> EmulatedFr5:
    """Return an emulated FR5 over the plant of ``config`` (see :class:`EmulatedScenario`)."""
    return EmulatedScenario(config).emulator(q_start, faults, address)
