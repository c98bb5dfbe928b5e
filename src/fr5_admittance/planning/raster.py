"""Polishing paths on a nominal surface: a zig-zag raster over a patch, or one straight pass.

Layout (part frame of the nominal surface): passes run along ``pass_direction`` ``u``; the
patch spans ``patch_origin_xy + a * u + b * w`` for ``a`` in ``[0, lx]``, ``b`` in ``[0, ly]``,
``w`` being ``u`` turned +90 degrees about the part z axis. There are
``n = ceil(ly / stepover) + 1`` passes (1 when ``ly = 0``) at ``b = i * ly / (n - 1)``: the first
and last passes lie on the patch edges and the real stepover is at most the requested one.
Even passes run along +u, odd ones along -u.

Sequence: APPROACH down the normal from ``approach_height`` to the first point (the lead-in
start); CONTACT dwell there; LEAD_IN then POLISH along the first pass; at each pass end the
tool stops, moves along the surface to the next pass (STEPOVER), and polishes back; the last
pass ends with LEAD_OUT; RETRACT up the normal. Every motion segment starts and ends at rest
with a :class:`SmoothTrapezoid` profile in arc length, so velocity and acceleration are
continuous across segments and the tip speed never exceeds its limit.

Orientation: tool z along the nominal surface's inward normal ``-n``; tool x along the
heading lifted onto the tangent plane. ``heading="feed"``: the heading is the feed direction
on every pass (turning by 180 degrees during each stepover, whose speed is reduced so the
turn rate stays under ``max_turn_rate``); ``heading="fixed"``: always ``+u`` (no rotation
about the tool axis; on odd passes tool x points against the feed).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._checks import finite_array, non_negative, one_of, positive
from ..errors import InvalidParameter
from ..world.plane import unit_direction
from ..world.surface import Surface
from .path import PolishingPath
from .phases import Phase
from .profile import SmoothTrapezoid

__all__ = [
    "DEFAULT_APPROACH_HEIGHT",
    "DEFAULT_CONTACT_DWELL",
    "DEFAULT_MAX_ACCEL",
    "DEFAULT_MAX_TURN_RATE",
    "HEADINGS",
    "pass_count",
    "plan_line",
    "plan_raster",
]

DEFAULT_APPROACH_HEIGHT = 0.02  # [m] start of the approach above the first point
# [s] long enough for a TD-shaped 10 N setpoint: the TD ramps 10 N in 2 sqrt(10 / r) =
# 0.2-2 s for the paper's r (Fig. 5), 0.23 s for its experiment's r0 = 0.05 per 8 ms sample
DEFAULT_CONTACT_DWELL = 2.0
# [m/s^2] gentle feed acceleration: a design choice well inside what the FR5 can do
DEFAULT_MAX_ACCEL = 0.5
# [rad/s] tool-axis turn rate in stepovers: a third of the FR5 wrist limit of 3.2 rad/s
DEFAULT_MAX_TURN_RATE = 1.0
ARC_TABLE_STEP = 1e-4  # [m] resolution of the arc-length table of a surface segment
HEADINGS = ("feed", "fixed")

# One segment: local times (n,) -> (xy_part (n, 2), p_world (n, 3), v_world (n, 3),
# heading (n,) [rad], phase (n,) codes).
Evaluator = Callable[[np.ndarray], tuple[np.ndarray, ...]]


@dataclass(frozen=True)
class _Segment:
    duration: float
    evaluate: Evaluator


def pass_count(width: float, stepover: float) -> int:
    """Return the number of passes ``ceil(width / stepover) + 1`` (1 when ``width == 0``)."""
    if width == 0.0:
        return 1
    return int(math.ceil(width / stepover - 1e-9)) + 1


def _dwell(surface: Surface, xy: np.ndarray, heading: float, duration: float) -> _Segment:
    p = surface.point_world(xy[0], xy[1])

    def evaluate(tau: np.ndarray) -> tuple[np.ndarray, ...]:
        n = tau.shape[0]
        return (
            np.tile(xy, (n, 1)),
            np.tile(p, (n, 1)),
            np.zeros((n, 3)),
            np.full(n, heading),
            np.full(n, int(Phase.CONTACT)),
        )

    return _Segment(duration, evaluate)


def _along_normal(
    surface: Surface,
    xy: np.ndarray,
    heading: float,
    start: float,
    end: float,
    v_max: float,
    a_max: float,
    phase: Phase,
) -> _Segment:
    """Move along the outward normal at ``xy`` from height ``start`` to ``end`` [m]."""
    p = surface.point_world(xy[0], xy[1])
    n = surface.normal_world_at(xy[0], xy[1])
    profile = SmoothTrapezoid(abs(end - start), v_max, a_max)
    sign = 1.0 if end >= start else -1.0

    def evaluate(tau: np.ndarray) -> tuple[np.ndarray, ...]:
        s, v = profile.evaluate(tau)
        m = tau.shape[0]
        height = start + sign * s
        return (
            np.tile(xy, (m, 1)),
            p + height[:, None] * n,
            (sign * v)[:, None] * n,
            np.full(m, heading),
            np.full(m, int(phase)),
        )

    return _Segment(profile.duration, evaluate)


def _on_surface(
    surface: Surface,
    xy_start: np.ndarray,
    xy_end: np.ndarray,
    heading_start: float,
    heading_end: float,
    v_max: float,
    a_max: float,
    phase_of: Callable[[np.ndarray], np.ndarray],
) -> _Segment:
    """Move on the surface above the straight part-frame line ``xy_start -> xy_end``.

    The profile runs in 3-D arc length (table at ``ARC_TABLE_STEP``), so the tip speed is the
    profile's speed exactly; ``phase_of(xy_distance)`` labels the samples.
    """
    delta = xy_end - xy_start
    length_xy = float(np.hypot(delta[0], delta[1]))
    if length_xy == 0.0:
        return _Segment(0.0, lambda tau: ())  # skipped by _sample
    e = delta / length_xy
    s_table = np.linspace(0.0, length_xy, max(2, int(math.ceil(length_xy / ARC_TABLE_STEP)) + 1))
    points = surface.point_world(xy_start[0] + s_table * e[0], xy_start[1] + s_table * e[1])
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))))
    profile = SmoothTrapezoid(float(arc[-1]), v_max, a_max)

    def evaluate(tau: np.ndarray) -> tuple[np.ndarray, ...]:
        sigma, speed = profile.evaluate(tau)
        s = np.interp(sigma, arc, s_table)
        x, y = xy_start[0] + s * e[0], xy_start[1] + s * e[1]
        hx, hy = surface.gradient(x, y)
        tangent_part = np.stack(
            (np.full_like(s, e[0]), np.full_like(s, e[1]), hx * e[0] + hy * e[1]), axis=1
        )
        tangent_part /= np.linalg.norm(tangent_part, axis=1, keepdims=True)
        fraction = sigma / profile.length if profile.length > 0.0 else np.zeros_like(s)
        return (
            np.stack((x, y), axis=1),
            surface.point_world(x, y),
            speed[:, None] * (tangent_part @ surface.R_world_part.T),
            heading_start + fraction * (heading_end - heading_start),
            phase_of(s),
        )

    return _Segment(profile.duration, evaluate)


def _orientations(surface: Surface, xy: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Return (N, 3, 3) ``R_world_tool``: z = inward normal, x = heading in the tangent plane."""
    x, y = xy[:, 0], xy[:, 1]
    hx, hy = surface.gradient(x, y)
    z_part = -surface.normal_part(x, y)
    c, s = np.cos(heading), np.sin(heading)
    x_part = np.stack((c, s, hx * c + hy * s), axis=1)  # heading lifted onto the tangent plane
    x_part /= np.linalg.norm(x_part, axis=1, keepdims=True)
    y_part = np.cross(z_part, x_part)
    R_part_tool = np.stack((x_part, y_part, z_part), axis=2)
    return np.einsum("ij,njk->nik", surface.R_world_part, R_part_tool)


