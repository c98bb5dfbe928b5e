"""Shared bits of the examples: smoke mode and the output folder (not an example itself)."""

from __future__ import annotations

import os
from pathlib import Path

#: ``FR5_EXAMPLES_SMOKE=1``: shorter runs, no server left waiting (the tests use it).
SMOKE = os.environ.get("FR5_EXAMPLES_SMOKE", "") not in ("", "0")


def out_dir() -> Path:
    """Return the output folder: ``$FR5_EXAMPLES_OUT`` or ``results/examples``, created."""
    folder = Path(os.environ.get("FR5_EXAMPLES_OUT", "results/examples"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder
