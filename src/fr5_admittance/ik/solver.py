"""The persistent fast path: a differential-IK solver built once, stepped every period.

:class:`DiffIK` fixes the tasks, limits, period and QP backend at construction, preallocates
every buffer, and keeps the backend alive (OSQP set up once and warm-started, proxqp updated
in place, ...). Each :meth:`DiffIK.step` reads the robot's kinematics, assembles the same QP
as :func:`~fr5_admittance.ik.problem.build_ik`, solves it, checks it, clips it to the box so
limits hold exactly, and lets stateful limits record the answer.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import qpsolvers

from .._checks import non_negative, positive
from ..errors import InvalidParameter, NoSolutionFound
from ..robot import RobotModel
from .backends import Backend, make_backend
from .limits import Limit
from .problem import UNBOUNDED_VELOCITY, intersect, ordered
from .settings import DEFAULT_SOLVER, VIOLATION_TOLERANCE
from .tasks import Task

__all__ = ["DiffIK", "IKResult"]


class IKResult(NamedTuple):
    """One IK step's outcome.

    Attributes:
        v: joint velocity for this period [rad/s], inside every limit's box.
        dq: joint displacement over the period, ``v * dt`` [rad].
        status: the backend's status text.
        solver: name of the backend whose answer was used (the fallback's, if it was needed).
        iterations: the backend's iteration count (-1 when it does not say).
        violation: largest limit violation before clipping [rad/s].
    """

    v: np.ndarray
    dq: np.ndarray
    status: str
    solver: str
    iterations: int
    violation: float


class DiffIK:
    """Differential IK for a fixed set of tasks and limits, with a persistent QP backend.

    Args:
        robot: the model; :meth:`step` updates it (or reads it as last updated).
        tasks: tasks to fulfil at (weighted) best; their targets may change between steps.
        limits: limits to respect; each limit's number of general rows must stay fixed.
        dt: control period [s].
        solver: backend name: ``"osqp"`` (default), ``"proxqp"``, ``"daqp"`` are persistent,
            any other installed qpsolvers backend works through qpsolvers.
        fallback: a second backend name tried when ``solver`` fails.
        tolerance: largest violation accepted before clipping [rad/s].
        settings: keyword settings for the primary backend, over our defaults.
    """

    def __init__(
        self,
        robot: RobotModel,
        tasks: Sequence[Task],
        limits: Sequence[Limit],
        dt: float,
        solver: str = DEFAULT_SOLVER,
        fallback: str | None = None,
        tolerance: float = VIOLATION_TOLERANCE,
        settings: dict[str, object] | None = None,
    ) -> None:
        if not tasks:
            raise InvalidParameter("tasks", tasks, "at least one task")
        self.robot = robot
        self.tasks = list(tasks)
        self.limits = list(limits)
        self.dt = positive("dt", dt, "s")
        self.tolerance = non_negative("tolerance", tolerance, "rad/s")
        nv = robot.nv
        self._box_limits = ordered(self.limits)
        self._row_limits = [limit for limit in self.limits if limit.constraint_rows > 0]
        m = sum(limit.constraint_rows for limit in self._row_limits)
        self._backends: list[Backend] = [make_backend(solver, nv, m, settings)]
        if fallback is not None:
            self._backends.append(make_backend(fallback, nv, m))
        self._H = np.zeros((nv, nv))
        self._c = np.zeros(nv)
        self._lower = np.zeros(nv)
        self._upper = np.zeros(nv)
        self._G = np.zeros((m, nv))
        self._h = np.zeros(m)

    @property
    def solver(self) -> str:
        """Name of the primary backend."""
        return self._backends[0].name

    def _assemble(self) -> None:
        robot, dt = self.robot, self.dt
        first = self.tasks[0].objective(robot, dt)
        if len(self.tasks) == 1:  # use the task's fresh arrays as they are
            self._H, self._c = first.H, first.c
        else:
            H, c = self._H, self._c
            np.copyto(H, first.H)
            np.copyto(c, first.c)
            for task in self.tasks[1:]:
                term = task.objective(robot, dt)
                H += term.H
                c += term.c
        lower, upper = self._lower, self._upper
        fresh = True
        for limit in self._box_limits:
            box = limit.bounds(robot, dt)
            if box is None:
                continue
            if fresh:  # the first box, made finite, starts the intersection
                np.maximum(box.lower, -UNBOUNDED_VELOCITY, out=lower)
                np.minimum(box.upper, UNBOUNDED_VELOCITY, out=upper)
                fresh = False
            else:
                intersect(lower, upper, box)
        if fresh:
            lower.fill(-UNBOUNDED_VELOCITY)
            upper.fill(UNBOUNDED_VELOCITY)
        row = 0
        for limit in self._row_limits:
            rows = limit.constraint_rows
            block = limit.constraint(robot, dt)
            if block.inactive:  # keep the fixed shape: a zero row that never binds
                self._G[row : row + rows] = 0.0
                self._h[row : row + rows] = UNBOUNDED_VELOCITY
            else:
                self._G[row : row + rows] = block.G
                self._h[row : row + rows] = block.h
            row += rows

    def problem(self) -> qpsolvers.Problem:
        """Return the QP of the last assembly as a ``qpsolvers.Problem`` (copies)."""
        G, h = (self._G.copy(), self._h.copy()) if self._G.shape[0] else (None, None)
        return qpsolvers.Problem(
            self._H.copy(), self._c.copy(), G, h, lb=self._lower.copy(), ub=self._upper.copy()
        )

    def step(self, q: np.ndarray | None = None) -> IKResult:
        """Solve one period: update kinematics at ``q`` [rad] (if given), return the velocity.

        Raises:
            NoSolutionFound: every backend failed; ``.problem`` holds the QP.
        """
        if q is not None:
            self.robot.update(q)
        self._assemble()
        lower, upper = self._lower, self._upper
        reasons = []
        for backend in self._backends:
            result = backend.solve(self._H, self._c, lower, upper, self._G, self._h)
            if result.x is None:
                reasons.append(f"{backend.name}: {result.status}")
                continue
            x = result.x
            v = np.maximum(x, lower)  # clip: limits hold exactly from here on
            np.minimum(v, upper, out=v)
            gap = x - v
            worst = float(np.abs(gap, out=gap).max())  # the box violation; NaN stays NaN
            if self._G.shape[0]:  # the rows' violation (the box's is in worst already)
                worst = max(worst, float((self._G @ x - self._h).max()))
            if not worst <= self.tolerance:  # also true for NaN
                reasons.append(f"{backend.name}: violates a limit by {worst:.3g} rad/s")
                continue
            for limit in self.limits:
                limit.record(v)
            return IKResult(v, v * self.dt, result.status, backend.name, result.iterations, worst)
        raise NoSolutionFound(self.solver, self.problem(), "; ".join(reasons))

    def reset(self) -> None:
        """Reset stateful limits and drop the backends' warm starts."""
        for limit in self.limits:
            limit.reset()
        for backend in self._backends:
            backend.reset()
