"""A per-tick signal log in preallocated arrays, saved atomically as ``.npz`` and ``.csv``.

The loop declares its channels once (name, per-tick shape, unit). Every channel is a view of
one table with a row per tick, so a loop can write a tick's channels in a few slice
assignments (``table[k, columns[...]]``) instead of one store per channel. :meth:`TickLog.save`
writes only the ticks run so far, through a temporary file and ``os.replace``, so an
interrupted run never leaves a half-written log.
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


class TickLog:
    """Preallocated per-tick channels, all views of one table.

    Args:
        capacity: number of ticks to reserve.
        channels: ``{name: (shape_per_tick, unit)}``; ``()`` is a scalar channel, ``(n,)``
            a vector.

    Attributes:
        table: ``capacity x width`` array, a row per tick, the channels side by side in the
            order given (NaN where nothing was written).
        columns: ``{name: slice}``, where each channel sits in a row of ``table``.
        arrays: ``{name: view}``, each channel as a ``(capacity, *shape)`` view of ``table``.
    """

    def __init__(self, capacity: int, channels: Mapping[str, tuple[tuple[int, ...], str]]) -> None:
        self.capacity = int(capacity)
        self.units = {name: unit for name, (_, unit) in channels.items()}
        self.columns: dict[str, slice] = {}
        start = 0
        for name, (shape, _) in channels.items():
            if len(shape) > 1:
                raise Fr5AdmittanceError(f"log channel {name!r}: shape {shape} is not () or (n,)")
            self.columns[name] = slice(start, start + (shape[0] if shape else 1))
            start = self.columns[name].stop
        self.table = np.full((self.capacity, start), np.nan)
        self.arrays = {
            name: self.table[:, self.columns[name]]
            if shape
            else self.table[:, self.columns[name].start]
            for name, (shape, _) in channels.items()
        }
        self.count = 0
        self.meta: dict[str, Any] = {}

    def view(self) -> dict[str, np.ndarray]:
        """Return the channels trimmed to the ticks recorded so far (views, no copy)."""
        return {name: array[: self.count] for name, array in self.arrays.items()}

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
