"""A polishing path sampled at the control period: arrays precomputed, one lookup per tick."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .phases import Phase

__all__ = ["PathSample", "PolishingPath", "angular_velocity"]


class PathSample(NamedTuple):
    """The desired tool state at one tick (arrays are read-only views).

    Attributes:
        t: time [s] since the path started.
        p_world: desired tool-tip position (3,) [m].
        R_world_tool: desired tool orientation (3, 3); tool z into the nominal surface.
        v_world: desired tip velocity (3,) [m/s].
        w_world: desired angular velocity (3,) [rad/s], world axes.
        phase: what the path is doing (:class:`Phase`).
    """

    t: float
    p_world: np.ndarray
    R_world_tool: np.ndarray
    v_world: np.ndarray
    w_world: np.ndarray
    phase: Phase


def angular_velocity(R_world_tool: np.ndarray, dt: float) -> np.ndarray:
    """Return (N, 3) world angular velocities [rad/s] of rotations sampled every ``dt`` [s].

    Central differences (one-sided at the ends) with the exact rotation log of
    ``R_{k-1}^T R_{k+1}``: second-order accurate.
    """
    if R_world_tool.shape[0] < 2:
        return np.zeros((R_world_tool.shape[0], 3))
    before = np.concatenate((R_world_tool[:1], R_world_tool[:-2], R_world_tool[-2:-1]))
    after = np.concatenate((R_world_tool[1:2], R_world_tool[2:], R_world_tool[-1:]))
    span = np.full(R_world_tool.shape[0], 2.0 * dt)
    span[0] = span[-1] = dt
    R_rel = np.einsum("nji,njk->nik", before, after)
    cos_angle = np.clip(0.5 * (np.trace(R_rel, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos_angle)
    vee = np.stack(
        (
            R_rel[:, 2, 1] - R_rel[:, 1, 2],
            R_rel[:, 0, 2] - R_rel[:, 2, 0],
            R_rel[:, 1, 0] - R_rel[:, 0, 1],
        ),
        axis=1,
    )
    sin_angle = np.sin(angle)
    small = sin_angle < 1e-9
    scale = np.where(small, 0.5, angle / (2.0 * np.where(small, 1.0, sin_angle)))
    w_local = vee * (scale / span)[:, None]
    return np.einsum("nij,nj->ni", before, w_local)


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.flags.writeable = False
    return array


@dataclass(eq=False)
class PolishingPath:
    """A path sampled at ``dt``: tick ``k`` is time ``k * dt`` (the last tick holds the end).

    Attributes:
        dt: sampling (control) period [s].
        t: (N,) times [s].
        p_world: (N, 3) tool-tip positions [m], on the nominal surface while in contact.
        R_world_tool: (N, 3, 3) orientations: z = inward normal, x along the heading.
        v_world: (N, 3) tip velocities [m/s] (analytic, not differenced).
        w_world: (N, 3) angular velocities [rad/s].
        phase: (N,) :class:`Phase` codes.
        n_passes: number of polishing passes.
        stepover: distance [m] between neighbouring passes (0 for one pass).
        feed_speed: the feed speed [m/s] the passes run at.
    """

    dt: float
    t: np.ndarray
    p_world: np.ndarray
    R_world_tool: np.ndarray
    v_world: np.ndarray
    w_world: np.ndarray
    phase: np.ndarray
    n_passes: int = 1
    stepover: float = 0.0
    feed_speed: float = 0.0
    _phases: list[Phase] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("t", "p_world", "R_world_tool", "v_world", "w_world", "phase"):
            setattr(self, name, _read_only(getattr(self, name)))
        self._phases = [Phase(code) for code in self.phase.tolist()]

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """Time [s] of the last tick."""
        return float(self.t[-1])

    def sample(self, k: int) -> PathSample:
        """Return tick ``k``; ticks past the end hold the final pose at rest."""
        k = min(max(k, 0), self.t.shape[0] - 1)
        return PathSample(
            float(self.t[k]),
            self.p_world[k],
            self.R_world_tool[k],
            self.v_world[k],
            self.w_world[k],
            self._phases[k],
        )

    def T_world_tool(self, k: int) -> np.ndarray:
        """Return the desired tool pose at tick ``k`` as a 4x4 homogeneous transform."""
        k = min(max(k, 0), self.t.shape[0] - 1)
        T = np.eye(4)
        T[:3, :3] = self.R_world_tool[k]
        T[:3, 3] = self.p_world[k]
        return T

    def mask(self, *phases: Phase) -> np.ndarray:
        """Return a boolean (N,) array, true at ticks in any of ``phases``."""
        return np.isin(self.phase, [int(p) for p in phases])
