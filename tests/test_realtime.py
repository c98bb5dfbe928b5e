"""Wall-clock pacing: absolute deadlines, per-tick timing, the watchdog's safe stop.

The deadline arithmetic is checked on a clock the test advances (exact numbers); the rest
runs against the real clock on the kinematic plant, with plants that stall or fail on
purpose.
"""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from fr5_admittance.planning import Phase
from fr5_admittance.plants.plant import NO_TRUTH, Observation, PlantFault
from fr5_admittance.realtime import MISS_TOLERANCE, PacedPlant, TickTiming
from fr5_admittance.runs import SUMMARY_KEYS, load_scenario, run_scenario, summary_of
from fr5_admittance.sim.scenario import build

SHORT = ['path.kind="line"', "path.length=0.04", "path.dwell=0.5", "sim.steady_window=0.3"]
DT = 0.008


class VirtualTime:
    """A clock the test moves: sleeping advances it, work is added by hand."""

    def __init__(self) -> None:
        self.now = 100.0

    def clock(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds


class StillPlant:
    """A plant that answers at once with a fixed reading (the pacing is what is tested)."""

    dt, truth = DT, NO_TRUTH

    def __init__(self, io: float = 0.0, clock=None) -> None:
        self.io, self.clock, self.steps, self.closed = io, clock, 0, 0

    def reset(self, q0):
        return Observation(0.0, np.zeros(6), np.zeros(6))

    def step(self, q_cmd):
        self.steps += 1
        if self.io:
            if self.clock is not None:
                self.clock.now += self.io
            else:
                time.sleep(self.io)
        return Observation(self.steps * DT, np.zeros(6), np.zeros(6))

    def close(self):
        self.closed += 1


def test_commands_go_out_at_their_deadlines_and_late_ones_at_once():
    t = VirtualTime()
    late_calls = []
    paced = PacedPlant(StillPlant(io=0.002, clock=t), DT, DT, late_calls.append, t.clock, t.sleep)
    paced.reset(np.zeros(6))
    start = t.now
    # tick 0: 1 ms of compute, then held until its deadline start + dt
    t.now += 0.001
    paced.step(np.zeros(6))
    assert paced.timing.late[0] == pytest.approx(0.0)
    assert t.now == pytest.approx(start + DT + 0.002)  # sent at the deadline, 2 ms of I/O
    # tick 1: ready 3 ms after its deadline start + 2 dt: sent at once, 3 ms late
    t.now = start + 2 * DT + 0.003
    paced.step(np.zeros(6))
    assert paced.timing.late[1] == pytest.approx(0.003)
    assert paced.timing.overruns == 1 and not late_calls
    # the next deadline stays on the grid (start + 3 dt is more than dt/2 after the send)
    assert paced._deadline == pytest.approx(start + 3 * DT)
    # tick 2: ready 7 ms late, beyond the grid point's half-period gap: one point skipped
    t.now = start + 3 * DT + 0.007
    paced.step(np.zeros(6))
    assert paced.timing.skipped == 1
    assert paced._deadline == pytest.approx(start + 5 * DT)
    # tick 3: 9 ms late, more than the watchdog's one period: it is called with the lateness
    t.now = start + 5 * DT + 0.009
    paced.step(np.zeros(6))
    assert late_calls == [pytest.approx(0.009)]
    summary = paced.timing.summary()
    assert summary["ticks"] == 4 and summary["missed"] == 3 and summary["over_one_period"] == 1
    assert summary["late_max_ms"] == pytest.approx(9.0)
    assert summary["met_fraction"] == pytest.approx(0.25)


class InterruptedPlant(StillPlant):
    """A plant whose user presses Ctrl-C while its ``n``-th command is on its way."""

    def __init__(self, n: int) -> None:
        super().__init__()
        self.n = n

    def step(self, q_cmd):
        if self.steps + 1 == self.n:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # the signal arrives while the command is out
        return super().step(q_cmd)


def test_a_ctrl_c_during_a_command_waits_for_its_answer_so_every_timed_tick_was_sent():
    plant = InterruptedPlant(3)
    paced = PacedPlant(plant, 0.001, 1.0, lambda late: None)
    paced.reset(np.zeros(6))
    with pytest.raises(KeyboardInterrupt):
        for _ in range(5):
            paced.step(np.zeros(6))
    # the third command was answered before the interrupt was raised, and counted
    assert plant.steps == 3 and paced.timing.summary()["ticks"] == 3
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_wake_up_jitter_below_the_tolerance_is_not_a_miss():
    timing = TickTiming(DT, DT)
    for late in (0.0, 0.0001, MISS_TOLERANCE * DT * 0.99, MISS_TOLERANCE * DT * 1.01):
        timing.late.append(late)
    summary = timing.summary()
    assert summary["missed"] == 1 and summary["met_fraction"] == 0.75


def test_the_grid_is_absolute_no_drift_with_io_and_compute():
    plant = StillPlant(io=0.003)
    paced = PacedPlant(plant, DT, 1.0, lambda late: None)
    paced.reset(np.zeros(6))
    start = time.perf_counter()
    ticks = 100
    for _ in range(ticks):
        time.sleep(0.001)  # compute
        paced.step(np.zeros(6))
    elapsed = time.perf_counter() - start
    # a sleep(dt) per tick would take ticks * (dt + 4 ms) = 1.2 s; deadlines take ticks * dt
    # plus whatever the system skipped (counted), to within the last tick's I/O
    expected = (ticks + paced.timing.skipped) * DT
    assert expected - DT < elapsed < expected + DT, (elapsed, paced.timing.summary())
    assert elapsed < ticks * (DT + 0.004) - 5 * DT


class StallingPlant:
    """Wraps a plant; one step stalls (a controller that answers late), or raises."""

    def __init__(self, plant, at: int, stall: float = 0.0, error: BaseException | None = None):
        self.plant, self.at, self.stall, self.error = plant, at, stall, error
        self.dt, self.steps, self.closed = plant.dt, 0, 0

    @property
    def truth(self):
        return self.plant.truth

    def reset(self, q0):
        return self.plant.reset(q0)

    def step(self, q_cmd):
        self.steps += 1
        if self.steps == self.at:
            if self.error is not None:
                raise self.error
            time.sleep(self.stall)
        return self.plant.step(q_cmd)

    def close(self):
        self.closed += 1


#: The watchdog of the runs that do not test it: at 1 s, a busy machine's late wake-ups
#: (past 0.5 s seen at a load of 15 on 2 shared cores) do not end them.
PATIENT = "realtime.max_lateness=1.0"
#: The watchdog of the stall tests, and the stall that trips it [s]: far beyond a busy
#: machine's late wake-ups, so that only the stall trips it.
WATCHDOG, STALL = "realtime.max_lateness=0.4", 0.6


def _paced_run(*sets: str):
    overrides = [*SHORT, "realtime.enabled=true", PATIENT, *sets]
    config = load_scenario("fr5-experiment", overrides=overrides)
    loop = build(config)
    assert type(loop).__name__ == "RealtimeRunner"
    return config, loop


def test_a_late_tick_in_contact_is_a_safe_stop_that_retracts():
    # the watchdog at 0.4 s here (not the default one period) so that only the stall trips
    # it, not a busy machine's late wake-up (20 ms was passed once by one, before the stall)
    config, loop = _paced_run(WATCHDOG)
    loop.plant = StallingPlant(loop.plant, at=110, stall=STALL)  # 0.88 s: pressing at 10 N
    loop.run()
    meta, log = loop.log.meta, loop.log.view()
    assert meta["status"] == "deadline_missed" and "ms late" in meta["reason"]
    k = meta["status_tick"]
    # the stall is tick 110's I/O: its command is late, sent at tick 111, where it stops
    assert k == 111
    assert log["force_measured"][k - 1] > 5.0
    retract = np.flatnonzero(log["phase"] == int(Phase.RETRACT))
    assert retract.size and retract[0] == k
    # it lifts by the retract distance along the outward normal (+z here), off the part
    lift = log["p_tip"][-1, 2] - log["p_tip"][k, 2]
    assert lift == pytest.approx(config["safety.retract_distance"], abs=2e-3)
    assert log["force_measured"][-1] < config["safety.contact_force"]
    assert loop.plant.closed == 1 and loop.timing.summary()["over_one_period"] >= 1


def test_a_late_tick_out_of_contact_holds_and_stops():
    _, loop = _paced_run(WATCHDOG)
    loop.plant = StallingPlant(loop.plant, at=3, stall=STALL)  # resting on the part at 0 N
    loop.run()
    meta, log = loop.log.meta, loop.log.view()
    assert meta["status"] == "deadline_missed"
    assert log["force_measured"][meta["status_tick"] - 1] < 0.5
    assert not np.any(log["phase"] == int(Phase.RETRACT))
    # the tick after the trip is the last: its command is never sent
    assert loop.log.ticks == meta["status_tick"] + 1
    assert loop.plant.steps == meta["status_tick"]


def test_a_plant_fault_ends_the_run_with_its_status_and_closes_the_plant():
    _, loop = _paced_run()
    fault = PlantFault("connection_lost", "no answer to ServoJ within 50 ms")
    loop.plant = StallingPlant(loop.plant, at=40, error=fault)
    loop.run()
    meta = loop.log.meta
    assert (meta["status"], meta["reason"]) == ("connection_lost", fault.reason)
    assert meta["status_tick"] == 40 and loop.log.ticks == 40
    assert loop.plant.closed == 1 and meta["realtime"]["ticks"] == 40


@pytest.mark.parametrize("error", [KeyboardInterrupt(), RuntimeError("a bug")])
def test_every_other_way_out_closes_the_plant_too(error):
    _, loop = _paced_run()
    loop.plant = StallingPlant(loop.plant, at=20, error=error)
    with pytest.raises(type(error)):
        loop.run()
    assert loop.plant.closed == 1
    assert loop.log.meta["realtime"]["ticks"] == 20


def test_the_summary_reports_deadlines_only_for_paced_runs():
    short = {"path.kind": "line", "path.length": 0.04, "path.dwell": 0.5}
    offline = run_scenario("fr5-experiment", overrides={**short, "sim.steady_window": 0.3})
    assert offline["realtime"] is None
    # a sensor that reads the tool's weight: the payload is identified first, unpaced
    config, loop = _paced_run("sensor.tool_weight=true")
    assert loop.calibration is not None
    loop.run()
    summary = summary_of(loop, "fr5-experiment", config, 1.0)
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary["payload"]["source"] == "identified"
    assert summary["payload"]["mass_kg"] == pytest.approx(config["robot.tool_mass"], rel=0.02)
    timing = summary["realtime"]
    assert {"period_s", "ticks", "missed", "late_p99_ms", "compute_p99_ms"} <= set(timing)
    # the paced ticks are the run's own, not the identification's
    assert timing["period_s"] == DT and timing["ticks"] == loop.log.ticks - 1
    assert summary["status"] == "completed"
    assert 0.0 < timing["compute_p50_ms"] <= timing["compute_p99_ms"] <= timing["compute_max_ms"]
