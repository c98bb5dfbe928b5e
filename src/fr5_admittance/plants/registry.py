"""The plants by name: ``plant.kind`` (and ``--plant``) picks one here.

Each plant registers a name, a builder ``builder(settings, robot, workpiece) -> Plant`` (the
run's settings, the arm's kinematic model, the nominal and actual part), the settings it
reads and, if it needs one, a check of the settings together (run before anything is built).
Adding a plant is one new module in this package.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..config import Setting
from ..registry import Registry
from .plant import Plant

__all__ = ["PLANTS", "PlantEntry", "plant_settings", "register_plant"]


@dataclass(frozen=True)
class PlantEntry:
    """One registered plant.

    Attributes:
        name: its ``plant.kind``.
        builder: ``builder(settings, robot, workpiece) -> Plant``.
        settings: the settings it reads (beyond the shared contact, sensor and servo ones).
        doc: one line saying what it is.
        check: ``check(settings) -> warnings``, raising ``InvalidParameter`` for settings the
            plant cannot run with (``None``: no check).
        reads_tool_weight: whether its F/T reading includes the tool's weight, as a real
            sensor's does (then ``payload.compensation = "auto"`` identifies the tool), or a
            function of the settings that says so.
        identifies_payload: whether the stack may identify the tool on its sensor by moving
            it through static poses before a run (``payload.compensation = "identify"``);
            False for a real arm, whose tool's payload is stored instead.
        tick_seconds: what one control tick of it costs on top of the stack's tick, at most
            [s] (a physics engine's steps), or a function of the settings that says so; run
            estimates add it.
    """

    name: str
    builder: Callable[[Mapping[str, Any], Any, Any], Plant]
    settings: tuple[Setting, ...] = ()
    doc: str = ""
    check: Callable[[Mapping[str, Any]], list[str]] | None = None
    reads_tool_weight: bool | Callable[[Mapping[str, Any]], bool] = True
    identifies_payload: bool = True
    tick_seconds: float | Callable[[Mapping[str, Any]], float] = 0.0

    def extra_tick_seconds(self, settings: Mapping[str, Any]) -> float:
        """Seconds one control tick of this plant adds to the stack's tick under ``settings``."""
        cost = self.tick_seconds
        return float(cost(settings) if callable(cost) else cost)

    def weighs_tool(self, settings: Mapping[str, Any]) -> bool:
        """Whether this plant's reading includes the tool's weight under ``settings``."""
        weighs = self.reads_tool_weight
        return bool(weighs(settings) if callable(weighs) else weighs)


PLANTS: Registry[PlantEntry] = Registry("plant", "plant.kind", "fr5_admittance.plants")


def register_plant(
    name: str,
    builder: Callable[[Mapping[str, Any], Any, Any], Plant],
    settings: Iterable[Setting] = (),
    doc: str = "",
    replace: bool = False,
    check: Callable[[Mapping[str, Any]], list[str]] | None = None,
    reads_tool_weight: bool | Callable[[Mapping[str, Any]], bool] = True,
    identifies_payload: bool = True,
    tick_seconds: float | Callable[[Mapping[str, Any]], float] = 0.0,
) -> PlantEntry:
    """Register a plant under ``name`` (see the module doc); return its entry."""
    entry = PlantEntry(
        name,
        builder,
        tuple(settings),
        doc,
        check,
        reads_tool_weight,
        identifies_payload,
        tick_seconds,
    )
    return PLANTS.register(name, entry, replace)


def plant_settings() -> list[Setting]:
    """Return the settings of every registered plant (no repeats)."""
    return PLANTS.settings()
