"""Solve one IK step through qpsolvers, by backend name (any installed one)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import qpsolvers

from ..errors import NoSolutionFound
from ..robot import RobotModel
from .limits import Limit
from .problem import build_ik, violation
from .settings import DEFAULT_SOLVER, SOLVER_SETTINGS, VIOLATION_TOLERANCE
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
    """Return the joint velocity ``v`` [rad/s] for this period.

    Builds the QP (:func:`~fr5_admittance.ik.problem.build_ik`), solves it with ``solver``,
    and checks the answer: a non-finite ``v``, or one violating a limit by more than
    ``tolerance`` [rad/s], counts as a failure; then ``fallback`` (if given) is tried. The
    accepted ``v`` is clipped to the box, so limits hold exactly, and every limit records it
    (stateful limits such as :class:`AccelerationLimit` advance here).

    Args:
        robot: the model, already updated at the current configuration.
        tasks: tasks to fulfil at (weighted) best.
        limits: limits to respect.
        dt: control period [s].
        solver: qpsolvers backend name (``"osqp"``, ``"proxqp"``, ``"daqp"``, ...).
        fallback: a second backend name tried when ``solver`` fails.
        tolerance: largest violation accepted before clipping [rad/s].
        settings: keyword settings for the backends, over our defaults.

    Raises:
        NoSolutionFound: every backend tried failed; ``.problem`` holds the QP.
    """
    problem = build_ik(robot, tasks, limits, dt)
    reasons = []
    for name in [solver] if fallback is None else [solver, fallback]:
        kwargs = {**SOLVER_SETTINGS.get(name, {}), **settings}
        solution = qpsolvers.solve_problem(problem, solver=name, **kwargs)
        if not solution.found or solution.x is None:
            reasons.append(f"{name}: no solution found")
            continue
        v = np.asarray(solution.x, dtype=float)
        worst = violation(v, problem.lb, problem.ub, problem.G, problem.h)
        if worst > tolerance:
            reasons.append(f"{name}: violates a limit by {worst:.3g} rad/s")
            continue
        v = np.clip(v, problem.lb, problem.ub)
        for limit in limits:
            limit.record(v)
        return v
    raise NoSolutionFound(solver, problem, "; ".join(reasons))
