"""Runs paced against the wall clock: absolute deadlines, per-tick timing and a watchdog.

:class:`RealtimeRunner` is the :class:`~fr5_admittance.runner.Runner`'s own loop with the
plant behind a :class:`PacedPlant`, which holds each command until its deadline, measures the
tick and watches it. Tick ``k`` of period ``dt`` on the grid ``r_k = r_0 + k dt`` (``r_0``:
when the first reading arrived):

- at ``r_k`` the command of tick ``k - 1`` goes to the plant and its reading comes back (the
  plant's I/O), then the stack computes the command of tick ``k`` (the compute time);
- that command's deadline is ``r_{k+1}``: it is held until then and sent, or sent at once if
  it is ready only later; its lateness is when it went out minus its deadline, whether the
  tick overran (I/O and compute longer than the period) or the system woke the loop late. A
  command more than :data:`MISS_TOLERANCE` of a period late missed its deadline. Deadlines
  are absolute: a late tick does not shift the ones after it, except that the next deadline
  is the next grid point at least half a period after the late send, so commands never bunch
  (the grid points skipped are counted);
- the watchdog: a command later than ``max_lateness`` (one period unless given) is a safe
  stop, status ``deadline_missed``: the arm holds the command sent last and, if the tool was
  in contact, retracts along the normal (``ControllerStack.safe_stop``). A plant that does
  not answer in time ends the run itself (:class:`~fr5_admittance.plants.plant.PlantFault`).

``priority`` > 0 runs the loop's thread under the real-time scheduler (Linux ``SCHED_FIFO`` at
that priority) for the run, as a robot PC would; it needs the right to (``CAP_SYS_NICE`` or an
``rtprio`` limit), which :func:`check_priority` tries before the run.

A plant stepped against the wall clock (a robot) starts the stack from its measured joints,
which it let the run start near the planned ones; if it zeroed its F/T sensor there
(``zero_sensor``), a stored tool payload's offsets are set to that zero
(:meth:`~fr5_admittance.stack.payload.Payload.zeroed`). A payload identification (a simulated
plant's) runs before the timed run, unpaced; a robot's payload is stored, never identified by
moving it here.

A Ctrl-C (or SIGTERM) while a command goes to the plant and its reading comes back is held
until the plant has answered (at most its time-out), so the ticks counted are exactly the
commands the plant was sent.

Whatever ends the run (its end, an abort, a plant fault, Ctrl-C, an error), the plant is
closed (the FR5 driver ends its servo stream there), and :attr:`RealtimeRunner.timing`
summarises the ticks (:meth:`TickTiming.summary`, the ``realtime`` key of ``polish --json``).
The log's metadata says when (``time.monotonic()``, a clock every process of the machine
shares) the watchdog or a plant fault set the status: ``status_monotonic_s``.
"""

from __future__ import annotations

import math
import os
import time
from array import array
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ._output import DeferredInterrupt
from .analysis.run_metrics import DEFAULT_STEADY_WINDOW
from .errors import Fr5AdmittanceError
from .plants.plant import Observation, Plant, PlantFault
from .runner import Runner
from .sim.log import TickLog

if TYPE_CHECKING:
    from .stack.stack import ControllerStack

__all__ = [
    "MAX_PRIORITY",
    "PacedPlant",
    "RealtimeRunner",
    "TickTiming",
    "check_priority",
    "real_time_priority",
]

#: Fraction of a period a late command's successor waits at least, so commands never bunch.
MIN_GAP = 0.5
#: A command that goes out more than this fraction of a period after its deadline missed it
#: (the wake-up jitter of a sleeping loop, ~0.1 ms here, is not a miss; 0.8 ms at 8 ms is).
MISS_TOLERANCE = 0.1
#: Highest ``SCHED_FIFO`` priority Linux offers.
MAX_PRIORITY = 99


def real_time_priority(priority: int) -> Callable[[], None]:
    """Run the calling thread under ``SCHED_FIFO`` at ``priority``; return how to undo it.

    ``priority`` 0 changes nothing. Threads started afterwards inherit the policy.

    Raises:
        PermissionError: the process may not use the real-time scheduler.
        OSError: the system has no such scheduler.
    """
    if not priority:
        return lambda: None
    policy, param = os.sched_getscheduler(0), os.sched_getparam(0)
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
    return lambda: os.sched_setscheduler(0, policy, param)


def check_priority(priority: int, key: str = "realtime.priority") -> None:
    """Refuse a real-time priority this process cannot have (tried, then undone).

    Raises:
        InvalidParameter: names ``key``, the value and what is allowed here.
    """
    from .errors import InvalidParameter

    if not priority:
        return
    try:
        real_time_priority(priority)()
    except (AttributeError, OSError) as error:  # AttributeError: not Linux
        why = getattr(error, "strerror", None) or "no real-time scheduler on this system"
        raise InvalidParameter(
            key,
            priority,
            "0 here: this process may not run under the real-time scheduler "
            f"({why}; it needs CAP_SYS_NICE or an rtprio limit)",
        ) from None