def _sample(surface: Surface, segments: list[_Segment], dt: float, **info: float) -> PolishingPath:
    """Return the path of ``segments`` sampled at ``dt``, evaluated window by window."""
    segments = [seg for seg in segments if seg.duration > 0.0]
    ends = np.cumsum([seg.duration for seg in segments])
    starts = ends - [seg.duration for seg in segments]
    total = float(ends[-1])
    count = int(math.ceil(total / dt - 1e-9)) + 1

    def evaluate(first: int, stop: int, orient: bool = True) -> tuple[np.ndarray | None, ...]:
        t_eval = np.minimum(dt * np.arange(first, stop), total)
        index = np.minimum(np.searchsorted(ends, t_eval, side="right"), len(segments) - 1)
        n = stop - first
        xy = np.empty((n, 2))
        p = np.empty((n, 3))
        v = np.empty((n, 3))
        heading = np.empty(n)
        phase = np.empty(n, dtype=np.int8)
        for i in range(int(index[0]), int(index[-1]) + 1):
            ticks = np.flatnonzero(index == i)
            if ticks.size:
                out = segments[i].evaluate(t_eval[ticks] - starts[i])
                xy[ticks], p[ticks], v[ticks], heading[ticks], phase[ticks] = out
        if stop == count:
            v[-1] = 0.0  # the final tick holds the end pose
        return p, _orientations(surface, xy, heading) if orient else None, v, phase

    return PolishingPath(dt, count, evaluate, **info)


