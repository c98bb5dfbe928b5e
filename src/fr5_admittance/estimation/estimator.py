"""The stack's online estimate of the contact: stiffness, surface position and rate, normal.

:class:`ContactEstimator` runs once per tick on what the stack measured (the tool's position
along the planned outward normal, the pressing force, the F/T force in world axes, the tip's
velocity, the planned normal and the tool axis) and returns a :class:`ContactEstimate`, which
the stack logs and hands to the controllers that use one (``observe(estimate)``).

The force reading is delayed and low-passed by the sensor; the position is passed through
the same delay and low-pass before it is paired with the force (so the two describe the same
instant), and the surface position found is carried forward to the present along its rate.
The model's geometric factor (the cosines of the angles between the normal estimate, the
planned normal and the tool axis) lets the stiffness be the spring's own, along the normal,
on a part that is not met square.

The surface's rate along the planned normal is known from the F/T reading (see
:class:`~.rls.ContactRLS`), as the rate of the model's surface: the tangent plane of the real
surface at the foot of the tip (the point the contact pushes from, along its normal ``n``),
read along the planned normal ``p`` through the tip. With its slope ``s = p - n / (n . p)``
(tracked on each reading with its rate ``s'``, no lag on a steady turn: see
:class:`~.slope.SlopeTracker`) and the tip's velocity ``v_t`` tangent to the plan, that
plane's height at the tip moves at

    x_e' = s . v_t + d (n . p) s' . s

exactly: the plane rises under the sliding tool by its slope, and it turns about the foot,
which lies ``d (n . p) s`` beside the tip (``d`` the spring's deflection along ``n``). On the
paper's sine with its 8 mm deflection the second term reaches 2 mm/s; left out, it is
explained by a wrong stiffness. The geometric factor uses the normal of the tracked slope
too (the low-passed normal lags a turning part: a degree on the paper's sine).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

from .._checks import non_negative, positive
from ..config import setting
from ..settings import non_negative_check, positive_check, range_check
from .normal import (
    DEFAULT_FRICTION_TIME_CONSTANT,
    DEFAULT_NORMAL_TIME_CONSTANT,
    DEFAULT_SLIP_SPEED,
    NormalEstimator,
)
from .rls import (
    DEFAULT_EXCITATION_FORCE,
    DEFAULT_FORCE_NOISE,
    DEFAULT_MEMORY,
    DEFAULT_STIFFNESS_INITIAL,
    DEFAULT_STIFFNESS_MAX,
    DEFAULT_STIFFNESS_MIN,
    RATE_UNCERTAINTY,
    UNKNOWN_RATE_UNCERTAINTY,
    ContactRLS,
)
from .slope import SlopeTracker

__all__ = [
    "ESTIMATION_SETTINGS",
    "NO_PATH",
    "ContactEstimate",
    "ContactEstimator",
    "estimator_from",
]

#: The friction is learnt only once the stiffness is known this well (relative standard
#: deviation, and settled to this fraction over the memory) and while the tool presses in or
#: backs out at most this fraction of its sliding speed (then its velocity is tangent to the
#: surface to within ~3 degrees).
FRICTION_STIFFNESS_UNCERTAINTY = 0.1
FRICTION_PENETRATION_RATIO = 0.05
#: ... and slides at least this many slip speeds (slower, the force noise outweighs friction).
FRICTION_MIN_SLIDE = 5.0
#: Trust in the normal (see :attr:`NormalEstimator.confidence`) from which its slope is
#: used, and the stiffness learnt (below it the slope is not used and the stiffness is held).
TRUSTED_NORMAL = 0.9
#: Smallest cosine of the model's geometric factor: beyond ~80 degrees the contact is not one
#: the force loop can hold, and the factor is not divided by.
MIN_COSINE = 0.17
#: Length of surface the slope is tracked over while the tool slides [m]: the normal's
#: low-pass time constant at the paper's 0.1 m/s feed, fine next to the parts polished (a
#: 0.2 m wave, a 0.3 m cylinder).
DEFAULT_SLOPE_LENGTH = 0.002


class ContactEstimate(NamedTuple):
    """One tick's estimate of the contact, and where on the path the tick is.

    Positions are along the planned surface's outward normal, from the planned point of the
    tick (``x = 0`` on the planned surface; the controller's correction ``e`` is measured the
    same way).

    Attributes:
        t: time [s].
        position: the tool tip's position ``x`` [m] (measured joints).
        force: the pressing force the estimate used [N].
        in_contact: the force shows a contact.
        stiffness: contact stiffness ``k`` along the normal [N/m].
        axial_stiffness: force per metre along the planned normal as the tool axis reads it,
            ``c k`` [N/m] (the loop gain a controller sees).
        surface: the real surface's position ``x_e`` [m], now.
        surface_rate: its rate ``x_e'`` [m/s].
        surface_accel: its acceleration ``x_e''`` [m/s^2] (the rate's filtered derivative).
        normal: the outward surface normal, unit, world axes (three floats).
        friction: the friction coefficient seen [-].
        arc: the tick's position along the strip of passes [m] (NaN off the passes).
        pass_index: the polishing pass (0, 1, ...), -1 off the passes.
        pass_direction: +1 along the first pass's direction, -1 against it, 0 off the passes.
        stiffness_learnt: a contact has taught the stiffness (before, it is the first guess
            or being learnt from the first touch-down's transient).
    """

    t: float
    position: float
    force: float
    in_contact: bool
    stiffness: float
    axial_stiffness: float
    surface: float
    surface_rate: float
    surface_accel: float
    normal: tuple[float, float, float]
    friction: float
    arc: float
    pass_index: int
    pass_direction: int
    stiffness_learnt: bool = True


#: Where on the path a tick is when it is on no pass: ``(arc, pass_index, pass_direction)``.
NO_PATH = (math.nan, -1, 0)


class ContactEstimator:
    """RLS on the contact plus the normal from the force (see the module doc).

    Args:
        dt: control period [s].
        rls: the stiffness and surface estimator.
        normal: the normal estimator.
        sensor_delay_ticks: the F/T reading's transport delay [ticks].
        sensor_cutoff_hz: its low-pass cut-off [Hz]; 0 for none.
        slope_length: length of surface the slope is tracked over while sliding [m].
    """

    def __init__(
        self,
        dt: float,
        rls: ContactRLS,
        normal: NormalEstimator,
        sensor_delay_ticks: int = 0,
        sensor_cutoff_hz: float = 0.0,
        slope_length: float = DEFAULT_SLOPE_LENGTH,
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.rls, self.normal_estimator = rls, normal
        self.delay_ticks = int(non_negative("sensor_delay_ticks", sensor_delay_ticks, "ticks"))
        cutoff = non_negative("sensor_cutoff_hz", sensor_cutoff_hz, "Hz")
        # the sensor's own discretisation, so position and force are filtered alike
        self._alpha = 1.0 - math.exp(-2.0 * math.pi * cutoff * self.dt) if cutoff else 1.0
        filter_lag = (1.0 / (2.0 * math.pi * cutoff)) if cutoff else 0.0
        #: how far behind the present the paired force and position are [s]
        self.lag = self.delay_ticks * self.dt + filter_lag
        self._accel_gain = 1.0 - rls.forgetting  # the rate's derivative over the memory
        # the force's rate, filtered like the normal
        self._rate_gain = 1.0 - math.exp(-self.dt / normal.time_constant)
        #: the real surface's slope under the tool, tracked on the normal's readings
        self.slope = SlopeTracker(self.dt, rls.memory, slope_length, MIN_COSINE)
        self.reset((0.0, 0.0, 1.0))

    def reset(self, normal: tuple[float, float, float], position: float = 0.0) -> None:
        """Start a run: nothing known, the normal at ``normal``, the tool at ``position`` [m]."""
        self.rls.reset()
        self.normal_estimator.reset(normal)
        self.slope.reset()
        self._line = [(position, 0.0, 0.0, 0.0)] * (self.delay_ticks + 1)
        self._head = 0
        self._aligned = (position, 0.0, 0.0, 0.0)
        self._rate_prev = 0.0
        self._accel = 0.0
        self._force_prev = 0.0
        self._force_rate = 0.0
        self._c = 1.0
        self._k_slow = 0.0  # the stiffness estimate over the memory (settled when near it)
        self.estimate: ContactEstimate | None = None

    def _align(self, x: float, velocity: tuple[float, float, float]) -> tuple[float, ...]:
        """Position and velocity delayed and low-passed like the F/T reading."""
        line = self._line
        line[self._head] = (x, *velocity)
        self._head = head = (self._head + 1) % len(line)
        x0, v0, v1, v2 = line[head]
        if self._alpha < 1.0:
            a = self._alpha
            p0, p1, p2, p3 = self._aligned
            x0, v0, v1, v2 = (
                p0 + a * (x0 - p0),
                p1 + a * (v0 - p1),
                p2 + a * (v1 - p2),
                p3 + a * (v2 - p3),
            )
        self._aligned = (x0, v0, v1, v2)
        return self._aligned

    def update(
        self,
        t: float,
        x: float,
        force: float,
        force_world: tuple[float, float, float],
        velocity: tuple[float, float, float],
        n_planned: tuple[float, float, float],
        tool_axis: tuple[float, float, float],
        valid: bool = True,
        where: tuple[float, int, int] = NO_PATH,
    ) -> ContactEstimate:
        """Take one tick's measurements; return (and keep as :attr:`estimate`) the estimate.

        Args:
            t: time [s].
            x: the tool tip's position along the planned outward normal [m].
            force: the pressing force along the tool axis [N].
            force_world: the force of the F/T reading in world axes [N].
            velocity: the tool tip's velocity [m/s], world axes.
            n_planned: the planned outward normal (unit, world axes).
            tool_axis: the tool's outward axis, minus its z (unit, world axes).
            valid: False for a reading the safety supervisor held (no update).
            where: ``(arc, pass_index, pass_direction)`` of the tick on the path.
        """
        x_a, v0, v1, v2 = self._align(x, velocity)
        rls = self.rls
        px, py, pz = n_planned
        self._force_rate += self._rate_gain * (
            (force - self._force_prev) / self.dt - self._force_rate
        )
        self._force_prev = force
        if valid:
            # steady sliding: the stiffness known and the penetration changing slowly next to
            # the sliding speed, so the tool's velocity is tangent to the surface
            k = rls.stiffness
            self._k_slow += self._accel_gain * (k - self._k_slow)
            along = v0 * px + v1 * py + v2 * pz
            t0, t1, t2 = v0 - along * px, v1 - along * py, v2 - along * pz
            speed = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)  # sliding, not pressing in
            steady = (
                rls.in_contact
                and rls.stiffness_uncertainty < FRICTION_STIFFNESS_UNCERTAINTY
                and abs(k - self._k_slow) <= FRICTION_STIFFNESS_UNCERTAINTY * k
                and speed >= FRICTION_MIN_SLIDE * self.normal_estimator.slip_speed
                and abs(self._force_rate) <= FRICTION_PENETRATION_RATIO * speed * k * self._c
            )
            nx, ny, nz = self.normal_estimator.update(force_world, (v0, v1, v2), n_planned, steady)
        else:
            nx, ny, nz = self.normal_estimator.normal
        px, py, pz = n_planned
        ax, ay, az = tool_axis
        normal = self.normal_estimator
        trusted = normal.in_contact and normal.confidence >= TRUSTED_NORMAL
        # the real surface's slope under the tool now and its rate (tracked on each
        # reading, not the low-passed normal: no lag), and the normal of that slope for the
        # model's geometric factor
        slope = self.slope
        along = v0 * px + v1 * py + v2 * pz
        tx, ty, tz = v0 - along * px, v1 - along * py, v2 - along * pz
        if normal.in_contact:
            if valid:
                slide = math.sqrt(tx * tx + ty * ty + tz * tz) * self.dt
                s0, s1, s2 = slope.update(normal.reading, n_planned, slide)
            else:
                s0, s1, s2 = slope.slope
            r0, r1, r2 = slope.rate
        else:
            slope.reset()
            s0, s1, s2 = slope.slope_of((nx, ny, nz), n_planned)
            r0 = r1 = r2 = 0.0
        m0, m1, m2 = px - s0, py - s1, pz - s2
        size = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        m0, m1, m2 = m0 / size, m1 / size, m2 / size
        cos_p = max(m0 * px + m1 * py + m2 * pz, MIN_COSINE)
        cos_a = max(m0 * ax + m1 * ay + m2 * az, MIN_COSINE)
        c = self._c = cos_p * cos_a
        # the rate of the tangent plane at the foot, read along the planned normal through
        # the tip: its rise under the sliding tool, and its turn about the foot, which lies
        # d (n . p) s beside the tip (d the spring's deflection along the normal)
        deflection = max(force, 0.0) / (rls.stiffness * cos_a) if rls.in_contact else 0.0
        rise = s0 * tx + s1 * ty + s2 * tz + deflection * cos_p * (r0 * s0 + r1 * s1 + r2 * s2)
        in_contact = rls.update(
            x_a,
            force,
            c,
            valid,
            rise if trusted else 0.0,
            trusted or not normal.in_contact,
            RATE_UNCERTAINTY if trusted else UNKNOWN_RATE_UNCERTAINTY,
        )
        rate = rls.surface_rate
        self._accel += self._accel_gain * ((rate - self._rate_prev) / self.dt - self._accel)
        self._rate_prev = rate
        k = rls.stiffness
        self.estimate = ContactEstimate(
            t,
            x,
            force,
            in_contact,
            k,
            c * k,
            rls.surface + rate * self.lag if rls.in_contact else x,
            rate,
            self._accel,
            (nx, ny, nz),
            self.normal_estimator.friction,
            *where,
            rls.learnt,
        )
        return self.estimate


_s = setting
#: The estimator's settings (the stack's ``estimation.*``).
ESTIMATION_SETTINGS = (
    _s(
        "estimation.enabled",
        "auto",
        "",
        "run the online contact estimation every tick and log it: 'on', 'off', or 'auto' "
        "(when the controller or orientation compliance reads it)",
        kind="str",
        choices=("auto", "on", "off"),
    ),
    _s(
        "estimation.memory",
        DEFAULT_MEMORY,
        "s",
        "RLS memory: forgetting factor exp(-sim.dt / memory) per sample",
        range_check(0.0, 100.0, low_open=True),
    ),
    _s(
        "estimation.stiffness_initial",
        DEFAULT_STIFFNESS_INITIAL,
        "N/m",
        "first guess of the contact stiffness (stiff on purpose: presses too little first)",
        positive_check,
    ),
    _s(
        "estimation.stiffness_min",
        DEFAULT_STIFFNESS_MIN,
        "N/m",
        "smallest contact stiffness the estimate may take",
        positive_check,
    ),
    _s(
        "estimation.stiffness_max",
        DEFAULT_STIFFNESS_MAX,
        "N/m",
        "largest contact stiffness the estimate may take",
        positive_check,
    ),
    _s(
        "estimation.contact_force",
        0.5,
        "N",
        "force at and above which the estimator takes the tool as in contact",
        positive_check,
    ),
    _s(
        "estimation.excitation_force",
        DEFAULT_EXCITATION_FORCE,
        "N",
        "how far the force must stand off its mean over the memory for the stiffness to be updated",
        non_negative_check,
    ),
    _s(
        "estimation.force_noise",
        DEFAULT_FORCE_NOISE,
        "N",
        "force noise standard deviation the RLS assumes",
        positive_check,
    ),
    _s(
        "estimation.normal_time_constant",
        DEFAULT_NORMAL_TIME_CONSTANT,
        "s",
        "time constant of the surface normal's low-pass",
        positive_check,
    ),
    _s(
        "estimation.friction_time_constant",
        DEFAULT_FRICTION_TIME_CONSTANT,
        "s",
        "time constant of the friction coefficient's low-pass (learnt while the force is steady)",
        positive_check,
    ),
    _s(
        "estimation.friction",
        -1.0,
        "",
        "friction coefficient of pad and part if known (trusted from the start); -1 = unknown, "
        "learnt while sliding steadily",
        range_check(-1.0, 2.0),
    ),
    _s(
        "estimation.slope_length",
        DEFAULT_SLOPE_LENGTH,
        "m",
        "length of surface the slope under the tool is tracked over while sliding (the "
        "estimation memory while at rest)",
        positive_check,
    ),
    _s(
        "estimation.slip_speed",
        DEFAULT_SLIP_SPEED,
        "m/s",
        "sliding speed below which friction is neither removed from the normal nor learnt",
        non_negative_check,
    ),
)


def estimator_from(settings: Mapping[str, Any], dt: float) -> ContactEstimator:
    """Return the estimator of the settings (``estimation.*``; the sensor's ``sensor.*``)."""
    contact = settings["estimation.contact_force"]
    rls = ContactRLS(
        dt,
        settings["estimation.memory"],
        settings["estimation.stiffness_initial"],
        settings["estimation.stiffness_min"],
        settings["estimation.stiffness_max"],
        contact,
        settings["estimation.excitation_force"],
        settings["estimation.force_noise"],
    )
    normal = NormalEstimator(
        dt,
        settings["estimation.normal_time_constant"],
        contact,
        settings["estimation.slip_speed"],
        settings["estimation.friction_time_constant"],
        settings["estimation.friction"] if settings["estimation.friction"] >= 0.0 else math.nan,
    )
    return ContactEstimator(
        dt,
        rls,
        normal,
        settings["sensor.delay_ticks"],
        settings["sensor.cutoff_hz"],
        settings["estimation.slope_length"],
    )
