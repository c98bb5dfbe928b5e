"""The safety supervisor of the whole-arm loop: force limit, sensor faults, contact.

The supervisor sits between the sensor and the controller and between the controller and the
commanded pose. It never changes a tick's numbers while nothing trips: readings pass through
unchanged, the correction is only clamped when it leaves its limit or, before the first touch
and after contact loss, moves toward the part faster than the re-approach speed. When
something trips it either holds (sensor fault: the last good reading is used), or ends the
run: it sets :attr:`Supervisor.status` and the loop retracts (force limit, sensor fault past
its timeout, a search for the part that found nothing) or stops (workspace, solver failure,
tracking). At the end of a run that nothing stopped, :meth:`Supervisor.verdict` judges the
contact itself: only a run that reached the part and pressed with the force loop engaged is
``completed``.

Run statuses, their exit codes and meanings are in :mod:`fr5_admittance.status`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._checks import finite, non_negative, positive
from ..errors import InvalidParameter
from ..status import ABORT_STATUSES, EXIT_CODES, RETRACT_STATUSES, STATUSES

__all__ = [
    "ABORT_STATUSES",
    "EXIT_CODES",
    "RETRACT_STATUSES",
    "STATUSES",
    "PassiveSupervisor",
    "SafetySettings",
    "Supervisor",
]

#: Force limit as a multiple of the set pressing force when no absolute limit is given.
FORCE_LIMIT_RATIO = 2.0
#: Rated force range of the F/T sensor [N] (a 6-axis sensor for a 5 kg arm: +-200 N class);
#: a reading beyond it is a fault, not a force.
SENSOR_RANGE = 200.0
#: Identical non-zero readings for this long are a frozen (stale) sensor [s].
STALE_TIME = 0.05
#: Time without a good reading before the run is aborted as a sensor fault [s].
SENSOR_TIMEOUT = 0.2
#: Largest admittance correction along the normal [m] (paper slope rises 70 mm: 0.1 m).
MAX_CORRECTION = 0.1
#: Tool speed limit [m/s] per world axis: 1 m/s, the TCP speed class of 5 kg cobots, above
#: what the shipped scenarios command (an AC step to 50 N moves the tool at ~0.4 m/s; the
#: ISO 10218-1 reduced speed, 0.25 m/s, would bind there and change the paper's numbers).
TOOL_SPEED = 1.0
#: Below this measured force [N] the tool is taken as out of contact.
CONTACT_FORCE = 0.5
#: Out of contact for this long while pressing is contact loss [s].
CONTACT_LOSS_TIME = 0.1
#: A finite reading beyond the sensor's range this many ticks in a row is a real over-force
#: (a saturated sensor), not a fault: one such tick is a spike and is held.
OVER_RANGE_TICKS = 2
#: Pressing ticks out of contact, after the set force was first reached, beyond which a run
#: that otherwise ran to its end is ``contact_lost`` [-].
CONTACT_LOSS_FRACTION = 0.05
#: Speed [m/s] at which the correction may move toward the part before the first touch and
#: after contact loss ...
APPROACH_SPEED = 0.01
#: ... until the force reaches this fraction of the desired force, in a pressing phase (on the
#: approach, nothing is desired: no landing there): a soft landing, so that the force loop
#: does not drive into the part with the speed it built up in the air.
LANDING_FRACTION = 0.5
#: Retract speed [m/s] and distance [m] along the outward normal after an abort. The retract
#: has to unload the contact faster than a stiffening one loads it: on the 6000 N/m pad 0.1 m/s
#: unloads 4.8 N per 8 ms tick, as fast as the fault matrix's 10x hard spot loads it at the
#: abort (5 N a tick); 0.05 m/s (2.4 N a tick) let the force rise on for one tick after the
#: abort on the kinematic plant (18.0 to 19.9 N) and two on the MuJoCo arm (17.9 to 22.4 N),
#: 0.1 m/s from the abort's tick on (peaks 18.0 and 17.9 N). Still slow: a tenth of the tool
#: speed limit, under ISO 10218-1's 0.25 m/s reduced speed.
RETRACT_SPEED = 0.1
RETRACT_DISTANCE = 0.02
#: Horizon [s] over which the force limit looks ahead at the force's current rise; 0 = one
#: tick more than the arm's own reaction (servo delay and lag, sensor delay and filter), which
#: the scenario computes (``sim/setup.py``, ``reaction_time``).
REACTION_TIME = 0.0
#: Distance [m] between commanded and reached tool position beyond which the path is
#: unreachable.
TRACKING_LIMIT = 0.01
#: Workspace box of the tool tip in the base frame [m]: the FR5's 922 mm reach, above the
#: floor the base stands on.
WORKSPACE_MIN = (-1.0, -1.0, 0.0)
WORKSPACE_MAX = (1.0, 1.0, 1.2)


@dataclass(frozen=True)
class SafetySettings:
    """Limits of the supervisor (all checked; 0 disables a check where noted).

    Attributes:
        force_limit: abort above this measured force [N]; 0 = ``FORCE_LIMIT_RATIO`` x set.
        sensor_range: readings beyond this force norm [N] are faults.
        stale_time: identical non-zero readings this long are a fault [s]; 0 = no check.
        sensor_timeout: abort after this long without a good reading [s].
        max_correction: clamp of the correction along the normal [m].
        tool_speed: tool speed limit per world axis [m/s]; 0 = none (used by the IK).
        contact_force: contact threshold [N].
        contact_loss_time: out of contact this long while pressing = contact loss [s].
        approach_speed: re-approach speed toward the part after contact loss [m/s].
        retract_speed: retract speed after an abort [m/s].
        retract_distance: retract distance after an abort [m].
        tracking_limit: commanded-to-reached tool distance that means unreachable [m].
        reaction_time: look-ahead of the force limit [s]: it trips when the force, extended
            along its present rise for this long, would pass the limit, so that the arm's
            delay in reacting does not carry the force far beyond it; 0 = from the scenario.
        workspace_min: lower corner (3,) of the tool-tip box [m].
        workspace_max: upper corner (3,) of the tool-tip box [m].
    """

    force_limit: float = 0.0
    sensor_range: float = SENSOR_RANGE
    stale_time: float = STALE_TIME
    sensor_timeout: float = SENSOR_TIMEOUT
    max_correction: float = MAX_CORRECTION
    tool_speed: float = TOOL_SPEED
    contact_force: float = CONTACT_FORCE
    contact_loss_time: float = CONTACT_LOSS_TIME
    approach_speed: float = APPROACH_SPEED
    retract_speed: float = RETRACT_SPEED
    retract_distance: float = RETRACT_DISTANCE
    tracking_limit: float = TRACKING_LIMIT
    reaction_time: float = REACTION_TIME
    workspace_min: tuple[float, float, float] = WORKSPACE_MIN
    workspace_max: tuple[float, float, float] = WORKSPACE_MAX

    def __post_init__(self) -> None:
        non_negative("safety.force_limit", self.force_limit, "N")
        for name, unit in (
            ("sensor_range", "N"),
            ("sensor_timeout", "s"),
            ("max_correction", "m"),
            ("contact_force", "N"),
            ("contact_loss_time", "s"),
            ("approach_speed", "m/s"),
            ("retract_speed", "m/s"),
            ("retract_distance", "m"),
            ("tracking_limit", "m"),
        ):
            positive(f"safety.{name}", getattr(self, name), unit)
        non_negative("safety.stale_time", self.stale_time, "s")
        non_negative("safety.tool_speed", self.tool_speed, "m/s")
        non_negative("safety.reaction_time", self.reaction_time, "s")
        low = [finite("safety.workspace_min", v, "m") for v in self.workspace_min]
        high = [finite("safety.workspace_max", v, "m") for v in self.workspace_max]
        if len(low) != 3 or len(high) != 3:
            raise InvalidParameter("safety.workspace", (low, high), "two corners of 3 values [m]")
        for axis, (a, b) in zip("xyz", zip(low, high, strict=True), strict=True):
            if not a < b:
                raise InvalidParameter(
                    f"safety.workspace_{axis}_max", b, f"> safety.workspace_{axis}_min = {a:g} [m]"
                )

    def force_limit_for(self, force: float) -> float:
        """Return the force limit [N] for a set pressing force ``force`` [N]."""
        return self.force_limit or FORCE_LIMIT_RATIO * force

    def outside(self, p_world: np.ndarray) -> np.ndarray:
        """Return a mask of the points (n, 3) [m] outside the workspace box."""
        p = np.atleast_2d(p_world)
        low, high = np.array(self.workspace_min), np.array(self.workspace_max)
        return np.any((p < low) | (p > high), axis=1)


class Supervisor:
    """Per-tick safety checks of one run (state: last good reading, timers, status).

    Args:
        settings: the limits.
        dt: control period [s].
        force: set pressing force [N] (for the default force limit).
        touching_at_start: the run starts at rest on the part (no approach phase); otherwise
            the correction approaches at ``approach_speed`` until the first touch.
        reaction_time: look-ahead of the force limit [s] used when the settings give 0.
    """

    def __init__(
        self,
        settings: SafetySettings,
        dt: float,
        force: float,
        touching_at_start: bool = True,
        reaction_time: float = 0.0,
    ) -> None:
        self.settings = settings
        self.dt = positive("dt", dt, "s")
        self.touching_at_start = bool(touching_at_start)
        horizon = settings.reaction_time or non_negative("reaction_time", reaction_time, "s")
        self._rise_gain = horizon / self.dt  # force rise per tick -> rise over the horizon
        self.force_limit = settings.force_limit_for(positive("force", force, "N"))
        self._stale_ticks = (
            max(2, math.ceil(settings.stale_time / self.dt)) if settings.stale_time else 0
        )
        self._timeout_ticks = max(1, math.ceil(settings.sensor_timeout / self.dt))
        self._loss_ticks = max(1, math.ceil(settings.contact_loss_time / self.dt))
        self._range2 = settings.sensor_range**2
        self._low = tuple(settings.workspace_min)
        self._high = tuple(settings.workspace_max)
        self.reset()

    def reset(self) -> None:
        """Forget the run: no fault, no status, no last reading."""
        self.status = "completed"
        #: True once a status other than ``completed`` is set (an attribute, not a property:
        #: the loop asks every tick)
        self.tripped = False
        self.reason = ""
        self.tick: int | None = None  # the tick the status was set at
        self.sensor_faults = 0
        self.contact_losses = 0
        self._good = 0.0
        self._bad_ticks = 0
        self._last = None
        self._same = 0
        self._out_of_contact = 0
        self.reapproach = not self.touching_at_start
        self._felt = False  # the approach has felt the part (the TD restarted)
        self._force_prev: float | None = None  # no rise on the first reading
        self._tick = 0  # the tick of the last reading
        self._over_range = 0  # finite readings beyond the range in a row
        self._searching = 0  # ticks the approach has held at its deepest without the force
        # the contact over the run, for the verdict: the largest pressing force, whether half
        # the set force was reached, and the pressing ticks (out of contact) after that
        self.peak_force = 0.0
        self.reached = False
        self.pressing_ticks = 0
        self.out_of_contact_ticks = 0

    def trip(self, status: str, tick: int, reason: str) -> None:
        """End the run with ``status`` at ``tick`` (the first trip wins)."""
        if self.status == "completed":
            self.status, self.tick, self.reason = status, tick, reason
            self.tripped = status != "completed"

    def reading(self, tick: int, wrench: np.ndarray, force: float) -> float:
        """Return the pressing force [N] to use: ``force``, or the last good one on a fault.

        Args:
            tick: tick index.
            wrench: the sensor reading (6,) [N, N m].
            force: its pressing force [N].
        """
        self._tick = tick
        values = wrench.tolist()
        fx, fy, fz = values[0], values[1], values[2]
        norm2 = fx * fx + fy * fy + fz * fz
        # one finite test for every channel: a sum is NaN or inf if any term is
        fault = not math.isfinite(sum(values) + norm2 + force)
        if not fault:
            fault = norm2 > self._range2
            if fault:
                # beyond the range but finite: a spike if alone, a real (saturating) force
                # if it lasts; a NaN or a frozen reading is a fault however long it lasts
                self._over_range += 1
                if self._over_range >= OVER_RANGE_TICKS:
                    self.trip(
                        "aborted_force_limit",
                        tick,
                        f"the F/T reading {math.sqrt(norm2):.4g} N is beyond the sensor's range "
                        f"{self.settings.sensor_range:.4g} N for {self._over_range} ticks: "
                        "an over-force contact",
                    )
            else:
                self._over_range = 0
        if not fault and self._stale_ticks:
            if force != 0.0 and values == self._last:
                self._same += 1
            else:
                self._same = 0
            self._last = values
            fault = self._same >= self._stale_ticks
        if not fault:
            self._bad_ticks = 0
            self._good = force
            return force
        self.sensor_faults += 1
        self._bad_ticks += 1
        if self._bad_ticks >= self._timeout_ticks:
            self.trip("sensor_fault", tick, f"no good F/T reading for {self._bad_ticks} ticks")
        return self._good

    def force(self, tick: int, force: float) -> None:
        """Trip ``aborted_force_limit`` if ``force`` [N], or its look-ahead, passes the limit."""
        previous = force if self._force_prev is None else self._force_prev
        rise = max(force - previous, 0.0) * self._rise_gain
        self._force_prev = force
        if force + rise > self.force_limit:
            ahead = f" (rising to {force + rise:.4g} N within the reaction time)" if rise else ""
            self.trip(
                "aborted_force_limit",
                tick,
                f"force {force:.4g} N{ahead} above the limit {self.force_limit:.4g} N",
            )

    def contact(self, force: float, desired: float, setpoint: float) -> bool:
        """Track the contact; return True at a touch-down (the approach first feels the part).

        Before the first touch (a run with an approach) and after contact loss (out of
        contact while pressing for ``contact_loss_time``) the correction may move toward the
        part only at ``approach_speed`` (:meth:`correction`), so the tool meets the part
        slowly whatever the force loop asks; the limit holds until the force reaches
        ``LANDING_FRACTION`` of the desired force (soft landing).

        A touch-down is felt only where a force is asked for (``desired > 0``): on the
        approach, where nothing is to be pressed, half of nothing is no landing, and a
        reading over ``contact_force`` there (the part met early, or the tool's own
        acceleration and vibration on an arm that is not rigid: measured on the MuJoCo FR5,
        up to 0.52 N in the air with the 0.1 N sensor noise) neither restarts the controller
        nor lifts the approach's speed limit. The force loop may still back away from a part
        met early; toward it the correction keeps the approach speed until the pressing
        phases' force is half felt.

        Args:
            force: measured pressing force [N].
            desired: the desired force of this tick [N] (0 outside the pressing phases).
            setpoint: the controller's (shaped) setpoint of this tick [N].
        """
        threshold = self.settings.contact_force
        if desired > 0.0:
            if force > self.peak_force:
                self.peak_force = force
            if self.reached:
                self.pressing_ticks += 1
                if force < threshold:
                    self.out_of_contact_ticks += 1
            elif force >= LANDING_FRACTION * desired:
                self.reached = True
        if desired > 0.0 and setpoint > 2.0 * threshold and force < threshold:
            self._out_of_contact += 1
            if self._out_of_contact >= self._loss_ticks and not self.reapproach:
                self.reapproach = True
                self._felt = False
                self.contact_losses += 1
            return False
        self._out_of_contact = 0
        if not self.reapproach or force < threshold or desired <= 0.0:
            return False
        touch = not self._felt
        self._felt = True
        if force >= LANDING_FRACTION * desired:
            self.reapproach = False
        return touch

    def correction(self, e: float, e_prev: float) -> float:
        """Return the correction [m] clamped to its limit and, after contact loss, in rate.

        A search for the part (before the first touch, or after contact loss) that holds at
        the deepest correction allowed, ``-max_correction``, for ``contact_loss_time``
        without reaching half the set force ends the run: ``no_contact`` if it never felt
        the part, ``force_not_reached`` if it never pressed with half the force,
        ``contact_lost`` if it had and lost it.
        """
        limit = self.settings.max_correction
        clamped = min(max(e, -limit), limit)
        if self.reapproach:
            clamped = max(clamped, e_prev - self.settings.approach_speed * self.dt)
            if clamped <= -limit:  # the search commands its deepest correction
                self._searching += 1
                if self._searching >= self._loss_ticks:
                    self._give_up_search()
            else:
                self._searching = 0
        return clamped

    def _give_up_search(self) -> None:
        depth = f"{1e3 * self.settings.max_correction:.4g} mm (safety.max_correction)"
        if self.reached:
            status, what = "contact_lost", "lost the part"
        elif self.peak_force >= self.settings.contact_force:
            status, what = "force_not_reached", "never pressed with half the set force"
        else:
            status, what = "no_contact", "never touched the part"
        self.trip(
            status,
            self._tick,
            f"the tool {what}: it searched {depth} beyond the planned surface "
            f"(peak force {self.peak_force:.3g} N)",
        )

    def verdict(self, tick: int, force: float) -> str:
        """Judge a run that ran to its end; return (and set) its status.

        ``no_contact`` if the pressing force never passed ``contact_force``,
        ``force_not_reached`` if it never reached half of ``force`` [N] (the set force),
        ``contact_lost`` if, after reaching it, more than :data:`CONTACT_LOSS_FRACTION` of
        the pressing ticks were out of contact; otherwise ``completed``. A status already set
        stays.
        """
        threshold = self.settings.contact_force
        if self.peak_force < threshold:
            self.trip(
                "no_contact",
                tick,
                f"the pressing force never passed safety.contact_force = {threshold:g} N "
                f"(peak {self.peak_force:.3g} N)",
            )
        elif not self.reached:
            self.trip(
                "force_not_reached",
                tick,
                f"the pressing force peaked at {self.peak_force:.3g} N, below half the set "
                f"force {force:g} N",
            )
        elif self.out_of_contact_ticks > CONTACT_LOSS_FRACTION * self.pressing_ticks:
            self.trip(
                "contact_lost",
                tick,
                f"out of contact on {self.out_of_contact_ticks} of {self.pressing_ticks} "
                f"pressing ticks after the set force was reached (more than "
                f"{100 * CONTACT_LOSS_FRACTION:g} %)",
            )
        return self.status

    def workspace(self, tick: int, p_tip: object) -> None:
        """Trip ``workspace_violation`` if the tool tip [m] ((3,) array or floats) is outside."""
        x, y, z = p_tip.tolist() if isinstance(p_tip, np.ndarray) else p_tip
        (x0, y0, z0), (x1, y1, z1) = self._low, self._high
        if not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1):
            self.trip(
                "workspace_violation",
                tick,
                f"tool tip {np.round(p_tip, 4).tolist()} m outside the workspace box",
            )

    def tracking(self, tick: int, distance: float) -> None:
        """Trip ``unreachable`` if the IK is ``distance`` [m] behind the commanded pose."""
        if distance > self.settings.tracking_limit:
            self.trip(
                "unreachable",
                tick,
                f"the IK is {1e3 * distance:.3g} mm behind the commanded tool pose",
            )


class PassiveSupervisor:
    """The supervisor of a run without safety checks (``safety.enabled = false``).

    Same questions, answers that never intervene: readings pass, nothing trips, the
    correction is not clamped. The loop asks it exactly as it asks :class:`Supervisor`.
    """

    settings = SafetySettings()
    force_limit = None
    status = "completed"
    reason = ""
    tick = None
    reapproach = False
    tripped = False

    def reset(self) -> None:
        """Nothing to forget."""

    def trip(self, status: str, tick: int, reason: str) -> None:
        """A run without a supervisor cannot end early: the error is raised instead."""
        raise RuntimeError(f"{status} at tick {tick}: {reason} (safety.enabled is false)")

    def reading(self, tick: int, wrench: np.ndarray, force: float) -> float:
        """Every reading is used as it is."""
        return force

    def force(self, tick: int, force: float) -> None:
        """No force limit."""

    def workspace(self, tick: int, p_tip: object) -> None:
        """No workspace box."""

    def contact(self, force: float, desired: float, setpoint: float) -> bool:
        """No soft landing: never a touch-down to restart from."""
        return False

    def correction(self, e: float, e_prev: float) -> float:
        """No clamp."""
        return e

    def tracking(self, tick: int, distance: float) -> None:
        """No tracking check."""

    def verdict(self, tick: int, force: float) -> str:
        """No judgement of the contact: a run that ran to its end is completed."""
        return self.status
