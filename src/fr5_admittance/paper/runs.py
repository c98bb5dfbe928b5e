"""The paper's reproduction, run: Fig. 5's TD curves and the 3 x 3 force-tracking runs.

:func:`reproduce` runs AC, AAC and TD+AAC on the plane, slope and sine surfaces with the
1-D loop (:mod:`.loop`) at ``sim.dt``, and the same nine runs at ``variants.dt`` with the same
integral gain K_I = sigma/dt and with the same sigma, to show what the paper's unstated
control period changes. Every controller is built and checked for stability first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.metrics import ForceMetrics, StepMetrics, force_metrics, step_metrics
from ..config import Config
from ..control import TrackingDifferentiator
from ..control.registry import build_controller, check_controller
from ..errors import InvalidParameter, UnstableSettings
from ..sim.resources import PAPER_TICK_SECONDS, Estimate
from ..sim.sensor import ForceTorqueSensor
from ..sim.servo import JointServo
from ..world import PaperStiffness
from .loop import CONTROLLERS, SURFACES, Paper1DResult, paper_surface, simulate

__all__ = [
    "FIG5_DURATION",
    "FIG5_H",
    "FIG5_R0",
    "FIG5_STEP",
    "Reproduction",
    "RunSummary",
    "TDRun",
    "check_sampling",
    "check_settings",
    "estimate_run",
    "paper_sensor",
    "reproduce",
    "td_curves",
]

#: Fig. 5 of the paper (Section III): TD step of 10 N with h = 0.01 s and three speed factors.
FIG5_STEP = 10.0  # [N]
FIG5_H = 0.01  # [s]
FIG5_R0 = (10.0, 100.0, 1000.0)  # [N/s^2]
#: Long enough for the slowest Fig. 5 curve (2*sqrt(10/10) = 2 s) to settle visibly [s].
FIG5_DURATION = 3.0


@dataclass(frozen=True)
class TDRun:
    """One Fig. 5 curve.

    Attributes:
        r0: TD speed factor [N/s^2].
        t: times [s].
        value: TD output v1 [N].
        metrics: reach time and overshoot.
        expected_reach_time: minimum-time estimate ``2*sqrt(step/r0)`` [s].
    """

    r0: float
    t: np.ndarray
    value: np.ndarray
    metrics: StepMetrics
    expected_reach_time: float


@dataclass(frozen=True)
class RunSummary:
    """One force-tracking run and its metrics.

    Attributes:
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        controller: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``.
        dt: control period [s].
        sigma: adaptation rate per tick [-].
        variant: label of the run set (``"reference"``, ``"same K_I"``, ``"same sigma"``).
        result: the time histories.
        metrics: force metrics, None if the run diverged.
    """

    surface: str
    controller: str
    dt: float
    sigma: float
    variant: str
    result: Paper1DResult
    metrics: ForceMetrics | None


@dataclass(frozen=True)
class Reproduction:
    """Everything one ``paper`` run computes.

    Attributes:
        settings: the settings used.
        td: the Fig. 5 curves.
        runs: the nine reference runs (surfaces x controllers).
        variants: the same nine runs at ``variants.dt``, same K_I then same sigma.
    """

    settings: Config
    td: list[TDRun]
    runs: list[RunSummary]
    variants: list[RunSummary]

    def run(self, surface: str, controller: str, variant: str = "reference") -> RunSummary:
        """Return the run of one surface, controller and variant."""
        pool = self.runs if variant == "reference" else self.variants
        for item in pool:
            if (item.surface, item.controller, item.variant) == (surface, controller, variant):
                return item
        raise KeyError((surface, controller, variant))


def td_curves() -> list[TDRun]:
    """Run the TD of Fig. 5 (a 10 N step from rest at h = 0.01 s)."""
    ticks = int(round(FIG5_DURATION / FIG5_H))
    t = np.arange(ticks + 1) * FIG5_H
    curves = []
    for r0 in FIG5_R0:
        td = TrackingDifferentiator(r0, FIG5_H)
        # the first sample is the TD's initial state, then one value per tick
        value = np.array([td.value] + [td.step(FIG5_STEP) for _ in range(ticks)])
        curves.append(
            TDRun(
                r0=r0,
                t=t,
                value=value,
                metrics=step_metrics(t, value, FIG5_STEP),
                expected_reach_time=2.0 * math.sqrt(FIG5_STEP / r0),
            )
        )
    return curves


def paper_sensor(s: Mapping[str, Any], dt: float) -> ForceTorqueSensor | None:
    """Return the sensor model of the settings at period ``dt``, or ``None`` for exact readings.

    Exact readings (the paper's) unless ``sensor.noise_std``, ``sensor.bias``,
    ``sensor.delay_ticks`` or ``sensor.cutoff_hz`` is set; the noise is seeded by ``sim.seed``.
    """
    if not (s["sensor.noise_std"] or s["sensor.bias"] or s["sensor.delay_ticks"]):
        if not s["sensor.cutoff_hz"]:
            return None
    bias = np.zeros(6)
    bias[2] = -s["sensor.bias"]  # a positive bias reads as extra pressing force (-F_z)
    return ForceTorqueSensor(
        dt,
        noise_std_force=s["sensor.noise_std"],
        bias=bias,
        delay_ticks=s["sensor.delay_ticks"],
        cutoff_hz=s["sensor.cutoff_hz"] or None,
        seed=s["sim.seed"],
    )


def check_settings(s: Mapping[str, Any]) -> None:
    """Refuse settings of a 1-D run that contradict each other.

    Raises:
        InvalidParameter: a steady window longer than the run, a stiffness variation as
            large as its mean, a lag servo without a time constant, or a servo or sensor
            delay as long as the run (each names its setting).
    """
    duration, window = s["sim.duration"], s["sim.steady_window"]
    if window > duration:
        raise InvalidParameter("sim.steady_window", window, f"<= sim.duration = {duration:g} [s]")
    if s["env.stiffness_amplitude"] >= s["env.stiffness"]:
        raise InvalidParameter(
            "env.stiffness_amplitude",
            s["env.stiffness_amplitude"],
            f"< env.stiffness = {s['env.stiffness']:g} [N/m] (the spring must stay a spring)",
        )
    if s["servo.kind"] == "lag" and s["servo.tau"] <= 0.0:
        raise InvalidParameter("servo.tau", s["servo.tau"], "> 0 [s] for a lag servo")
    for key in ("servo.delay_ticks", "sensor.delay_ticks"):
        if s[key] * s["sim.dt"] >= duration:
            raise InvalidParameter(
                key, s[key], f"fewer ticks than the run (sim.duration = {duration:g} s)"
            )


def check_sampling(
    s: Mapping[str, Any], periods: tuple[str, ...] = ("sim.dt", "variants.dt")
) -> None:
    """Refuse a sine surface the control periods (the settings ``periods``) cannot sample.

    Raises:
        InvalidParameter: ``surface.sine_period`` shorter than two ticks of a period.
    """
    for key in periods:
        if 2.0 * s[key] > s["surface.sine_period"]:
            raise InvalidParameter(
                "surface.sine_period",
                s["surface.sine_period"],
                f">= 2 {key} = {2.0 * s[key]:g} [s] (a sine must span two ticks to be seen)",
            )


def reproduce(
    settings: Config,
    *,
    allow_unstable: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Run the whole reproduction: Fig. 5 and the 3 x 3 runs, plus the two rate variants.

    Every controller is built and its loop checked for stability before anything runs.

    Args:
        settings: checked settings (see :data:`~.settings.PAPER_SCHEMA`).
        allow_unstable: run unstable settings anyway (to show the divergence).
        progress: called with one line per finished run (e.g. to print on stderr).

    Returns:
        The curves, runs and metrics.

    Raises:
        InvalidParameter: inconsistent settings (e.g. a window longer than the run).
        UnstableSettings: an unstable loop, unless ``allow_unstable``.
    """
    say = progress or (lambda line: None)
    s = settings
    check_settings(s)
    dt, duration, window = s["sim.dt"], s["sim.duration"], s["sim.steady_window"]
    stiffness = PaperStiffness(
        s["env.stiffness"], s["env.stiffness_amplitude"], s["env.stiffness_period"]
    )
    surfaces = {
        kind: paper_surface(
            kind, s["surface.slope_rate"], s["surface.sine_amplitude"], s["surface.sine_period"]
        )
        for kind in SURFACES
    }
    sigma = s["controller.ki"] * dt if s["controller.ki"] else s["controller.sigma"]
    rate_sets = [
        ("reference", dt, sigma),
        # same integral gain K_I = sigma/dt at the slower rate
        ("same K_I", s["variants.dt"], sigma * s["variants.dt"] / dt),
        # the paper's sigma read literally at the slower rate
        ("same sigma", s["variants.dt"], sigma),
    ]
    changed = [k for k, source in s.sources.items() if source == "--set"]
    jobs = []
    for variant, period, gain in rate_sets:
        dt_key = "sim.dt" if variant == "reference" else "variants.dt"
        values = {**s, "controller.sigma": gain, "controller.ki": 0.0}
        for kind in CONTROLLERS:
            # checked for stability and built here, before any run starts
            if not allow_unstable:
                try:
                    check_controller(kind, values, period, stiffness.bounds, changed, dt_key)
                except UnstableSettings as error:
                    raise UnstableSettings(
                        f"{kind}: {error} (pass --allow-unstable to run it anyway)"
                    ) from None
            jobs.append((variant, period, gain, kind, build_controller(kind, values, period)))
    check_sampling(s)

    started = time.perf_counter()
    td = td_curves()
    say(f"paper: Fig. 5 TD ({len(td)} curves) in {time.perf_counter() - started:.2f} s")
    runs: list[RunSummary] = []
    variants: list[RunSummary] = []
    for variant, period, gain, kind, controller in jobs:
        for surface in SURFACES:
            started = time.perf_counter()
            result = simulate(
                controller,
                f_desired=s["setpoint.force"],
                duration=duration,
                surface=surfaces[surface],
                stiffness=stiffness,
                initial_gap=s["sim.initial_gap"],
                servo=JointServo(
                    period,
                    s["sim.initial_gap"],
                    s["servo.kind"],
                    s["servo.tau"] or None,
                    s["servo.delay_ticks"],
                ),
                sensor=paper_sensor(s, period),
                damping=s["env.damping"],
            )
            metrics = None
            if result.diverged_at is None:
                metrics = force_metrics(result.t, result.force, s["setpoint.force"], window)
            summary = RunSummary(surface, kind, period, gain, variant, result, metrics)
            (runs if variant == "reference" else variants).append(summary)
            state = "" if metrics else f", DIVERGED at t = {result.diverged_at:.4g} s"
            say(
                f"paper: {surface:5s} {kind:6s} dt = {period:g} s sigma = {gain:g}"
                f"{state} in {time.perf_counter() - started:.2f} s"
            )
    order = {name: i for i, name in enumerate(SURFACES)}
    runs.sort(key=lambda r: order[r.surface])
    variants.sort(key=lambda r: (r.variant != "same K_I", order[r.surface]))
    return Reproduction(settings=settings, td=td, runs=runs, variants=variants)


#: Bytes a 1-D run holds per tick: its result's eight arrays, kept for the figures.
RESULT_BYTES_PER_TICK = 8 * 8
#: Bytes the per-tick lists of the run in progress take per tick (four lists of floats).
LOOP_BYTES_PER_TICK = 4 * 32


def estimate_run(settings: Config) -> Estimate:
    """Return what a reproduction will cost: every run's ticks, time and memory."""
    duration = settings["sim.duration"]
    ticks = [round(duration / settings["sim.dt"])] * len(CONTROLLERS) * len(SURFACES)
    ticks += [round(duration / settings["variants.dt"])] * 2 * len(CONTROLLERS) * len(SURFACES)
    total = sum(ticks)
    memory = total * RESULT_BYTES_PER_TICK + max(ticks) * LOOP_BYTES_PER_TICK
    fine = min(settings["sim.dt"], settings["variants.dt"])
    cause = (
        f"sim.duration = {duration:g} s"
        if duration / fine > 1e6 and fine >= 1e-5
        else f"sim.duration = {duration:g} s at sim.dt = {settings['sim.dt']:g} s"
    )
    return Estimate("paper", total, total * PAPER_TICK_SECONDS, 0, memory, cause)
