"""The settings of ``fr5-admittance paper`` (defaults: the shipped ``scenarios/paper.toml``).

The controller, TD, set force, contact, surface motion, sensor and servo settings are the
same keys, with the same meaning, as a whole-arm scenario's (:mod:`fr5_admittance.settings`
and the controller registry); the reproduction adds its run length, the tool's start gap,
and the control period of the rate-invariance runs.
"""

from __future__ import annotations

from pathlib import Path

from .._checks import in_range
from ..config import Config, Schema, scenario_path, setting
from ..control.registry import controller_settings
from ..settings import (
    CONTACT,
    MOTION,
    SENSOR,
    SERVO,
    SETPOINT,
    SIM,
    positive_check,
)

__all__ = ["PAPER_SCHEMA", "SCENARIO", "load_settings"]

#: The shipped settings read unless ``--config`` is given.
SCENARIO = "paper"


def _gap(key, value, unit):
    return in_range(key, value, 0.0, 1.0, unit)


#: The reproduction's schema.
PAPER_SCHEMA = Schema(
    [
        *SIM,
        setting("sim.duration", 20.0, "s", "length of each run", positive_check),
        setting("sim.initial_gap", 0.0, "m", "tool-surface gap at t = 0, in [0, 1]", _gap),
        *SETPOINT,
        *CONTACT,
        *MOTION,
        *SENSOR,
        *SERVO,
        setting("variants.dt", 1e-3, "s", "period of the rate-invariance runs", positive_check),
    ],
    providers=(controller_settings,),
    other=lambda: (_polish_schema(), "a whole-arm setting: fr5-admittance polish takes it"),
)


def _polish_schema() -> Schema:
    from ..sim.arm_settings import POLISH_SCHEMA

    return POLISH_SCHEMA


def load_settings(config: str | Path | None = None, overrides: tuple[str, ...] = ()) -> Config:
    """Return the settings from ``config`` (the shipped ``paper.toml`` if None) and overrides."""
    path = scenario_path(SCENARIO) if config is None else Path(config)
    return PAPER_SCHEMA.load(path, overrides)
