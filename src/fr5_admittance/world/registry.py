"""The nominal surfaces by name: ``surface.kind`` picks one here.

Each surface registers a name, a builder ``builder(settings, T_world_part) -> Surface`` (the
surface in the part frame ``T_world_part``, a 4x4 transform), the settings it reads, and
whether the paper's deviations (``surface.deviation``: the real part rising or wavy under a
planned flat one) apply to it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Setting
from ..registry import Registry
from .surface import Surface

__all__ = ["SURFACES", "SurfaceEntry", "register_surface", "surface_settings"]


@dataclass(frozen=True)
class SurfaceEntry:
    """One registered surface.

    Attributes:
        name: its ``surface.kind``.
        builder: ``builder(settings, T_world_part) -> Surface``.
        settings: the settings it reads.
        deviates: the paper's slope and sine deviations apply (a flat nominal surface).
        doc: one line saying what it is.
    """

    name: str
    builder: Callable[[Mapping[str, Any], np.ndarray], Surface]
    settings: tuple[Setting, ...] = ()
    deviates: bool = False
    doc: str = ""


SURFACES: Registry[SurfaceEntry] = Registry("surface", "surface.kind", "fr5_admittance.world")


def register_surface(
    name: str,
    builder: Callable[[Mapping[str, Any], np.ndarray], Surface],
    settings: Iterable[Setting] = (),
    deviates: bool = False,
    doc: str = "",
    replace: bool = False,
) -> SurfaceEntry:
    """Register a nominal surface under ``name`` (see the module doc); return its entry."""
    entry = SurfaceEntry(name, builder, tuple(settings), deviates, doc)
    return SURFACES.register(name, entry, replace)


def surface_settings() -> list[Setting]:
    """Return the settings of every registered surface (no repeats)."""
    return SURFACES.settings()
