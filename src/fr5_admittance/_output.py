"""Output paths checked before any work starts, and Ctrl-C held off while files are written.

:func:`check_folder` and :func:`check_file` try the path for real (create the folders, write
a probe file) and undo what they did, so a bad ``--out`` is refused in the first second
rather than after minutes of simulation, and a refused command leaves nothing behind.
:class:`DeferredInterrupt` lets the file being written finish before a Ctrl-C takes effect,
so a command can say exactly which files it saved.
"""

from __future__ import annotations

import argparse
import errno
import os
import re
import signal
import threading
from pathlib import Path

from .errors import ConfigError

__all__ = ["DeferredInterrupt", "check_file", "check_folder", "safe_name"]


def safe_name(text: str) -> str:
    """Return ``text`` reduced to a file-name-safe label (letters, digits, ``._-``)."""
    return re.sub(r"[^A-Za-z0-9._-]", "", text) or "run"


def _reason(error: OSError) -> str:
    return error.strerror or errno.errorcode.get(error.errno or 0, str(error))


def path_argument(value: str) -> Path:
    """``type=`` for path options: an empty or blank path is refused, not read as ``.``."""
    if not value.strip():
        raise argparse.ArgumentTypeError(f"{value!r} is empty: expected a path")
    return Path(value)


def check_folder(folder: str | Path, what: str = "--out") -> Path:
    """Return ``folder`` if it can be created and written; leave nothing behind.

    Raises:
        ConfigError: naming ``what``, the path and why not (a file is in the way, no
            permission, a read-only or virtual file system, ...).
    """
    path = Path(folder)
    created: list[Path] = []
    try:
        existing = path
        while not existing.exists():
            if existing.parent == existing:
                break
            existing = existing.parent
        if existing.exists() and not existing.is_dir():
            where = "is a file" if existing == path else f"is under the file {str(existing)!r}"
            raise ConfigError(
                f"{what} {str(path)!r} {where}: expected a folder that can be created and written"
            )
        for parent in reversed([path, *path.parents]):
            if not parent.exists():
                parent.mkdir()
                created.append(parent)
        probe = path / f".fr5-admittance-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise ConfigError(
            f"{what} {str(path)!r} cannot be written: {_reason(error)}; expected a folder "
            "that can be created and written"
        ) from None
    finally:
        for made in reversed(created):
            try:
                made.rmdir()
            except OSError:
                pass
    return path


def check_file(file: str | Path, what: str, suffix: str = "") -> Path:
    """Return ``file`` if it can be written (its folder is checked as :func:`check_folder`).

    Raises:
        ConfigError: the path is a folder, has the wrong suffix, or its folder cannot be
            written.
    """
    path = Path(file)
    if path.is_dir():
        raise ConfigError(f"{what} {str(path)!r} is a folder: expected a file path")
    if suffix and path.suffix.lower() != suffix:
        raise ConfigError(f"{what} {str(path)!r}: expected a file ending in {suffix}")
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError(f"{what} {str(path)!r} cannot be written: permission denied")
    check_folder(path.parent if str(path.parent) else Path("."), what=f"{what} folder")
    return path


class DeferredInterrupt:
    """Within the block, a Ctrl-C (SIGINT) or SIGTERM is recorded in :attr:`pending`.

    The code inside checks :attr:`pending` between the steps it must not cut short (writing
    one file) and stops there. Outside the main thread it does nothing (signals go to the
    main thread only).
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.pending = False
        self._signal: int | None = None
        self._previous: dict[int, object] = {}

    def _handler(self, signum, frame) -> None:
        self.pending = True
        self._signal = signum

    def deliver(self) -> None:
        """After the block: hand a held signal to the handler it was held from."""
        if self._signal is not None:
            number, self._signal, self.pending = self._signal, None, False
            signal.raise_signal(number)

    def __enter__(self) -> DeferredInterrupt:
        if threading.current_thread() is threading.main_thread():
            for number in self.SIGNALS:
                self._previous[number] = signal.signal(number, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, handler)
        self._previous = {}
