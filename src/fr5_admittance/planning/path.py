"""A polishing path sampled at the control period, evaluated window by window on demand."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import Fr5AdmittanceError
from .phases import Phase

__all__ = [
    "MAX_WHOLE_TICKS",
    "WINDOW_TICKS",
    "PathSample",
    "PathWindow",
    "PolishingPath",
    "angular_velocity",
]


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


#: A path longer than this many ticks is only read in windows (:meth:`PolishingPath.window`):
#: its whole arrays would take gigabytes (~200 bytes a tick).
MAX_WHOLE_TICKS = 4_000_000
#: Ticks per window when a path is read window by window.
WINDOW_TICKS = 65_536

#: ``evaluate(start, stop, orient) -> (p_world, R_world_tool, v_world, phase)`` for ticks
#: ``[start, stop)`` (``R_world_tool`` only if ``orient``, else ``None``); the times are
#: ``dt * k``.
Evaluator = Callable[[int, int, bool], tuple]


@dataclass(frozen=True)
class PathWindow:
    """The path's arrays for the ticks ``[start, start + len(t))`` (see :class:`PolishingPath`).

    Attributes:
        start: the first tick.
        t: times [s]; p_world, R_world_tool, v_world, w_world, phase: as the path's
            (``R_world_tool`` and ``w_world`` are ``None`` in a window without orientations).
    """

    start: int
    t: np.ndarray
    p_world: np.ndarray
    R_world_tool: np.ndarray | None
    v_world: np.ndarray
    w_world: np.ndarray | None
    phase: np.ndarray

    @property
    def stop(self) -> int:
        """One past the last tick."""
        return self.start + int(self.t.shape[0])


class PolishingPath:
    """A path sampled at ``dt``: tick ``k`` is time ``k * dt`` (the last tick holds the end).

    The samples are computed on demand: :meth:`window` evaluates any range of ticks, so a
    long path (a long dwell, a fine period) is followed window by window in bounded memory.
    The whole arrays below are computed on first use, for paths of at most
    :data:`MAX_WHOLE_TICKS` ticks.

    Args:
        dt: sampling (control) period [s].
        ticks: number of ticks.
        evaluate: the samples of a range of ticks (see :data:`Evaluator`).
        n_passes, stepover, feed_speed: as the attributes.
        phase_spans: ``[(phase, first tick, last tick + 1), ...]`` in path order, if known
            (computed from the samples otherwise).

    Attributes:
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

    def __init__(
        self,
        dt: float,
        ticks: int,
        evaluate: Evaluator,
        n_passes: int = 1,
        stepover: float = 0.0,
        feed_speed: float = 0.0,
        phase_spans: list[tuple[Phase, int, int]] | None = None,
    ) -> None:
        self.dt = float(dt)
        self.ticks = int(ticks)
        self._evaluate = evaluate
        self.n_passes = n_passes
        self.stepover = stepover
        self.feed_speed = feed_speed
        self._spans = phase_spans
        self._whole: PathWindow | None = None

    @classmethod
    def from_arrays(
        cls,
        dt: float,
        p_world: np.ndarray,
        R_world_tool: np.ndarray,
        v_world: np.ndarray,
        phase: np.ndarray,
        **info: float,
    ) -> PolishingPath:
        """A path from arrays (N, ...) sampled at ``dt`` [s] (e.g. a recorded one)."""
        arrays = [np.asarray(a) for a in (p_world, R_world_tool, v_world, phase)]

        def evaluate(start: int, stop: int, orient: bool = True) -> tuple:
            return tuple(a[start:stop] for a in arrays)

        return cls(dt, arrays[0].shape[0], evaluate, **info)

    def __len__(self) -> int:
        return self.ticks

    @property
    def duration(self) -> float:
        """Time [s] of the last tick."""
        return (self.ticks - 1) * self.dt

    def window(self, start: int, stop: int, orient: bool = True) -> PathWindow:
        """Return the samples of ticks ``[start, stop)`` (clipped to the path).

        ``orient=False`` leaves out the orientations and angular velocities (``None``): the
        positions, velocities and phases cost a fraction of them.
        """
        start, stop = max(0, start), min(self.ticks, stop)
        if stop <= start:
            raise IndexError(f"empty path window [{start}, {stop}) of {self.ticks} ticks")
        if not orient:
            p, _, v, phase = self._evaluate(start, stop, False)
            t = self.dt * np.arange(start, stop)
            return PathWindow(
                start, *map(_read_only, (t, p)), None, _read_only(v), None, _read_only(phase)
            )
        # one tick beyond each end for the central differences of the angular velocity
        lo, hi = max(0, start - 1), min(self.ticks, stop + 1)
        p, R, v, phase = self._evaluate(lo, hi, True)
        w = angular_velocity(R, self.dt)  # one-sided only at the path's own ends
        keep = slice(start - lo, stop - lo)
        return PathWindow(
            start,
            _read_only(self.dt * np.arange(start, stop)),
            _read_only(p[keep]),
            _read_only(R[keep]),
            _read_only(v[keep]),
            _read_only(w[keep]),
            _read_only(phase[keep]),
        )

    def windows(self, size: int = WINDOW_TICKS, orient: bool = True):
        """Yield :class:`PathWindow` s of ``size`` ticks covering the path in order."""
        for start in range(0, self.ticks, size):
            yield self.window(start, start + size, orient)

    def _all(self) -> PathWindow:
        if self._whole is None:
            if self.ticks > MAX_WHOLE_TICKS:
                raise Fr5AdmittanceError(
                    f"the path has {self.ticks} ticks, more than {MAX_WHOLE_TICKS} to hold at "
                    "once: read it with window() / windows()"
                )
            self._whole = self.window(0, self.ticks)
        return self._whole

    t = property(lambda self: self._all().t, doc="(N,) times [s].")
    p_world = property(lambda self: self._all().p_world, doc="(N, 3) tip positions [m].")
    R_world_tool = property(lambda self: self._all().R_world_tool, doc="(N, 3, 3) orientations.")
    v_world = property(lambda self: self._all().v_world, doc="(N, 3) tip velocities [m/s].")
    w_world = property(lambda self: self._all().w_world, doc="(N, 3) angular velocities.")
    phase = property(lambda self: self._all().phase, doc="(N,) phase codes.")

    def phase_spans(self) -> list[tuple[Phase, int, int]]:
        """Return ``[(phase, first tick, last tick + 1), ...]``: the path's phases in order."""
        if self._spans is None:
            spans: list[tuple[Phase, int, int]] = []
            for window in self.windows(orient=False):
                codes = window.phase
                edges = np.flatnonzero(np.diff(codes)) + 1
                for a, b in zip(np.r_[0, edges], np.r_[edges, codes.size], strict=True):
                    phase = Phase(int(codes[a]))
                    first, last = window.start + int(a), window.start + int(b)
                    if spans and spans[-1][0] == phase and spans[-1][2] == first:
                        spans[-1] = (phase, spans[-1][1], last)
                    else:
                        spans.append((phase, first, last))
            self._spans = spans
        return list(self._spans)

    def ticks_in(self, *phases: Phase) -> int:
        """Return how many ticks the path spends in any of ``phases``."""
        return sum(b - a for phase, a, b in self.phase_spans() if phase in phases)

    def sample(self, k: int) -> PathSample:
        """Return tick ``k``; ticks past the end hold the final pose at rest."""
        k = min(max(k, 0), self.ticks - 1)
        w = self.window(k, k + 1)
        return PathSample(
            float(w.t[0]),
            w.p_world[0],
            w.R_world_tool[0],
            w.v_world[0],
            w.w_world[0],
            Phase(int(w.phase[0])),
        )

    def T_world_tool(self, k: int) -> np.ndarray:
        """Return the desired tool pose at tick ``k`` as a 4x4 homogeneous transform."""
        sample = self.sample(k)
        T = np.eye(4)
        T[:3, :3] = sample.R_world_tool
        T[:3, 3] = sample.p_world
        return T

    def mask(self, *phases: Phase) -> np.ndarray:
        """Return a boolean (N,) array, true at ticks in any of ``phases``."""
        return np.isin(self.phase, [int(p) for p in phases])
