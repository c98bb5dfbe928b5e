"""Solve one IK step through qpsolvers, by backend name (any installed one)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import qpsolvers
import scipy.sparse as sparse

from ..errors import NoSolutionFound
from ..robot import RobotModel
from .limits import Limit
from .problem import build_ik, violation
from .settings import DEFAULT_SOLVER, SOLVER_SETTINGS, VIOLATION_TOLERANCE
from .tasks import Task

__all__ = ["solve_ik"]


def _for_backend(problem: qpsolvers.Problem, name: str) -> qpsolvers.Problem:
    """Return ``problem`` with sparse matrices for backends that take only sparse ones."""
    if name not in qpsolvers.sparse_solvers or name in qpsolvers.dense_solvers:
        return problem
    G = None if problem.G is None else sparse.csc_matrix(problem.G)
    return qpsolvers.Problem(
        sparse.csc_matrix(problem.P), problem.q, G, problem.h, lb=problem.lb, ub=problem.ub
    )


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
        settings: keyword settings for ``solver`` over our defaults (the fallback runs with
            our defaults only).

    Raises:
        NoSolutionFound: every backend tried failed; ``.problem`` holds the QP.
    """
    problem = build_ik(robot, tasks, limits, dt)
    reasons = []
    attempts = [(solver, settings)] + ([] if fallback is None else [(fallback, {})])
    for name, overrides in attempts:
        kwargs = {**SOLVER_SETTINGS.get(name, {}), **overrides}
        solution = qpsolvers.solve_problem(_for_backend(problem, name), solver=name, **kwargs)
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
