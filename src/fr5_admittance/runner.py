"""The runner: one controller stack on one plant, tick after tick, into one log.

:class:`Runner` is all a run is: the plant is reset to the start joints, then each tick the
stack turns the plant's observation into a joint command and the plant answers with the next
observation; the log keeps the stack's record and the plant's truth side by side, and the
metrics accumulate as the log fills. The stack never sees the plant, nor the plant the stack.

While the ticks run, the objects that existed before are frozen out of the garbage
collector's passes (:func:`~fr5_admittance._heap.set_up_frozen`): a full pass over a
set-up's 50,000 objects takes tens of milliseconds on a slow machine, past the watchdog of a
real arm's 8 ms period. They are let go again when the run ends.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ._heap import set_up_frozen
from .analysis.run_metrics import DEFAULT_STEADY_WINDOW, FORCE_METRIC_PHASES, RunMetrics
from .errors import Fr5AdmittanceError
from .planning import Phase
from .plants.plant import TRUTH_CHANNELS, Plant
from .sim.log import MEMORY_TICKS, TickLog
from .stack.payload import Calibration, Payload, identify_payload
from .stack.record import stack_channels

if TYPE_CHECKING:  # the stack needs Pinocchio; a settings check needs only the channels
    from .stack.stack import ControllerStack

__all__ = ["Runner", "log_channels", "true_force_block"]


def log_channels(nv: int) -> dict[str, tuple[tuple[int, ...], str]]:
    """Return a run's log channels: the stack's record (``nv`` joints), then the truth."""
    return {**stack_channels(nv), **TRUTH_CHANNELS}


def true_force_block(block):
    """A log block whose force channels are the plant's true contact force along the tool.

    Fed to a second :class:`~fr5_admittance.analysis.run_metrics.RunMetrics`, it gives the
    force metrics of what the part really felt (NaN throughout for a plant without truth).
    """
    true = block["force_tool"]
    return {**block, "force_measured": true, "force_raw": true}


class Runner:
    """A controller stack driving a plant (see the module doc).

    Args:
        stack: the controller stack.
        plant: the plant it drives.
        steady_window: final window of the pressing phases for the band and RMS [s].
        workpiece: the part (nominal and actual surface), for views and replays.

    Attributes:
        log: the run's log (opened by :meth:`open_log`, or by :meth:`run` if not).
        metrics: the run's metrics, accumulated as the log fills.
        true_metrics: the force metrics of the plant's true contact force along the tool.
        warnings: settings that had no effect or a doubtful one (set by the builder).
        calibration: the payload identification to run before the first run (set by the
            builder when the plant's readings include the tool's weight), or ``None``.
    """

    def __init__(
        self,
        stack: ControllerStack,
        plant: Plant,
        steady_window: float = DEFAULT_STEADY_WINDOW,
        workpiece=None,
    ) -> None:
        self.stack, self.plant = stack, plant
        self.steady_window = steady_window
        self.workpiece = workpiece
        self.ticks = len(stack.path)
        self.channels = log_channels(stack.robot.nv)
        self.metrics: RunMetrics | None = None
        self.true_metrics: RunMetrics | None = None
        self.log: TickLog | None = None
        self.warnings: list[str] = []
        self.calibration: Calibration | None = None
        if self.ticks <= MEMORY_TICKS:
            self.open_log()

    # what the stack and the plant hold, by the names a reader of a run looks for
    dt = property(lambda self: self.stack.dt)
    path = property(lambda self: self.stack.path)
    robot = property(lambda self: self.stack.robot)
    force = property(lambda self: self.stack.force)
    q0 = property(lambda self: self.stack.q0)
    tool_frame = property(lambda self: self.stack.tool_frame)

    @property
    def supervisor(self):
        """The stack's safety supervisor, or ``None`` if it runs without one."""
        return self.stack.supervisor if self.stack.supervised else None

    def open_log(
        self,
        spool_dir: str | Path | None = None,
        every: int = 1,
        memory_ticks: int = MEMORY_TICKS,
    ) -> TickLog:
        """Start a fresh log (and metrics) for the next run; return it.

        Args:
            spool_dir: folder for the chunks of a log too long for memory.
            every: keep one tick in ``every`` in the log (the metrics see every tick).
            memory_ticks: rows the log holds in memory before it streams to ``spool_dir``.
        """
        self.metrics = self.new_metrics()
        self.true_metrics = self.new_metrics(forces_only=True)
        self.log = TickLog(
            self.ticks,
            self.channels,
            every=every,
            memory_ticks=memory_ticks,
            spool_dir=spool_dir,
            on_block=self._add_block,
        )
        return self.log

    def new_metrics(
        self, steady_window: float | None = None, forces_only: bool = False
    ) -> RunMetrics:
        """Return empty metrics of this run's path (``steady_window`` [s]: the run's).

        ``forces_only``: the force metrics alone (for the true force,
        :func:`true_force_block`).
        """
        pressing = [span for span in self.path.phase_spans() if span[0] in FORCE_METRIC_PHASES]
        end = pressing[-1][2] - 1 if pressing else 0
        limits = self.robot.limits
        return RunMetrics(
            self.force,
            tuple(int(p) for p in FORCE_METRIC_PHASES),
            int(Phase.POLISH),
            end * self.dt,
            self.steady_window if steady_window is None else steady_window,
            limits.lower,
            limits.upper,
            limits.velocity,
            forces_only,
        )

    def _add_block(self, block) -> None:
        self.metrics.add(block)
        if self.has_truth(block):
            self.true_metrics.add(true_force_block(block))

    @staticmethod
    def has_truth(block) -> bool:
        """Whether a log block carries a plant's truth (a real robot's is NaN throughout)."""
        return not np.isnan(block["force_tool"]).all()

    def run(
        self,
        progress: Callable[[int, int], None] | None = None,
        on_tick: Callable[[int, TickLog], None] | None = None,
    ) -> TickLog:
        """Run every tick of the path; return the log (the ticks run so far if interrupted).

        Args:
            progress: called as ``progress(tick, ticks)`` about every 1 % of the run.
            on_tick: called as ``on_tick(tick, log)`` after each tick (a live view; the tick's
                values are ``log.latest()``).
        """
        if self.log is None or self.log.ticks:
            self.open_log()
        if self.calibration is not None and self.stack.payload is None:
            self.calibrate()
        stack, plant, log, ticks = self.stack, self.plant, self.log, self.ticks
        every = max(1, ticks // 100)
        log.meta.update(status="completed")
        stack.reset()
        observation = plant.reset(stack.q0)
        command = None
        with set_up_frozen():
            for k in range(ticks):
                if k:
                    observation = plant.step(command)
                command = stack.step(observation)
                log.append(stack.record + plant.truth)
                if stack.supervisor.tripped:
                    self._record_status()
                if on_tick is not None:
                    on_tick(k, log)
                if progress is not None and k % every == 0:
                    progress(k, ticks)
                if stack.done:
                    break
            else:
                stack.finish()  # every tick ran: judge the contact itself
                self._record_status()
        log.flush()  # the metrics see every tick run
        return log

    def calibrate(self) -> Payload:
        """Identify the tool on the sensor from static poses; give it to the stack; return it.

        The readings of :meth:`static_readings` at the :attr:`calibration`'s poses go to
        :func:`~fr5_admittance.stack.payload.identify_payload`. The run itself then starts
        from a fresh reset at the path's start.
        """
        payload = identify_payload(*self.static_readings(self.calibration))
        self.stack.payload = payload
        return payload

    def static_readings(self, calibration: Calibration) -> tuple[list, list]:
        """Hold the arm at each of ``calibration``'s poses; return the orientations and readings.

        The plant is reset to the calibration's start, moved through its poses and held at
        each; the mean reading of the second half of each hold is returned with the sensor's
        orientation from the mean measured joints (the stack's own kinematics: only the
        plant protocol is used).

        Returns:
            ``(rotations, wrenches)``: per pose, ``R_world_sensor`` (3, 3) and the reading (6,).

        Raises:
            Fr5AdmittanceError: a reading was not finite, or the tool touched the part (as
                far as the plant's truth tells).
        """
        import pinocchio as pin  # here: a settings check imports this module, not Pinocchio

        plant, robot = self.plant, self.robot
        data = robot.model.createData()
        sensor = robot.frame_id("ft_sensor")
        plant.reset(calibration.start)
        held: dict[int, list] = {}
        for command, pose in calibration.moves(self.dt):
            observation = plant.step(command)
            truth = plant.truth
            if truth is not None and truth.force_normal > 0.0:
                raise Fr5AdmittanceError(
                    "payload identification: the tool touched the part; raise payload.lift"
                )
            if pose is not None:
                held.setdefault(pose, []).append(observation)
        rotations, wrenches = [], []
        for pose in sorted(held):
            kept = held[pose][len(held[pose]) // 2 :]
            wrench = np.mean([o.wrench for o in kept], axis=0)
            if not np.all(np.isfinite(wrench)):
                raise Fr5AdmittanceError(
                    f"payload identification: the F/T reading at pose {pose + 1} is not finite"
                )
            pin.framesForwardKinematics(robot.model, data, np.mean([o.q for o in kept], axis=0))
            rotations.append(data.oMf[sensor].rotation.copy())
            wrenches.append(wrench)
        return rotations, wrenches

    def _record_status(self) -> None:
        sup = self.stack.supervisor
        if sup.tripped:
            self.log.meta.update(
                status=sup.status,
                status_tick=sup.tick,
                status_time_s=sup.tick * self.dt,
                reason=sup.reason,
            )