def plan_raster(
    surface: Surface,
    patch_origin_xy: tuple[float, float],
    patch_size: tuple[float, float],
    stepover: float,
    feed_speed: float,
    dt: float,
    approach_height: float = DEFAULT_APPROACH_HEIGHT,
    lead_in: float = 0.0,
    lead_out: float = 0.0,
    pass_direction: tuple[float, float] = (1.0, 0.0),
    contact_dwell: float = DEFAULT_CONTACT_DWELL,
    approach_speed: float | None = None,
    max_accel: float = DEFAULT_MAX_ACCEL,
    heading: str = "feed",
    max_turn_rate: float = DEFAULT_MAX_TURN_RATE,
) -> PolishingPath:
    """Plan a zig-zag raster over a rectangular patch of the nominal surface.

    Args:
        surface: the nominal surface (a :class:`~fr5_admittance.world.Workpiece` is accepted
            and its ``nominal`` used).
        patch_origin_xy: patch corner in the surface's part frame [m].
        patch_size: ``(lx, ly)`` [m]: along the passes, and across them.
        stepover: largest distance between neighbouring passes [m].
        feed_speed: tip speed along the passes and stepovers [m/s].
        dt: sampling (control) period [s].
        approach_height: approach start and retract end above the surface [m].
        lead_in: run-up before the patch along the first pass [m].
        lead_out: run-out past the patch along the last pass [m].
        pass_direction: 2-D direction of the passes in the part's xy plane.
        contact_dwell: time [s] at the first point while the force builds.
        approach_speed: speed limit [m/s] of approach and retract (default: ``feed_speed``).
        max_accel: acceleration limit [m/s^2] of every segment's profile.
        heading: ``"feed"`` or ``"fixed"`` (see the module docstring).
        max_turn_rate: turn-rate limit [rad/s] about the tool axis in stepovers (feed heading).
    """
    surface = getattr(surface, "nominal", surface)
    if not isinstance(surface, Surface):
        raise InvalidParameter("surface", surface, "a Surface or a Workpiece")
    x0, y0 = finite_array("patch_origin_xy", patch_origin_xy, (2,)).tolist()
    lx, ly = finite_array("patch_size", patch_size, (2,)).tolist()
    non_negative("patch_size[0]", lx, "m")
    non_negative("patch_size[1]", ly, "m")
    stepover = positive("stepover", stepover, "m")
    feed_speed = positive("feed_speed", feed_speed, "m/s")
    dt = positive("dt", dt, "s")
    approach_height = non_negative("approach_height", approach_height, "m")
    lead_in = non_negative("lead_in", lead_in, "m")
    lead_out = non_negative("lead_out", lead_out, "m")
    u = unit_direction("pass_direction", pass_direction)
    contact_dwell = non_negative("contact_dwell", contact_dwell, "s")
    approach_speed = feed_speed if approach_speed is None else approach_speed
    approach_speed = positive("approach_speed", approach_speed, "m/s")
    max_accel = positive("max_accel", max_accel, "m/s^2")
    heading = one_of("heading", heading, HEADINGS)
    max_turn_rate = positive("max_turn_rate", max_turn_rate, "rad/s")
    if lx + lead_in + lead_out == 0.0:
        raise InvalidParameter("patch_size", patch_size, "a pass of non-zero length")

    w = np.array((-u[1], u[0]))
    origin = np.array((x0, y0))
    n_passes = pass_count(ly, stepover)
    real_stepover = ly / (n_passes - 1) if n_passes > 1 else 0.0
    theta = math.atan2(u[1], u[0])

    def pass_heading(i: int) -> float:
        return theta + (math.pi if heading == "feed" and i % 2 else 0.0)

    def xy_at(a: float, i: int) -> np.ndarray:
        return origin + a * u + (i * real_stepover) * w

    segments: list[_Segment] = []
    first = xy_at(-lead_in, 0)
    segments.append(
        _along_normal(
            surface,
            first,
            pass_heading(0),
            approach_height,
            0.0,
            approach_speed,
            max_accel,
            Phase.APPROACH,
        )
    )
    segments.append(_dwell(surface, first, pass_heading(0), contact_dwell))
    for i in range(n_passes):
        forward = i % 2 == 0
        before = lead_in if i == 0 else 0.0
        after = lead_out if i == n_passes - 1 else 0.0
        a_start, a_end = (-before, lx + after) if forward else (lx + before, -after)
        start, end = xy_at(a_start, i), xy_at(a_end, i)
        if i > 0:
            turn = abs(pass_heading(i) - pass_heading(i - 1))
            v_step = feed_speed
            if turn > 0.0:
                v_step = min(v_step, max_turn_rate * real_stepover / turn)
            segments.append(
                _on_surface(
                    surface,
                    xy_at(a_start, i - 1),
                    start,
                    pass_heading(i - 1),
                    pass_heading(i),
                    v_step,
                    max_accel,
                    _constant(Phase.STEPOVER),
                )
            )
        segments.append(
            _on_surface(
                surface,
                start,
                end,
                pass_heading(i),
                pass_heading(i),
                feed_speed,
                max_accel,
                _pass_phases(before, lx),
            )
        )
    last = xy_at(a_end, n_passes - 1)
    segments.append(
        _along_normal(
            surface,
            last,
            pass_heading(n_passes - 1),
            0.0,
            approach_height,
            approach_speed,
            max_accel,
            Phase.RETRACT,
        )
    )
    return _sample(
        surface, segments, dt, n_passes=n_passes, stepover=real_stepover, feed_speed=feed_speed
    )


