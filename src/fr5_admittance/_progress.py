"""A dependency-free progress bar on stderr.

Redrawn in place on a terminal, printed in steps of 10 % elsewhere (CI logs), so long runs
always show that they are alive.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]

_WIDTH = 30  # characters of the bar
_LOG_STEP = 10  # percent between lines when not on a terminal


class ProgressBar:
    """Call as ``bar(done, total)``; :meth:`close` ends the line.

    Args:
        label: what is running, shown before the bar.
        stream: where to draw (stderr by default).
        enabled: ``False`` draws nothing (e.g. for ``--quiet``).
    """

    def __init__(self, label: str, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._start = time.perf_counter()
        self._last_percent = -_LOG_STEP

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        percent = int(100 * min(done, total) / total)
        elapsed = time.perf_counter() - self._start
        if self._tty:
            filled = _WIDTH * percent // 100
            bar = "#" * filled + "-" * (_WIDTH - filled)
            self.stream.write(f"\r{self.label} [{bar}] {percent:3d}% {elapsed:6.1f} s")
            self.stream.flush()
        elif percent >= self._last_percent + _LOG_STEP:
            self._last_percent = percent - percent % _LOG_STEP
            self.stream.write(f"{self.label}: {percent:3d}% ({elapsed:.1f} s)\n")
            self.stream.flush()

    def close(self, message: str = "done") -> None:
        """Finish the bar with ``message`` and the elapsed time."""
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self._start
        prefix = "\r" if self._tty else ""
        self.stream.write(f"{prefix}{self.label}: {message} in {elapsed:.1f} s" + " " * 20 + "\n")
        self.stream.flush()
