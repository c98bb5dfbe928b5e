"""Small typed results that tasks and limits hand to the QP assembly.

The IK decision variable is the joint velocity ``v`` [rad/s] held over one control period
``dt`` [s] (so ``dq = v * dt``). Tasks yield :class:`Objective` terms, limits yield
:class:`Bounds` (a box on ``v``) and, where needed, general :class:`Constraint` rows.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Bounds", "Constraint", "Objective", "ObjectiveSum"]


class Objective(NamedTuple):
    """A quadratic cost ``1/2 v^T H v + c^T v`` on the joint velocity ``v`` [rad/s].

    Attributes:
        H: symmetric positive semi-definite ``nv x nv`` Hessian.
        c: linear term of length ``nv``.
    """

    H: np.ndarray
    c: np.ndarray

    def value(self, v: np.ndarray) -> float:
        """Return the cost at ``v`` [rad/s]."""
        return float(0.5 * v @ self.H @ v + self.c @ v)


class ObjectiveSum:
    """Preallocated ``H``, ``c`` that tasks add their objectives into, in place.

    The per-tick path of :class:`~fr5_admittance.ik.solver.DiffIK`: each task's
    :meth:`~fr5_admittance.ik.tasks.Task.add_to` adds its terms here, so summing the tasks
    allocates nothing. ``diagonal`` is a writable view of ``H``'s diagonal (damping terms).

    After :meth:`clear` the sum is ``empty``: the buffers hold stale numbers, and the first
    term may be written over them instead of added (one pass fewer over ``H`` per tick);
    :meth:`add` and :meth:`materialise` take care of that.

    Args:
        nv: number of joint velocities.
    """

    def __init__(self, nv: int) -> None:
        self.H = np.zeros((nv, nv))
        self.c = np.zeros(nv)
        self.diagonal = self.H.ravel()[:: nv + 1]
        self.empty = False

    def clear(self) -> None:
        """Start a new sum (the buffers are overwritten by the first term)."""
        self.empty = True

    def materialise(self) -> None:
        """Zero the buffers if nothing was added since :meth:`clear` (before adding in place)."""
        if self.empty:
            self.H.fill(0.0)
            self.c.fill(0.0)
            self.empty = False

    def add(self, H: np.ndarray, c: np.ndarray) -> None:
        """Add the term ``(H, c)``."""
        if self.empty:
            np.copyto(self.H, H)
            np.copyto(self.c, c)
            self.empty = False
        else:
            self.H += H
            self.c += c

    def objective(self) -> Objective:
        """Return the sum so far as an :class:`Objective` (views of the buffers, no copy)."""
        self.materialise()
        return Objective(self.H, self.c)


class Constraint(NamedTuple):
    """Inequality rows ``lower <= G v <= h`` on the joint velocity ``v`` [rad/s].

    Attributes:
        G: ``m x nv`` matrix, or ``None`` when the constraint is inactive.
        h: upper bounds, length ``m``, or ``None`` when the constraint is inactive.
        lower: lower bounds, length ``m``; ``None`` for one-sided rows ``G v <= h``. A
            two-sided row is one row for the backends that take ``l <= G v <= u`` (OSQP,
            proxqp, daqp) instead of two.
    """

    G: np.ndarray | None = None
    h: np.ndarray | None = None
    lower: np.ndarray | None = None

    @property
    def inactive(self) -> bool:
        """True when the constraint contributes no rows."""
        return self.G is None or self.h is None or self.G.shape[0] == 0

    def one_sided(self) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(G', h')`` with ``G' v <= h'`` equivalent (two-sided rows become two)."""
        if self.lower is None:
            return self.G, self.h
        return np.vstack((self.G, -self.G)), np.concatenate((self.h, -self.lower))


class Bounds(NamedTuple):
    """A box ``lower <= v <= upper`` on the joint velocity [rad/s], arrays of length ``nv``.

    Joints a limit does not restrict carry ``-inf`` / ``+inf``.
    """

    lower: np.ndarray
    upper: np.ndarray
