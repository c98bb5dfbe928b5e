"""The FAIRINO FR5 with its polishing tool (being written: see issue 3)."""

from __future__ import annotations

from .model import RobotModel

__all__ = ["load_fr5"]


def load_fr5(tool: bool = True) -> RobotModel:
    """Load the FR5 model (not written yet)."""
    raise NotImplementedError("load_fr5 is being written (issue 3)")
