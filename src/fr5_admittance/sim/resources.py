"""What a run will cost, estimated before it starts: ticks, bytes, seconds.

A setting can ask for far more than a user means (``--set path.dwell=100000`` is a day of
simulated dwell, ``paper --set sim.duration=1e7`` a terabyte of arrays). Commands estimate the
run from its settings alone, in well under a second, and refuse one that would take longer
than :data:`MAX_RUN_SECONDS` or write more than :data:`MAX_LOG_BYTES`, naming the estimate
and the setting that caused it, unless the user passes ``--force``. What cannot fit at all
(more memory than the machine has, more bytes than the disk has free) is refused even then.

The per-tick costs are conservative figures for a 2-core machine (a polishing tick measured
50-200 us, a 1-D paper tick 2-10 us); an estimate says "about", never more.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError

__all__ = [
    "ARM_TICK_SECONDS",
    "MAX_LOG_BYTES",
    "MAX_RUN_SECONDS",
    "PAPER_TICK_SECONDS",
    "Estimate",
    "available_memory",
    "check_estimate",
    "free_disk",
    "human_bytes",
    "human_seconds",
]

#: Seconds one whole-arm tick takes, at most, on a 2-core machine.
ARM_TICK_SECONDS = 2e-4
#: Seconds one tick of the 1-D paper loop takes, at most.
PAPER_TICK_SECONDS = 1e-5
#: A run estimated longer than this is refused without ``--force`` [s].
MAX_RUN_SECONDS = 3600.0
#: A run writing more than this is refused without ``--force`` [bytes].
MAX_LOG_BYTES = 4 << 30


@dataclass(frozen=True)
class Estimate:
    """The cost of one run, before it starts.

    Attributes:
        what: the run, e.g. ``"polish fr5-experiment"``.
        ticks: control ticks to simulate.
        seconds: wall time, about [s].
        disk_bytes: bytes it writes.
        memory_bytes: bytes it holds in memory at most.
        cause: the setting that makes it this large, with its value, e.g.
            ``"path.dwell = 100000 s"``.
    """

    what: str
    ticks: int
    seconds: float
    disk_bytes: int
    memory_bytes: int
    cause: str

    def describe(self) -> str:
        """Return the estimate in words: ticks, time, bytes."""
        return (
            f"{self.ticks:.3g} ticks, about {human_seconds(self.seconds)} to run, "
            f"{human_bytes(self.disk_bytes)} written, {human_bytes(self.memory_bytes)} in memory"
        )


def human_bytes(count: float) -> str:
    """Return a byte count as e.g. ``"3.2 GB"``."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(count) < 1000.0 or unit == "PB":
            return f"{count:.3g} {unit}"
        count /= 1000.0
    return f"{count:.3g} PB"  # pragma: no cover


def human_seconds(seconds: float) -> str:
    """Return a duration as e.g. ``"2.8 h"`` or ``"40 s"``."""
    if seconds < 9.5:
        return f"{seconds:.2g} s"
    if seconds < 120.0:  # whole seconds: ".2g" writes 100 s as "1e+02 s"
        return f"{seconds:.0f} s"
    if seconds < 7200.0:
        return f"{seconds / 60.0:.3g} min"
    if seconds < 2 * 86400.0:
        return f"{seconds / 3600.0:.3g} h"
    return f"{seconds / 86400.0:.3g} days"


def available_memory() -> int:
    """Return the memory [bytes] the machine has available now (MemAvailable), or a lot."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 1 << 62


def free_disk(folder: str | Path) -> int:
    """Return the bytes free on the disk of ``folder`` (or of its nearest existing parent)."""
    path = Path(folder).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    try:
        return shutil.disk_usage(path).free
    except OSError:
        return 1 << 62


def check_estimate(estimate: Estimate, force: bool, out: str | Path | None = None) -> None:
    """Refuse a run too large to mean what the user thinks, unless ``force``.

    Raises:
        ConfigError: the run would take longer than :data:`MAX_RUN_SECONDS` or write more
            than :data:`MAX_LOG_BYTES` (without ``force``), or it cannot fit in memory or on
            the disk of ``out`` at all (even with ``force``).
    """
    head = f"{estimate.what}: {estimate.cause} makes a run of {estimate.describe()}"
    memory = available_memory()
    if estimate.memory_bytes > memory:
        raise ConfigError(
            f"{head}; that is more memory than this machine has available "
            f"({human_bytes(memory)}): refused even with --force"
        )
    if out is not None and estimate.disk_bytes > free_disk(out):
        raise ConfigError(
            f"{head}; that is more than the {human_bytes(free_disk(out))} free on the disk of "
            f"{str(out)!r}: refused even with --force"
        )
    if force:
        return
    limits = []
    if estimate.seconds > MAX_RUN_SECONDS:
        limits.append(f"longer than {human_seconds(MAX_RUN_SECONDS)}")
    if estimate.disk_bytes > MAX_LOG_BYTES:
        limits.append(f"more than {human_bytes(MAX_LOG_BYTES)} written")
    if limits:
        raise ConfigError(
            f"{head}: refused as {' and '.join(limits)}; change the setting, or pass --force "
            "to run it anyway"
        )


def ticks_of(duration: float, dt: float) -> int:
    """Return the ticks of a run of ``duration`` [s] at period ``dt`` [s] (at least 1)."""
    return max(1, int(math.ceil(duration / dt - 1e-9)) + 1)
