"""The persistent fast path: a differential-IK solver built once, stepped every period.

:class:`DiffIK` fixes the tasks, limits, period and QP backend at construction, preallocates
every buffer, and keeps the backend alive (OSQP set up once and warm-started, proxqp updated
in place, ...). Each :meth:`DiffIK.step` reads the robot's kinematics, assembles the QP
(:meth:`DiffIK.problem` shows it; :func:`build_ik` is that QP for a one-off), solves it,
checks it, clips it to the box so limits hold exactly, and lets stateful limits record the
answer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import partial
from typing import NamedTuple

import numpy as np
import qpsolvers

from .._checks import non_negative, positive
from ..errors import InvalidParameter, NoSolutionFound
from ..robot import RobotModel
from .backends import Backend, make_backend
from .limits import Limit
from .problem import UNBOUNDED_VELOCITY, intersect, one_sided_rows, ordered
from .settings import DEFAULT_SOLVER, VIOLATION_TOLERANCE
from .tasks import Task
from .types import Bounds, ObjectiveSum

__all__ = ["DiffIK", "IKResult", "build_ik"]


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


# every field by position through the C-level tuple.__new__: the NamedTuple's constructor is
# a Python call of about 1,200 instructions, and a result is made every control period
_new_result = partial(tuple.__new__, IKResult)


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
        # two boxes that both contain v = 0 always overlap: intersect them with a plain
        # max/min (the same numbers as intersect(), half the work); a constant such box (the
        # velocity limit's) goes, once, into the box the first limit writes, if that one
        # always writes one that admits rest too (the same max/min, in the first's writer)
        self._box_plan = []
        self._within: Bounds | None = None
        resting = True
        for limit in self._box_limits:
            resting = resting and limit.admits_rest
            first = self._box_plan[0][0] if self._box_plan else None
            if resting and first is not None and first.always_boxed and limit.constant_box:
                box = limit.bounds(robot, self.dt)
                if self._within is not None:
                    box = Bounds(
                        np.maximum(self._within.lower, box.lower),
                        np.minimum(self._within.upper, box.upper),
                    )
                self._within = box
                continue
            self._box_plan.append((limit, resting))
        self._row_limits = [limit for limit in self.limits if limit.constraint_rows > 0]
        m = sum(limit.constraint_rows for limit in self._row_limits)
        self._stateful = [limit for limit in self.limits if type(limit).record is not Limit.record]
        self._backends: list[Backend] = [make_backend(solver, nv, m, settings)]
        if fallback is not None:
            self._backends.append(make_backend(fallback, nv, m))
        self._objective = ObjectiveSum(nv)
        # lower <= A v <= upper with A = [I; G]: the box and the rows' bounds stacked (daqp's
        # layout, and OSQP's); the box and G are views, and the check is one product
        self._A = np.zeros((nv + m, nv))
        self._A[:nv] = np.eye(nv)
        self._G = self._A[nv:]
        self._bounds_lower = np.zeros(nv + m)
        self._bounds_upper = np.zeros(nv + m)
        self._lower = self._bounds_lower[:nv]
        self._upper = self._bounds_upper[:nv]
        self._row_views = []
        row = 0
        for limit in self._row_limits:
            rows = slice(row, row + limit.constraint_rows)
            self._row_views.append(
                (
                    limit,
                    self._G[rows],
                    self._bounds_lower[nv:][rows],
                    self._bounds_upper[nv:][rows],
                )
            )
            row = rows.stop
        self._Ax, self._clipped = np.zeros(nv + m), np.zeros(nv + m)
        self._clipped_box = self._clipped[:nv]
        self._dt_vector = np.full(nv, self.dt)
        #: steps taken since construction or :meth:`reset` (each :meth:`step` call counts)
        self.steps = 0

    @property
    def solver(self) -> str:
        """Name of the primary backend."""
        return self._backends[0].name

    @property
    def backends(self) -> tuple[Backend, ...]:
        """The backends tried in order: the primary, then the fallback (if any)."""
        return tuple(self._backends)

    def wrap_backends(self, wrap, which: slice = slice(None)) -> None:
        """Replace backends by ``wrap(backend)``: a hook for fault injection and tracing.

        Args:
            wrap: ``wrap(backend) -> backend``; the returned object answers ``solve``,
                ``reset`` and ``name`` as a :class:`~.backends.Backend` does (it usually
                delegates to the one it wraps).
            which: the backends to wrap, as a slice of :attr:`backends` (default: all).
        """
        indices = range(len(self._backends))[which]
        for i in indices:
            self._backends[i] = wrap(self._backends[i])

    def _assemble(self) -> None:
        robot, dt = self.robot, self.dt
        total = self._objective
        total.clear()
        for task in self.tasks:
            task.add_to(robot, dt, total)
        total.materialise()
        lower, upper, within = self._lower, self._upper, self._within
        fresh = True
        for limit, resting in self._box_plan:
            if fresh:  # the first box, made finite, starts the intersection
                if within is None:
                    fresh = not limit.write_bounds(robot, dt, lower, upper, UNBOUNDED_VELOCITY)
                else:  # the first limit always writes a box
                    limit.write_bounds(robot, dt, lower, upper, UNBOUNDED_VELOCITY, within)
                    fresh = False
                continue
            box = limit.bounds(robot, dt)
            if box is None:
                continue
            if resting:
                np.maximum(lower, box.lower, out=lower)
                np.minimum(upper, box.upper, out=upper)
            else:
                intersect(lower, upper, box)
        if fresh:
            lower.fill(-UNBOUNDED_VELOCITY)
            upper.fill(UNBOUNDED_VELOCITY)
        for limit, G, row_lower, row_upper in self._row_views:
            limit.write_rows(robot, dt, G, row_lower, row_upper, UNBOUNDED_VELOCITY)

    def problem(self, assemble: bool = False) -> qpsolvers.Problem:
        """Return the QP of the last assembly (or of the current kinematics, if ``assemble``).

        A ``qpsolvers.Problem`` of copies; the rows ``l <= G v <= u`` appear as ``G v <= u``
        and ``-G v <= -l`` (the bounded ones).
        """
        if assemble:
            self._assemble()
        nv = self.robot.nv
        G, h = one_sided_rows(self._G, self._bounds_lower[nv:], self._bounds_upper[nv:])
        total = self._objective
        return qpsolvers.Problem(
            total.H.copy(), total.c.copy(), G, h, lb=self._lower.copy(), ub=self._upper.copy()
        )

    def _check(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Return the largest violation of ``lower <= A x <= upper`` and ``x`` clipped to the box.

        The violation is NaN or inf if ``x`` is not finite. ``A x`` starts with ``I x = x``
        (exactly, for finite ``x``), so clipping ``A x`` clips ``x`` too. On Python floats:
        the dozen entries cost less so than three more NumPy calls, and a solution within
        its bounds (the usual case) is only copied.
        """
        Ax = self._A.dot(x, self._Ax)
        values = Ax.tolist()
        total = sum(values)  # NaN or inf if any entry is: the comparisons miss a NaN
        if not math.isfinite(total):
            return total, x.copy()
        worst = 0.0
        for value, low, high in zip(
            values, self._bounds_lower.tolist(), self._bounds_upper.tolist(), strict=True
        ):
            if value > high:
                if value - high > worst:
                    worst = value - high
            elif value < low and low - value > worst:
                worst = low - value
        if worst == 0.0:
            return 0.0, x.copy()
        clipped = np.maximum(Ax, self._bounds_lower, out=self._clipped)
        np.minimum(clipped, self._bounds_upper, out=clipped)
        return worst, self._clipped_box.copy()

    def step(self, q: np.ndarray | None = None) -> IKResult:
        """Solve one period: update kinematics at ``q`` [rad] (if given), return the velocity.

        Raises:
            NoSolutionFound: every backend failed; ``.problem`` holds the QP.
        """
        if q is not None:
            self.robot.update(q)
        self._assemble()
        H, c = self._objective.H, self._objective.c
        reasons = []
        for backend in self._backends:
            result = backend.solve(H, c, self._G, self._bounds_lower, self._bounds_upper)
            x = result.x
            if x is None:
                reasons.append(f"{backend.name}: {result.status}")
                continue
            worst, v = self._check(x)  # v: x clipped, so limits hold exactly from here on
            if not worst <= self.tolerance:  # also true for NaN
                reasons.append(f"{backend.name}: violates a limit by {worst:.3g} rad/s")
                continue
            for limit in self._stateful:
                limit.record(v)
            self.steps += 1
            dq = np.multiply(v, self._dt_vector)  # v * dt: an array operand converts cheaper
            return _new_result((v, dq, result.status, backend.name, result.iterations, worst))
        self.steps += 1
        raise NoSolutionFound(self.solver, self.problem(), "; ".join(reasons))

    def task(self, name: str) -> Task:
        """Return the task named ``name`` (see :attr:`Task.name`)."""
        for task in self.tasks:
            if task.name == name:
                return task
        raise InvalidParameter("task", name, "one of " + ", ".join(t.name for t in self.tasks))

    def reset(self) -> None:
        """Reset stateful limits, the step count, and drop the backends' warm starts."""
        self.steps = 0
        for limit in self.limits:
            limit.reset()
        for backend in self._backends:
            backend.reset()


def build_ik(
    robot: RobotModel,
    tasks: Sequence[Task],
    limits: Sequence[Limit],
    dt: float,
) -> qpsolvers.Problem:
    """Return the IK quadratic program at the robot's current kinematics.

    Exactly the QP a :class:`DiffIK` of these tasks and limits solves (it is its
    :meth:`DiffIK.problem`), as a ``qpsolvers.Problem(P=H, q=c, G, h, lb, ub)`` over ``v``
    [rad/s], for inspection or for any qpsolvers backend.

    Args:
        robot: the model, already updated at the current configuration.
        tasks: tasks whose objectives are summed.
        limits: limits whose boxes are intersected and whose rows are stacked.
        dt: control period [s].
    """
    return DiffIK(robot, tasks, limits, dt).problem(assemble=True)
