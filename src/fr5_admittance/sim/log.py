"""A per-tick signal log in preallocated arrays, saved atomically as ``.npz`` and ``.csv``.

The loop declares its channels once (name, per-tick shape, unit) and hands over each tick as
one tuple (:meth:`TickLog.append`): appending a tuple costs a fraction of one NumPy store, and
the rows are moved into the arrays in blocks (every :data:`FLUSH_TICKS` ticks, and whenever a
channel is read). :meth:`TickLog.save` writes only the ticks run so far, through a temporary
file and ``os.replace``, so an interrupted run never leaves a half-written log.
"""

from __future__ import annotations

import csv
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Fr5AdmittanceError

__all__ = ["TickLog", "load_log"]

_META_KEY = "meta_json"
#: Rows held as tuples before they are moved into the arrays (bounds the memory they take).
FLUSH_TICKS = 256


class _Channels(Mapping):
    """The log's channels by name; reading one first moves the appended rows in."""

    def __init__(self, log: TickLog, arrays: dict[str, np.ndarray]) -> None:
        self._log = log
        self._arrays = arrays

    def __getitem__(self, name: str) -> np.ndarray:
        if self._log._pending:
            self._log.flush()
        return self._arrays[name]

    def __iter__(self):
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)


class TickLog:
    """Preallocated per-tick channels.

    Args:
        capacity: number of ticks to reserve.
        channels: ``{name: (shape_per_tick, unit)}``; ``()`` is a scalar channel.

    Attributes:
        arrays: ``{name: array}``, each channel as a ``(capacity, *shape)`` array (NaN where
            nothing was recorded); reading a channel brings it up to date.
        count: ticks recorded so far.
    """

    def __init__(self, capacity: int, channels: Mapping[str, tuple[tuple[int, ...], str]]) -> None:
        self.capacity = int(capacity)
        self.units = {name: unit for name, (_, unit) in channels.items()}
        self._arrays = {
            name: np.full((self.capacity, *shape), np.nan) for name, (shape, _) in channels.items()
        }
        self._columns = list(self._arrays.values())
        self.arrays: Mapping[str, np.ndarray] = _Channels(self, self._arrays)
        self._pending: list[tuple] = []
        self._flushed = 0
        self.count = 0
        self.meta: dict[str, Any] = {}

    def append(self, row: tuple) -> None:
        """Record the next tick: one value per channel, in the channels' order.

        A scalar channel takes a number, a vector channel a sequence of its length. The
        values are read when the row is moved into the arrays, so pass arrays this tick
        owns (not buffers it will overwrite).
        """
        if self.count >= self.capacity:
            raise Fr5AdmittanceError(f"the log is full: it holds {self.capacity} ticks")
        if len(row) != len(self._columns):
            raise Fr5AdmittanceError(
                f"log row {self.count} has {len(row)} values for {len(self._columns)} channels"
            )
        self._pending.append(row)
        self.count += 1
        if len(self._pending) >= FLUSH_TICKS:
            self.flush()

    def flush(self) -> None:
        """Move the appended rows into the arrays."""
        rows = self._pending
        if not rows:
            return
        start, stop = self._flushed, self._flushed + len(rows)
        for array, values in zip(self._columns, zip(*rows, strict=True), strict=True):
            array[start:stop] = values
        self._pending = []
        self._flushed = stop

    def view(self) -> dict[str, np.ndarray]:
        """Return the channels trimmed to the ticks recorded so far (views, no copy)."""
        self.flush()
        return {name: array[: self.count] for name, array in self._arrays.items()}

    def save(self, stem: str | Path) -> tuple[Path, Path]:
        """Write ``stem.npz`` and ``stem.csv`` atomically; return both paths."""
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        data = self.view()
        meta = dict(self.meta, units=self.units, ticks=self.count)
        npz_path = stem.with_suffix(".npz")
        csv_path = stem.with_suffix(".csv")
        _atomic_write(
            npz_path, lambda f: np.savez_compressed(f, **data, **{_META_KEY: json.dumps(meta)})
        )
        _atomic_write(csv_path, lambda f: _write_csv(f, data, self.units), text=True)
        return npz_path, csv_path


def load_log(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a log written by :meth:`TickLog.save`; return ``(channels, meta)``."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    if not path.is_file():
        raise Fr5AdmittanceError(f"log file {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as archive:
            channels = {k: archive[k] for k in archive.files if k != _META_KEY}
            meta = json.loads(str(archive[_META_KEY])) if _META_KEY in archive.files else {}
    except (OSError, ValueError) as error:
        raise Fr5AdmittanceError(f"log file {str(path)!r} cannot be read: {error}") from None
    return channels, meta


def _atomic_write(path: Path, write, text: bool = False) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w" if text else "wb", newline="" if text else None) as handle:
            write(handle)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _write_csv(handle, data: Mapping[str, np.ndarray], units: Mapping[str, str]) -> None:
    columns: list[str] = []
    blocks: list[np.ndarray] = []
    for name, array in data.items():
        flat = array.reshape(array.shape[0], -1)
        unit = f" [{units[name]}]" if units.get(name) else ""
        if flat.shape[1] == 1:
            columns.append(f"{name}{unit}")
        else:
            columns.extend(f"{name}_{i}{unit}" for i in range(flat.shape[1]))
        blocks.append(flat)
    writer = csv.writer(handle)
    writer.writerow(columns)
    if blocks:
        table = np.hstack(blocks)
        writer.writerows(np.char.mod("%.9g", table).tolist())
