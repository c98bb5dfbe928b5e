"""Fault injection on the whole-arm loop: a matrix of faults x controllers, with verdicts.

The base run is short and fast: the FR5 experiment (8 ms ServoJ period, 10 N, pad on steel)
on a 30 mm line, with an approach from 10 mm above the planned surface so that a part higher
or lower than planned is met by the force loop, not at rest. Each fault is a set of setting
overrides and/or a change to the built loop (a sensor corruption, a failing QP backend, a
start next to or outside a joint limit). For each run the matrix reports the peak measured
force, the joint-limit violations (ticks at which a joint moved further outside its limits),
the final status against the expected one, and the time to recover.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..ik import DiffIK
from ..ik.backends import Backend, BackendResult
from ..planning import IN_CONTACT_PHASES, Phase
from ..runner import Runner
from ..runs import load_scenario
from .scenario import build

__all__ = [
    "FAULTS",
    "MATRIX_CONTROLLERS",
    "FailingBackend",
    "Fault",
    "FaultResult",
    "run_fault",
    "run_matrix",
]

#: The base scenario and its overrides: short, 8 ms, approach from 10 mm above.
BASE_SCENARIO = "fr5-experiment"
BASE_OVERRIDES = (
    'path.kind="line"',
    "path.length=0.03",
    "sim.steady_window=1.0",
    "path.dwell=1.0",
    "path.approach_height=0.01",
    "path.lead_out=0.005",
    "safety.max_correction=0.02",
)
#: Controllers the matrix runs by default.
MATRIX_CONTROLLERS = ("AC", "AAC", "TD+AAC")
#: The fault starts this long after the polishing phase begins [s].
FAULT_DELAY = 0.3
#: Recovered once the true force stays within this fraction of the set force [-] ...
RECOVERY_BAND = 0.2
#: ... or within this absolute band [N], whichever is wider.
RECOVERY_BAND_MIN = 1.0
#: A joint moving further outside its limits by more than this counts as a violation [rad].
VIOLATION_EPS = 1e-9
#: Margin of the near-limit start inside the limit, and the excess of the outside start [rad].
NEAR_LIMIT = 0.01
OUTSIDE_LIMIT = 0.05
#: The joint started near / outside its limit: the wrist spin (free for a round pad).
LIMIT_JOINT = 5
#: Injected faults' sizes.
SPIKE_FORCE = 210.0  # [N] the raw reading's F_z, beyond the sensor's 200 N range
DROPOUT_TIME = 0.05  # [s]
BIAS_DRIFT = 0.5  # [N/s]
SERVO_DELAY = 5  # [ticks]
SOLVER_FAILURE_TICKS = 20  # [ticks]
SURFACE_OFFSET = 0.005  # [m]
HARD_SPOT_FACTOR = 10.0  # [-]


@dataclass(frozen=True)
class Fault:
    """One injected fault.

    Attributes:
        name: short label.
        expected: the status the run must end with.
        overrides: extra ``--set`` strings.
        inject: ``inject(loop, fault_tick)`` changes the built loop (or ``None``).
        from_start: the fault acts from the first contact on (recovery timed from there).
        spike: the measured force may exceed the limit (the fault is a false reading).
    """

    name: str
    expected: str
    overrides: tuple[str, ...] = ()
    inject: Callable[[Runner, int], None] | None = None
    from_start: bool = False
    spike: bool = False


def _spike(run: Runner, tick: int) -> None:
    def corrupt(k: int, wrench: np.ndarray) -> np.ndarray:
        if k == tick:
            # the raw reading jumps to SPIKE_FORCE pressing (-F_z), beyond the sensor's range
            # whatever it read before: a sensor that also weighs the tool (MuJoCo's reads
            # +m g = 11.8 N along z, tool down) would take 200 N added on top for a real force
            wrench[2] = -SPIKE_FORCE
        return wrench

    run.plant.sensor.corrupt = corrupt


def _dropout(run: Runner, tick: int) -> None:
    end = tick + max(1, round(DROPOUT_TIME / run.dt))

    def corrupt(k: int, wrench: np.ndarray) -> np.ndarray:
        if tick <= k < end:
            wrench[:] = np.nan
        return wrench

    run.plant.sensor.corrupt = corrupt


def _drift(run: Runner, tick: int) -> None:
    sensor = run.plant.sensor

    def corrupt(k: int, wrench: np.ndarray) -> np.ndarray:
        if k == tick:
            rate = np.zeros(6)
            rate[2] = -BIAS_DRIFT  # reads as a growing pressing force
            sensor.bias_drift_rate = rate  # from the next reading on
        return wrench

    sensor.corrupt = corrupt


class FailingBackend:
    """A QP backend that fails during a window of IK steps, else solves with the one it wraps.

    Args:
        inner: the backend wrapped.
        ik: the IK it belongs to (its ``steps`` count says which step this is).
        start: the first IK step that fails.
        ticks: how many steps fail.
    """

    def __init__(self, inner: Backend, ik: DiffIK, start: int, ticks: int) -> None:
        self.inner, self.ik, self.start, self.ticks = inner, ik, start, ticks
        self.name = inner.name

    def solve(self, *problem) -> BackendResult:
        """Fail inside the window, else delegate."""
        if self.start <= self.ik.steps < self.start + self.ticks:
            return BackendResult(None, "injected failure", 0)
        return self.inner.solve(*problem)

    def reset(self) -> None:
        """Delegate."""
        self.inner.reset()


def _solver(all_backends: bool) -> Callable[[Runner, int], None]:
    def inject(run: Runner, tick: int) -> None:
        ik = run.stack.ik
        ik.wrap_backends(
            lambda backend: FailingBackend(backend, ik, tick, SOLVER_FAILURE_TICKS),
            slice(None) if all_backends else slice(0, 1),
        )

    return inject


def _start_at_limit(offset: float) -> Callable[[Runner, int], None]:
    def inject(run: Runner, tick: int) -> None:
        stack = run.stack
        limits = stack.robot.limits
        q0 = stack.q0.copy()
        q0[LIMIT_JOINT] = limits.upper[LIMIT_JOINT] + offset
        stack.q0 = q0
        posture = stack.ik.task("posture")  # keeps the elbow near the start: aim it inside
        posture.set_target(np.clip(q0, limits.lower + NEAR_LIMIT, limits.upper - NEAR_LIMIT))

    return inject


FAULTS: tuple[Fault, ...] = (
    Fault("none", "completed"),
    Fault("surface_5mm_higher", "completed", (f"surface.offset={SURFACE_OFFSET}",), None, True),
    Fault("surface_5mm_lower", "completed", (f"surface.offset={-SURFACE_OFFSET}",), None, True),
    Fault(
        "hard_spot_10x",
        "aborted_force_limit",
        (
            f"env.hard_spot_factor={HARD_SPOT_FACTOR}",
            "env.hard_spot_s=0.02",
            "env.hard_spot_radius=0.01",
        ),
    ),
    Fault("sensor_spike_210N", "completed", (), _spike, spike=True),
    Fault("sensor_dropout_50ms", "completed", (), _dropout),
    Fault("sensor_bias_drift", "completed", (), _drift),
    # 40 ms of transport delay destabilises this lightly damped admittance (m = 5, b = 50 on
    # 6000 N/m; in the 1-D model one tick of delay already ends in a contact limit cycle):
    # the expected outcome is a safe abort with the force held near its limit
    Fault(
        "servo_delay_5_ticks",
        "aborted_force_limit",
        (f"servo.delay_ticks={SERVO_DELAY}",),
        None,
        True,
    ),
    Fault("solver_failure", "completed", (), _solver(False)),
    Fault("solver_failure_all_backends", "solver_failure", (), _solver(True)),
    Fault("start_near_joint_limit", "completed", (), _start_at_limit(-NEAR_LIMIT), True),
    Fault("start_outside_joint_limit", "completed", (), _start_at_limit(OUTSIDE_LIMIT), True),
)


@dataclass
class FaultResult:
    """The verdict of one fault run (the keys of ``faults --json``)."""

    fault: str
    controller: str
    peak_force_N: float
    force_limit_N: float
    limit_violations: int
    status: str
    expected_status: str
    recovery_time_s: float | None
    passed: bool
    spike: bool = field(default=False, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """Return the JSON row."""
        row = dict(vars(self))
        row.pop("spike")
        return row


def limit_violations(q: np.ndarray, q0: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> int:
    """Return the ticks at which a joint is further outside its limits than the tick before."""
    q_all = np.vstack((q0, q))
    excess = np.maximum(np.maximum(lower - q_all, q_all - upper), 0.0)
    worse = excess[1:] > excess[:-1] + VIOLATION_EPS
    return int(np.count_nonzero(worse.any(axis=1)))


def _recovery(loop: Runner, start: int, completed: bool) -> float | None:
    data = loop.log.view()
    pressing = np.isin(data["phase"], [int(p) for p in IN_CONTACT_PHASES])
    band = max(RECOVERY_BAND * loop.force, RECOVERY_BAND_MIN)
    bad = pressing & (np.abs(data["force_tool"] - loop.force) > band)
    bad[:start] = False
    if not completed:
        return None
    last_bad = np.flatnonzero(bad)
    if last_bad.size == 0:
        return 0.0
    k = int(last_bad[-1]) + 1
    if k >= len(bad) or not pressing[k:].any():
        return None  # never settled back while pressing
    return float((k - start) * loop.dt)


def run_fault(fault: Fault, controller: str, plant: str | None = None) -> FaultResult:
    """Build the base run with ``fault``, ``controller`` (and ``plant``), run it, judge it."""
    config = load_scenario(
        BASE_SCENARIO, controller, [*BASE_OVERRIDES, *fault.overrides], plant=plant
    )
    # the real part may be stiffer than the stability check's range: that is the fault
    loop = build(config, allow_unstable=True)
    phase = np.asarray(loop.path.phase)
    polish = int(np.flatnonzero(phase == int(Phase.POLISH))[0])
    contact = int(np.flatnonzero(phase == int(Phase.CONTACT))[0])
    fault_tick = polish + round(FAULT_DELAY / loop.dt)
    if loop.calibration is not None:
        # identify the tool on the sensor first (a plant whose reading carries the tool's
        # weight): the fault hits the polishing run, not the payload identification's poses
        loop.calibrate()
    if fault.inject is not None:
        fault.inject(loop, fault_tick)
    loop.run()
    data = loop.log.view()
    status = loop.log.meta["status"]
    raw = data["force_raw"]
    peak = float(np.max(raw[np.isfinite(raw)])) if np.isfinite(raw).any() else math.nan
    limits = loop.robot.limits
    violations = limit_violations(data["q"], loop.q0, limits.lower, limits.upper)
    force_limit = loop.supervisor.force_limit
    start = contact if fault.from_start else fault_tick
    recovery = _recovery(loop, start, status == "completed")
    within = fault.spike or peak <= (1.0 + FORCE_MARGIN) * force_limit
    passed = status == fault.expected and violations == 0 and within
    return FaultResult(
        fault.name,
        controller,
        peak,
        force_limit,
        violations,
        status,
        fault.expected,
        recovery,
        bool(passed),
        fault.spike,
    )


#: The measured force may exceed the limit by this fraction before a run fails [-].
FORCE_MARGIN = 0.1


def run_matrix(
    controllers: Sequence[str] = MATRIX_CONTROLLERS,
    faults: Sequence[Fault] = FAULTS,
    plant: str | None = None,
) -> list[FaultResult]:
    """Run every fault against every controller (on ``plant``); return the verdicts."""
    return [run_fault(fault, kind, plant) for fault in faults for kind in controllers]
