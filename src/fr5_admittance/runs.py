"""One whole-arm run as a function: settings in, the ``polish --json`` summary out.

:func:`run_scenario` is what ``fr5-admittance polish`` does without writing files: it loads
a shipped scenario (or a TOML file), applies overrides, checks and builds the run, runs it
and returns the summary with every key of :data:`SUMMARY_KEYS` (``None`` where the run did
not get to a metric). Tables, sweeps and tests call it; ``polish`` adds the files.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .config import Config, scenario_path
from .sim.arm_settings import POLISH_SCHEMA
from .status import describe

__all__ = ["SUMMARY_KEYS", "load_scenario", "run_scenario", "summary_of"]
#: Every key of a run's summary (``polish --json``), in order; a key a run did not get to is
#: null. ``*_true_*``: the force metrics of the plant's true contact force along the tool
#: (null for a plant without truth, such as the real arm; the others are of the force the
#: controller was given); ``payload``: the tool on the sensor the stack took off the readings
#: (null if none); ``plant_info``: what the plant says of itself; ``realtime``: the deadline
#: statistics of a run paced in wall-clock time
#: (:meth:`~fr5_admittance.realtime.TickTiming.summary`, with ``stops``: a robot's answers to
#: the stop commands that ended its run), null for a simulated run.
SUMMARY_KEYS = (
    "scenario",
    "robot",
    "plant",
    "controller",
    "status",
    "status_message",
    "reason",
    "status_tick",
    "status_time_s",
    "ticks",
    "ticks_planned",
    "force_N",
    "force_limit_N",
    "steady_window_s",
    "peak_N",
    "overshoot_N",
    "steady_state_band_N",
    "rms_N",
    "settling_time_s",
    "rise_time_s",
    "peak_true_N",
    "overshoot_true_N",
    "steady_state_band_true_N",
    "rms_true_N",
    "rise_time_true_s",
    "path_error_rms_mm",
    "path_error_max_mm",
    "min_joint_margin_rad",
    "max_joint_speed_ratio",
    "ik_median_us",
    "ik_p99_us",
    "ticks_per_s",
    "payload",
    "plant_info",
    "realtime",
)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def load_scenario(
    scenario: str,
    controller: str | None = None,
    overrides: Mapping[str, Any] | tuple[str, ...] | list[str] | None = None,
    plant: str | None = None,
) -> Config:
    """Return the checked settings of a whole-arm scenario with its overrides.

    Args:
        scenario: a shipped arm scenario's name or a TOML file.
        controller: ``controller.kind`` to use.
        overrides: ``{key: value}`` or ``["key=value", ...]`` settings, as ``--set`` takes.
        plant: ``plant.kind`` to use.
    """
    if isinstance(overrides, Mapping):
        sets = [f"{key}={_toml_value(value)}" for key, value in overrides.items()]
    else:
        sets = list(overrides or ())
    options = {}
    if controller is not None:
        options["controller.kind"] = ("--controller", controller)
    if plant is not None:
        options["plant.kind"] = ("--plant", plant)
    return POLISH_SCHEMA.load(scenario_path(scenario, arm=True), sets, options=options)


def summary_of(loop: Any, name: str, config: Config, elapsed: float) -> dict[str, Any]:
    """Return the summary of a loop that has run (see :data:`SUMMARY_KEYS`)."""
    from .sim.scenario import summarise

    meta = loop.log.meta
    status = meta.get("status", "completed")
    supervisor = loop.supervisor
    summary: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
    summary.update(
        scenario=name,
        robot=config["robot.name"],
        plant=config["plant.kind"],
        controller=config["controller.kind"],
        status=status,
        status_message=describe(status),
        reason=meta.get("reason"),
        status_tick=meta.get("status_tick"),
        status_time_s=meta.get("status_time_s"),
        ticks=loop.log.ticks,
        ticks_planned=loop.ticks,
        force_N=loop.force,
        force_limit_N=None if supervisor is None else supervisor.force_limit,
        steady_window_s=loop.steady_window,
    )
    summary.update(summarise(loop))
    summary["ticks_per_s"] = loop.log.ticks / elapsed if elapsed > 0 else None
    payload = loop.stack.payload
    if payload is not None:
        source = "identified" if loop.calibration is not None else "stored"
        summary["payload"] = {"source": source, **payload.as_dict()}
    summary["plant_info"] = dict(getattr(loop.plant, "metadata", None) or {})
    timing = getattr(loop, "timing", None)  # a run paced in wall-clock time
    if timing is not None:
        summary["realtime"] = timing.summary()
        summary["realtime"]["stops"] = meta.get("robot_stop")
    return summary


def run_scenario(
    scenario: str,
    controller: str | None = None,
    plant: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    allow_unstable: bool = False,
) -> dict[str, Any]:
    """Run one whole-arm scenario in memory; return its summary (the keys of ``polish --json``).

    Args:
        scenario: a shipped arm scenario's name or a TOML file.
        controller: ``controller.kind`` to use (the scenario's by default).
        plant: ``plant.kind``, the plant to drive (the scenario's, ``"kinematic"``, by
            default).
        overrides: ``{key: value}`` settings, as ``--set key=value`` takes them.
        allow_unstable: run settings the stability check rejects.

    Raises:
        Fr5AdmittanceError: bad input, found before the run (one clear message).
    """
    config = load_scenario(scenario, controller, overrides, plant)
    from .sim.scenario import build

    loop = build(config, allow_unstable)
    start = time.perf_counter()
    loop.run()
    return summary_of(loop, Path(scenario).stem, config, time.perf_counter() - start)
