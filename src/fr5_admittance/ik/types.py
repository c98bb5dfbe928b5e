"""Small typed results that tasks and limits hand to the QP assembly.

The IK decision variable is the joint velocity ``v`` [rad/s] held over one control period
``dt`` [s] (so ``dq = v * dt``). Tasks yield :class:`Objective` terms, limits yield
:class:`Bounds` (a box on ``v``) and, where needed, general :class:`Constraint` rows.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Bounds", "Constraint", "Objective"]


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


class Constraint(NamedTuple):
    """Inequality rows ``G v <= h`` on the joint velocity ``v`` [rad/s].

    Attributes:
        G: ``m x nv`` matrix, or ``None`` when the constraint is inactive.
        h: length-``m`` vector, or ``None`` when the constraint is inactive.
    """

    G: np.ndarray | None = None
    h: np.ndarray | None = None

    @property
    def inactive(self) -> bool:
        """True when the constraint contributes no rows."""
        return self.G is None or self.h is None or self.G.shape[0] == 0


class Bounds(NamedTuple):
    """A box ``lower <= v <= upper`` on the joint velocity [rad/s], arrays of length ``nv``.

    Joints a limit does not restrict carry ``-inf`` / ``+inf``.
    """

    lower: np.ndarray
    upper: np.ndarray
