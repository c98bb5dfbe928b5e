"""The ``fr5-admittance`` console script: the command line, Ctrl-C-safe from the first line.

The command line imports a lot before it can run; a Ctrl-C during those imports ends with
one line and exit code 130 here, instead of a traceback.
"""

from __future__ import annotations

import sys

__all__ = ["main"]


def main() -> int:
    """Import the command line and run it; return the process exit code."""
    try:
        from .cli import main as run
    except KeyboardInterrupt:
        print("error: interrupted during start-up: nothing was saved", file=sys.stderr)
        return 130
    return run()