def _constant(phase: Phase) -> Callable[[np.ndarray], np.ndarray]:
    return lambda s: np.full(s.shape, int(phase))


def _pass_phases(lead_in: float, length: float) -> Callable[[np.ndarray], np.ndarray]:
    """Label a pass by distance ``s`` [m] from its start: LEAD_IN, POLISH, LEAD_OUT."""

    def phase_of(s: np.ndarray) -> np.ndarray:
        codes = np.full(s.shape, int(Phase.POLISH))
        codes[s < lead_in] = int(Phase.LEAD_IN)
        codes[s > lead_in + length] = int(Phase.LEAD_OUT)
        return codes

    return phase_of


def plan_line(
    surface: Surface,
    start_xy: tuple[float, float],
    length: float,
    feed_speed: float,
    dt: float,
    direction: tuple[float, float] = (1.0, 0.0),
    **options: float | str | None,
) -> PolishingPath:
    """Plan one straight pass of ``length`` [m] from ``start_xy`` (part frame) along a direction.

    Under a pass at ``feed_speed`` [m/s] a real surface varying in space passes under the tool
    like the paper's 1-D surfaces in time (see :meth:`Workpiece.paper_case`). ``options`` are
    :func:`plan_raster`'s (``approach_height``, ``lead_in``, ``lead_out``, ``contact_dwell``,
    ``approach_speed``, ``max_accel``, ``heading``); with a lead-in the pass starts
    ``lead_in`` before ``start_xy``.
    """
    return plan_raster(
        surface,
        start_xy,
        (length, 0.0),
        stepover=1.0,  # unused: a single pass
        feed_speed=feed_speed,
        dt=dt,
        pass_direction=direction,
        **options,  # type: ignore[arg-type]
    )