def _ms(values: np.ndarray, percent: float) -> float | None:
    return float(1e3 * np.percentile(values, percent)) if values.size else None


class TickTiming:
    """Per-tick timing of a paced run (see the module doc).

    Args:
        dt: the control period [s].
        max_lateness: the watchdog's limit [s].

    Attributes:
        late: per tick, when its command went out minus its deadline [s].
        compute: per tick, from the reading to the command (stack and log) [s].
        io: per tick, the plant's step (send the command, read the state) [s].
        overruns: ticks whose command was not ready by its deadline.
        skipped: grid points skipped after late ticks.
    """

    def __init__(self, dt: float, max_lateness: float) -> None:
        self.dt, self.max_lateness = dt, max_lateness
        self.late, self.compute, self.io = array("d"), array("d"), array("d")
        self.overruns = self.skipped = 0

    @property
    def ticks(self) -> int:
        """Commands paced so far."""
        return len(self.late)

    def summary(self) -> dict[str, Any]:
        """Return the run's timing: counts, and p50 / p99 / max in ms (``None`` if no tick).

        Keys: ``period_s``, ``ticks``, ``missed`` (commands more than
        :data:`MISS_TOLERANCE` of a period late), ``met_fraction``, ``overruns`` (commands
        not ready by their deadline), ``over_one_period`` (more than a period late),
        ``skipped_periods``, ``max_lateness_s`` (the watchdog's limit), then ``late_*_ms``,
        ``compute_*_ms`` and ``io_*_ms`` with ``*`` = ``p50``, ``p99``, ``max``.
        """
        series = {
            name: np.frombuffer(values) if values else np.zeros(0)
            for name, values in (("late", self.late), ("compute", self.compute), ("io", self.io))
        }
        late = series["late"]
        n = late.size
        missed = int(np.count_nonzero(late > MISS_TOLERANCE * self.dt))
        out: dict[str, Any] = {
            "period_s": self.dt,
            "ticks": n,
            "missed": missed,
            "met_fraction": (n - missed) / n if n else None,
            "overruns": self.overruns,
            "over_one_period": int(np.count_nonzero(late > self.dt)),
            "skipped_periods": self.skipped,
            "max_lateness_s": self.max_lateness,
        }
        series["late"] = np.maximum(late, 0.0)
        for name, values in series.items():
            out[f"{name}_p50_ms"] = _ms(values, 50)
            out[f"{name}_p99_ms"] = _ms(values, 99)
            out[f"{name}_max_ms"] = _ms(values, 100)
        return out


