"""Named phases of a polishing path, as integer codes stored per tick."""

from __future__ import annotations

from enum import IntEnum

__all__ = ["IN_CONTACT_PHASES", "Phase"]


class Phase(IntEnum):
    """What the path is doing at a tick.

    APPROACH: moving down along the surface normal to the first point, out of contact.
    CONTACT: holding still at the first point while the force builds (the dwell).
    LEAD_IN: accelerating along the first pass, before the patch.
    POLISH: on a pass over the patch (the part that counts for coverage and force metrics).
    STEPOVER: moving across to the next pass on the surface; in contact and force-controlled,
        but not counted as polishing (it runs along the pass ends, outside the pass lines).
    LEAD_OUT: decelerating past the patch after the last pass.
    RETRACT: moving up along the normal, away from the surface.
    """

    APPROACH = 0
    CONTACT = 1
    LEAD_IN = 2
    POLISH = 3
    STEPOVER = 4
    LEAD_OUT = 5
    RETRACT = 6


# Phases in which the tool is meant to touch the surface (the force loop is active).
IN_CONTACT_PHASES = frozenset(
    (Phase.CONTACT, Phase.LEAD_IN, Phase.POLISH, Phase.STEPOVER, Phase.LEAD_OUT)
)
