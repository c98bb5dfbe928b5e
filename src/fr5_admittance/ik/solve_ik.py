"""One IK step, once: a :class:`~.solver.DiffIK` built, stepped and dropped."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..robot import RobotModel
from .limits import Limit
from .settings import DEFAULT_SOLVER, VIOLATION_TOLERANCE
from .solver import DiffIK
from .tasks import Task

__all__ = ["solve_ik"]


def solve_ik(
    robot: RobotModel,
    tasks: Sequence[Task],
    limits: Sequence[Limit],
    dt: float,
    solver: str = DEFAULT_SOLVER,
    fallback: str | None = None,
    tolerance: float = VIOLATION_TOLERANCE,
    **settings: object,
) -> np.ndarray:
    """Return the joint velocity ``v`` [rad/s] for this period: a one-shot :class:`DiffIK`.

    The same QP, checks, clipping and fallback as a control loop's persistent IK (a
    non-finite ``v``, or one violating a limit by more than ``tolerance`` [rad/s], counts as
    a failure and ``fallback`` is tried; the accepted ``v`` is clipped to the box and stateful
    limits record it). A loop should keep a :class:`DiffIK` instead: it sets its backend up
    once and warm-starts it.

    Args:
        robot: the model, already updated at the current configuration.
        tasks: tasks to fulfil at (weighted) best.
        limits: limits to respect.
        dt: control period [s].
        solver: backend name (``"osqp"``, ``"proxqp"``, ``"daqp"``, any qpsolvers one).
        fallback: a second backend name tried when ``solver`` fails.
        tolerance: largest violation accepted before clipping [rad/s].
        settings: keyword settings for ``solver`` over our defaults.

    Raises:
        NoSolutionFound: every backend tried failed; ``.problem`` holds the QP.
    """
    ik = DiffIK(robot, tasks, limits, dt, solver, fallback, tolerance, dict(settings) or None)
    return ik.step().v