class PacedPlant:
    """A plant stepped at absolute deadlines, timed and watched (see the module doc).

    Args:
        plant: the plant to pace.
        dt: the control period [s].
        max_lateness: a command later than this calls ``on_late`` [s].
        on_late: called as ``on_late(lateness)`` after such a command was sent.
        clock: the clock [s] (monotonic).
        sleep: how to wait [s].
        on_start: called with the plant's first observation (``None``: nothing).
    """

    def __init__(
        self,
        plant: Plant,
        dt: float,
        max_lateness: float,
        on_late: Callable[[float], None],
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
        on_start: Callable[[Observation], None] | None = None,
    ) -> None:
        self.plant, self.dt = plant, dt
        self.on_late, self.clock, self.sleep = on_late, clock, sleep
        self.on_start = on_start
        self.timing = TickTiming(dt, max_lateness)
        self._deadline = self._observed = 0.0

    @property
    def truth(self):
        """The paced plant's truth."""
        return self.plant.truth

    def reset(self, q0: np.ndarray) -> Observation:
        """Reset the plant; the grid starts when its first reading arrives."""
        observation = self.plant.reset(q0)
        if self.on_start is not None:
            self.on_start(observation)
        self._observed = now = self.clock()
        self._deadline = now + self.dt
        return observation

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Hold ``q_cmd`` until its deadline (or send it at once if late); step the plant."""
        clock, timing, deadline = self.clock, self.timing, self._deadline
        ready = clock()
        timing.compute.append(ready - self._observed)
        if ready < deadline:
            self._wait_until(deadline)
        else:
            timing.overruns += 1
        sent = clock()
        late = sent - deadline
        # a Ctrl-C between timing the command and the plant's answer waits for the answer
        # (at most the plant's time-out): a command timed is a command sent, and the other
        # way round
        with DeferredInterrupt() as held:
            timing.late.append(late)
            observation = self.plant.step(q_cmd)
        held.deliver()
        self._observed = clock()
        timing.io.append(self._observed - sent)
        self._deadline = self._next_deadline(deadline, sent)
        if late > timing.max_lateness:
            self.on_late(late)
        return observation

    def _wait_until(self, when: float) -> None:
        remaining = when - self.clock()
        while remaining > 0.0:  # a sleep may return early
            self.sleep(remaining)
            remaining = when - self.clock()

    def _next_deadline(self, deadline: float, sent: float) -> float:
        following = deadline + self.dt
        earliest = sent + MIN_GAP * self.dt
        if following < earliest:
            skip = math.ceil((earliest - following) / self.dt)
            self.timing.skipped += skip
            following += skip * self.dt
        return following

    def close(self) -> None:
        """Close the paced plant."""
        self.plant.close()


class RealtimeRunner(Runner):
    """A :class:`~fr5_admittance.runner.Runner` paced in wall-clock time (see the module doc).

    Args:
        stack: the controller stack (with a safety supervisor: the watchdog stops through it).
        plant: the plant it drives.
        steady_window: final window of the pressing phases for the band and RMS [s].
        workpiece: the part (nominal and actual surface), for views and replays.
        max_lateness: the watchdog's limit [s]; 0 = one control period.
        priority: ``SCHED_FIFO`` priority of the loop's thread during a run (0: unchanged).

    Attributes:
        timing: the last run's :class:`TickTiming` (``None`` before a run).
    """

    def __init__(
        self,
        stack: ControllerStack,
        plant: Plant,
        steady_window: float = DEFAULT_STEADY_WINDOW,
        workpiece=None,
        max_lateness: float = 0.0,
        priority: int = 0,
    ) -> None:
        super().__init__(stack, plant, steady_window, workpiece)
        self.max_lateness = max_lateness or stack.dt
        self.priority = priority
        self.timing: TickTiming | None = None
        self._zeroes_sensor = False

    def run(
        self,
        progress: Callable[[int, int], None] | None = None,
        on_tick: Callable[[int, TickLog], None] | None = None,
    ) -> TickLog:
        """Run every tick of the path in wall-clock time; return the log (see :meth:`Runner.run`).

        A :class:`~fr5_admittance.plants.plant.PlantFault` ends the run with its status (a
        status set before it stays, the fault joins its reason); the plant is closed on
        every way out, and ``log.meta["realtime"]`` holds :attr:`timing`'s summary.
        """
        inner = self.plant
        robot = getattr(inner, "wall_clock", False)
        if self.calibration is not None and self.stack.payload is None:
            if robot:  # the settings refuse this; never move a robot unpaced
                raise Fr5AdmittanceError(
                    "payload identification is not run on a plant paced in wall-clock time: "
                    "use payload.compensation = 'stored'"
                )
            self.calibrate()  # a simulated plant's set-up, before the timed run
        start = self._start_at_measured if robot else None
        self._zeroes_sensor = bool(getattr(inner, "zero_sensor", False))
        paced = PacedPlant(inner, self.dt, self.max_lateness, self._late, on_start=start)
        self.timing, self.plant = paced.timing, paced
        restore = real_time_priority(self.priority)
        try:
            return super().run(progress, on_tick)
        except PlantFault as fault:
            self._plant_stopped(fault)
            return self.log
        finally:
            self.plant = inner
            restore()
            try:
                inner.close()
            finally:
                self._close_log(inner)

    def _start_at_measured(self, observation: Observation) -> None:
        """A robot is where it is: the stack starts from the measured joints.

        The plant let the run start only near the start pose; commanding on from where the
        arm is, not from the planned joints, keeps the stack's commanded joints the arm's
        own, and the IK closes the small gap to the path within its velocity and tool-speed
        limits.
        """
        stack = self.stack
        stack.q0 = np.array(observation.q, dtype=float)
        stack.reset()
        if stack.payload is not None and self._zeroes_sensor:
            # the sensor was zeroed here, at rest: the stored tool's weight at this
            # orientation is in the zero already
            stack.payload = stack.payload.zeroed(stack.sensor_rotation(stack.q0))

    def _late(self, lateness: float) -> None:
        """The watchdog: a command later than ``max_lateness`` stops the run safely."""
        if not self.stack.supervisor.tripped:
            self.log.meta["status_monotonic_s"] = time.monotonic()
        self.stack.safe_stop(
            "deadline_missed",
            f"a command was {1e3 * lateness:.3g} ms late, more than the "
            f"{1e3 * self.max_lateness:.3g} ms allowed (realtime.max_lateness)",
        )

    def _plant_stopped(self, fault: PlantFault) -> None:
        meta, k = self.log.meta, self.stack.tick
        if meta.get("status", "completed") == "completed":
            meta.update(status=fault.status, status_tick=k, status_time_s=k * self.dt)
            meta["status_monotonic_s"] = time.monotonic()
            meta["reason"] = fault.reason
        else:
            meta["reason"] = f"{meta.get('reason', '')}; then {fault.status}: {fault.reason}"
        self.log.flush()

    def _close_log(self, plant: Plant) -> None:
        if self.log is None:
            return
        self.log.meta["realtime"] = self.timing.summary()
        answers = getattr(plant, "stop_answers", None)
        if answers is not None:
            self.log.meta["robot_stop"] = dict(answers)
