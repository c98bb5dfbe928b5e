"""Contact stiffness laws: callables ``k(t [s], p_world (3,) [m]) -> [N/m]``."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._checks import finite_array, non_negative, positive
from ..errors import InvalidParameter
from .surface import as_transform

__all__ = [
    "ConstantStiffness",
    "HardSpot",
    "PAPER_K0",
    "PAPER_K_AMPLITUDE",
    "PAPER_K_PERIOD",
    "PaperStiffness",
    "Stiffness",
    "as_stiffness",
]

Stiffness = Callable[[float, np.ndarray], float]

# The paper's environment stiffness k_e = 6000 + 200 sin(pi t / 4) N/m (Section V.A).
PAPER_K0 = 6000.0  # [N/m]
PAPER_K_AMPLITUDE = 200.0  # [N/m]
PAPER_K_PERIOD = 8.0  # [s]: sin(pi t / 4) = sin(2 pi t / 8)
HARD_SPOT_EDGE_FRACTION = 0.2  # [-] default smooth-edge width as a fraction of the radius


class ConstantStiffness:
    """A constant stiffness ``k`` [N/m]."""

    def __init__(self, k: float) -> None:
        self.k = non_negative("stiffness", k, "N/m")

    def __call__(self, t: float, p_world: np.ndarray) -> float:
        """Return ``k`` [N/m]."""
        return self.k


class PaperStiffness:
    """The paper's time-varying stiffness ``k0 + amplitude * sin(2 pi t / period)`` [N/m].

    Args:
        k0: mean stiffness [N/m].
        amplitude: amplitude of the variation [N/m], below ``k0``.
        period: period of the variation [s].
    """

    def __init__(
        self,
        k0: float = PAPER_K0,
        amplitude: float = PAPER_K_AMPLITUDE,
        period: float = PAPER_K_PERIOD,
    ) -> None:
        self.k0 = positive("k0", k0, "N/m")
        self.amplitude = non_negative("amplitude", amplitude, "N/m")
        if self.amplitude > self.k0:
            raise InvalidParameter("amplitude", amplitude, f"<= k0 = {self.k0:g} [N/m]")
        self.period = positive("period", period, "s")
        self._omega = 2.0 * math.pi / self.period

    def __call__(self, t: float, p_world: np.ndarray | None = None) -> float:
        """Return the stiffness [N/m] at time ``t`` [s] (anywhere on the part)."""
        return self.k0 + self.amplitude * math.sin(self._omega * t)

    @property
    def bounds(self) -> tuple[float, float]:
        """Smallest and largest stiffness over time [N/m]."""
        return self.k0 - self.amplitude, self.k0 + self.amplitude


def as_stiffness(stiffness: Stiffness | float) -> Stiffness:
    """Return a stiffness callable; a number becomes :class:`ConstantStiffness`."""
    if callable(stiffness):
        return stiffness
    return ConstantStiffness(stiffness)  # type: ignore[arg-type]


class HardSpot:
    """A stiffer (or softer) disc on the part: ``base`` times ``factor`` inside it.

    The multiplier blends from ``factor`` to 1 over a ring of width ``edge_width`` centred
    on ``radius`` (a C1 smoothstep), so the force has no jump when the tool crosses the edge.

    Args:
        base: the stiffness elsewhere (a callable or a number [N/m]).
        centre_xy_part: disc centre in the part frame's xy plane [m].
        radius: disc radius [m] (to the middle of the edge ring).
        factor: stiffness multiplier inside the disc [-] (> 0).
        T_world_part: pose of the part frame the centre is given in.
        edge_width: width of the blending ring [m]; default ``0.2 * radius``.
    """

    def __init__(
        self,
        base: Stiffness | float,
        centre_xy_part: tuple[float, float],
        radius: float,
        factor: float,
        T_world_part: object = None,
        edge_width: float | None = None,
    ) -> None:
        self.base = as_stiffness(base)
        self.centre_xy_part = finite_array("centre_xy_part", centre_xy_part, (2,))
        self.radius = positive("radius", radius, "m")
        self.factor = positive("factor", factor)
        if edge_width is None:
            edge_width = HARD_SPOT_EDGE_FRACTION * self.radius
        self.edge_width = positive("edge_width", edge_width, "m")
        R, p = as_transform("T_world_part", T_world_part)
        self._R_part_world = np.ascontiguousarray(R.T[:2])  # rows: part x, y in world
        # xy_part - centre = R_part_world[:2] @ p_world + _offset_xy
        self._offset_xy = -self._R_part_world @ p - self.centre_xy_part
        self._r_in = self.radius - 0.5 * self.edge_width

    def multiplier(self, p_world: np.ndarray) -> float:
        """Return the stiffness multiplier [-] at a world point."""
        dx, dy = (self._R_part_world @ p_world + self._offset_xy).tolist()
        r = math.hypot(dx, dy)
        w = (r - self._r_in) / self.edge_width  # 0 at the inner edge, 1 at the outer edge
        if w <= 0.0:
            return self.factor
        if w >= 1.0:
            return 1.0
        blend = w * w * (3.0 - 2.0 * w)  # smoothstep: 0 -> 1 with zero slope at both ends
        return self.factor + (1.0 - self.factor) * blend

    def __call__(self, t: float, p_world: np.ndarray) -> float:
        """Return the stiffness [N/m] at time ``t`` [s] and world point ``p_world`` [m]."""
        return self.base(t, p_world) * self.multiplier(p_world)
