"""Generated blocks of the README: the text between a pair of HTML comment markers.

A command that owns a README table writes it with :func:`update_block` (``--update-readme``)
and a test compares :func:`block_of` the README with what the command generates now, so the
numbers a reader sees are the code's.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ._output import check_file, path_argument
from .errors import ConfigError

__all__ = [
    "add_update_readme_argument",
    "block_of",
    "check_readme",
    "markers",
    "update_block",
    "update_line",
]


def markers(name: str) -> tuple[str, str]:
    """Return the start and end markers of the block ``name``."""
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def block_of(text: str, name: str) -> str:
    """Return block ``name`` of a README's text, markers included ('' if it has none)."""
    start, end = markers(name)
    if start not in text or end not in text:
        return ""
    first = text.index(start)
    return text[first : text.index(end, first) + len(end)]


def _read_block(path: Path, name: str) -> tuple[str, int, int]:
    """Return the README's text and where block ``name`` starts and ends (markers included)."""
    start, end = markers(name)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        reason = error.strerror or str(error)
        raise ConfigError(
            f"README {str(path)!r} cannot be read: {reason}; expected a README holding one "
            f"{start} ... {end} block"
        ) from None
    except UnicodeDecodeError as error:
        raise ConfigError(f"README {str(path)!r} cannot be read: {error}") from None
    if text.count(start) != 1 or text.count(end) != 1:
        raise ConfigError(f"README {str(path)!r} must hold exactly one {start} ... {end} block")
    first, last = text.index(start), text.index(end) + len(end)
    if last < first:
        raise ConfigError(f"README {str(path)!r}: {end} comes before {start}")
    return text, first, last


def check_readme(readme: str | Path, name: str, what: str = "--update-readme") -> Path:
    """Return ``readme`` if block ``name`` of it can be rewritten: before any work starts.

    Raises:
        ConfigError: the file cannot be written, cannot be read, or lacks exactly one pair of
            the block's markers in order.
    """
    path = check_file(readme, what)
    _read_block(path, name)
    return path


def update_block(readme: str | Path, name: str, block: str) -> bool:
    """Replace block ``name`` (markers included) of the file with ``block``; True if changed.

    Raises:
        ConfigError: the file is missing, or lacks exactly one pair of the markers in order.
    """
    path = Path(readme)
    text, first, last = _read_block(path, name)
    new = text[:first] + block + text[last:]
    if new == text:
        return False
    path.write_text(new, encoding="utf-8")
    return True


def add_update_readme_argument(parser: argparse.ArgumentParser, block: str) -> None:
    """Add the ``--update-readme README`` option that rewrites the README's ``block`` block."""
    parser.add_argument(
        "--update-readme",
        type=path_argument,
        metavar="README",
        help=f"rewrite README's {block} block",
    )


def update_line(command: str, readme: str | Path, changed: bool) -> str:
    """The line a command prints after :func:`update_block`: ``command: updated README``."""
    return f"{command}: {'updated' if changed else 'unchanged'} {readme}"
