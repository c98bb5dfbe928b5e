"""The ``fr5-admittance`` command line: one sub-command per module in ``commands/``.

Every sub-command module defines ``register(subparsers)``, which adds its parser and sets
``func(args) -> int`` as the default. Errors a user can cause (bad settings, unknown scenario,
unstable gains) end with one message on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence

from .errors import ConfigError, Fr5AdmittanceError

__all__ = ["build_parser", "main"]

#: Sub-command modules under ``fr5_admittance.commands``, in the order ``--help`` lists them.
COMMANDS = (
    "demo",
    "paper",
    "experiment",
    "polish",
    "emulate",
    "table",
    "compare",
    "replay",
    "faults",
    "validate",
    "bench",
    "settings",
    "sweep",
)

EXIT_OK = 0
EXIT_USAGE = 2
#: Interrupted (Ctrl-C or SIGTERM); the output's reader went away (SIGPIPE's code); the
#: output could not be written (a full disk under stdout).
EXIT_INTERRUPTED = 130
EXIT_PIPE = 141
EXIT_OUTPUT = 1
_OUTPUT_ERRORS = (errno.ENOSPC, errno.EIO, errno.EBADF, errno.EDQUOT)


class _Parser(argparse.ArgumentParser):
    """argparse parser whose usage errors follow our one-line, exit-2 rule."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"error: {message} (see `{self.prog} --help`)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every available sub-command registered."""
    parser = _Parser(
        prog="fr5-admittance",
        description="Force-controlled polishing on the FAIRINO FR5: paper reproduction, "
        "whole-arm simulation, benchmarks.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMANDS:
        importlib.import_module(f"fr5_admittance.commands.{name}").register(subparsers)
    return parser


def _check_environment() -> None:
    """Refuse an environment that would break a command half-way (before any work)."""
    backend = os.environ.get("MPLBACKEND")
    if backend is None:
        return
    try:
        import matplotlib  # noqa: F401  (validates MPLBACKEND on import)
    except ValueError as error:
        reason = str(error).removeprefix("Key backend: ")
        raise ConfigError(
            f"environment variable MPLBACKEND={backend!r}: {reason}; or unset it (every plot "
            "is written to a file)"
        ) from None


def _terminated(signum, frame) -> None:
    raise KeyboardInterrupt("terminated (SIGTERM)")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the process exit code.

    SIGTERM is handled like Ctrl-C (SIGINT): the run stops, says what it saved, exits 130.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminated)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        try:
            _check_environment()
            return int(args.func(args) or EXIT_OK)
        except Fr5AdmittanceError as error:
            print(f"error: {error}", file=sys.stderr)
            return EXIT_USAGE
    except KeyboardInterrupt as interrupt:
        print(f"error: {interrupt or 'interrupted: nothing was saved'}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of our output went away (``| head``): nothing more can be said to it
        _silence_stdout()
        return EXIT_PIPE
    except OSError as error:
        # a write to stdout fails without a file name (a file of ours would carry one)
        if error.filename is None and error.errno in _OUTPUT_ERRORS:
            _silence_stdout()
            print(f"error: cannot write the output: {error.strerror}", file=sys.stderr)
            return EXIT_OUTPUT
        raise


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's own final flush cannot fail."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
