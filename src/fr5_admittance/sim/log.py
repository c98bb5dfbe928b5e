"""A per-tick signal log: preallocated arrays, or chunks streamed to disk for long runs.

The loop declares its channels once (name, per-tick shape, unit) and hands over each tick as
one tuple (:meth:`TickLog.append`): appending a tuple costs a fraction of one NumPy store, and
the rows are moved into arrays in blocks of :data:`FLUSH_TICKS` (and whenever a channel is
read), a channel at a time, through ``struct`` where it can (:func:`_fill`). Each block is
offered to ``on_block`` first, every tick of it, so running metrics see the whole run even
when the log keeps one tick in ``every``.

A log of up to ``memory_ticks`` rows lives in memory. A longer one keeps only its last chunk
of :data:`CHUNK_TICKS` rows there and appends the others to raw files in a spool folder, so a
run of any length runs in bounded memory; :meth:`TickLog.save` then streams them into the
``.npz`` and ``.csv``. Files are written through a temporary file and ``os.replace``, so an
interrupted save never leaves a half-written log, with the permissions of any other file
the process writes.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import struct
import tempfile
import zipfile
import zlib
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import Fr5AdmittanceError

__all__ = [
    "CHUNK_TICKS",
    "FLUSH_TICKS",
    "MEMORY_TICKS",
    "TickLog",
    "atomic_write",
    "load_log",
    "log_bytes_per_row",
]

_META_KEY = "meta_json"
#: Rows held as tuples before they are moved into the arrays (bounds the memory they take).
FLUSH_TICKS = 256
#: Rows a log keeps in memory; a longer log is spooled to disk (320 bytes a row: ~320 MB).
MEMORY_TICKS = 1_000_000
#: Rows of one spooled chunk (a multiple of FLUSH_TICKS).
CHUNK_TICKS = 65_536
#: Rows written to the CSV at a time (their text is ~100 bytes a value while it is formed).
CSV_BLOCK = 4096

Channels = Mapping[str, tuple[tuple[int, ...], str]]


def log_bytes_per_row(channels: Channels) -> int:
    """Return the bytes one row of ``channels`` takes in memory or in the ``.npz``."""
    return 8 * sum(int(np.prod(shape)) for shape, _ in channels.values())


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write(path: Path, write: Callable[[Any], None], text: bool = False) -> Path:
    """Write ``path`` through a temporary file and ``os.replace``; return ``path``.

    ``write(handle)`` fills the file. The file gets the permissions a plain ``open`` would
    give it (``mkstemp`` makes them private), so every output of a run shares one mode.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w" if text else "wb", newline="" if text else None) as handle:
            write(handle)
        os.chmod(tmp, _default_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _fill(column: np.ndarray, values: tuple) -> None:
    """``column[:] = values``, one value per row: a number, or a sequence for a vector channel.

    Through ``struct`` where it can: it converts a Python number in ~80 instructions, where
    NumPy takes ~300, and a short list in ~250 per entry, where NumPy takes ~2,000, and the
    log converts every value of every tick. A value that is the same object on every row (a
    channel a run does not fill, such as the estimates of a stack that does not estimate) is
    converted once. Whatever these do not take (rows that are arrays, values that are not
    numbers, rows of the wrong length) goes through NumPy's conversion, so the values stored,
    and the errors raised, are NumPy's.
    """
    n = len(values)
    first = values[0]
    try:
        if first is values[-1] and values.count(first) == n:  # identity first: no compares
            column[:] = first
            return
        if column.ndim == 1:
            column[:] = np.frombuffer(struct.pack(f"{n}d", *values))
            return
        if column.ndim == 2 and type(first) is not np.ndarray:
            parts = tuple(zip(*values, strict=True))  # each component, over the rows
            if len(parts) == column.shape[1]:
                for j, part in enumerate(parts):
                    column[:, j] = np.frombuffer(struct.pack(f"{n}d", *part))
                return
    except (struct.error, TypeError, ValueError, OverflowError):
        pass  # not for these: NumPy's conversion below
    column[:] = values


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
    """Per-tick channels, in memory or spooled to disk.

    Args:
        capacity: the most ticks the run can have.
        channels: ``{name: (shape_per_tick, unit)}``; ``()`` is a scalar channel.
        every: keep one tick in ``every`` (tick 0, ``every``, ...); ``on_block`` still sees all.
        memory_ticks: rows kept in memory; a log with more rows is spooled to ``spool_dir``.
        spool_dir: folder for the chunk files of a long log (created; removed by :meth:`save`).
        on_block: called as ``on_block(block)`` with every moved block of ticks,
            ``{name: (n, *shape) array}`` (views, valid during the call).

    Attributes:
        arrays: in memory: ``{name: array}`` of ``(rows, *shape)`` (NaN where nothing was
            recorded); reading a channel brings it up to date.
        ticks: ticks appended so far (:attr:`count`: the rows kept of them).
        rows: the rows the log holds when every tick of ``capacity`` is appended.
        spooled: whether the log streams its rows to disk.
    """

    def __init__(
        self,
        capacity: int,
        channels: Channels,
        *,
        every: int = 1,
        memory_ticks: int = MEMORY_TICKS,
        spool_dir: str | Path | None = None,
        on_block: Callable[[Mapping[str, np.ndarray]], None] | None = None,
    ) -> None:
        self.capacity = int(capacity)
        self.every = int(every)
        if self.every < 1:
            raise Fr5AdmittanceError(f"log every = {every!r}: expected a whole number >= 1")
        self.units = {name: unit for name, (_, unit) in channels.items()}
        self.shapes = {name: tuple(shape) for name, (shape, _) in channels.items()}
        self.rows = -(-self.capacity // self.every)
        self.spooled = self.rows > memory_ticks
        if self.spooled and spool_dir is None:
            raise Fr5AdmittanceError(
                f"a log of {self.rows} rows is more than {memory_ticks} to hold in memory: "
                "give it a spool folder"
            )
        size = CHUNK_TICKS if self.spooled else self.rows
        self._arrays = {name: np.full((size, *s), np.nan) for name, s in self.shapes.items()}
        self._block = {name: np.empty((FLUSH_TICKS, *s)) for name, s in self.shapes.items()}
        self._columns = list(self._arrays.values())
        self._width = len(self._columns)
        self._block_columns = list(self._block.values())
        self.arrays: Mapping[str, np.ndarray] = _Channels(self, self._arrays)
        self.on_block = on_block
        self._pending: list[tuple] = []
        self._last_block_size = 0
        self.ticks = 0
        self._held = 0  # rows in the arrays (the current chunk, when spooled)
        self._spool_dir = Path(spool_dir) if self.spooled else None
        self._spooled_rows = 0
        self._spool: dict[str, Any] = {}
        self.meta: dict[str, Any] = {}

    def append(self, row: tuple) -> None:
        """Record the next tick: one value per channel, in the channels' order.

        A scalar channel takes a number, a vector channel a sequence of its length. The
        values are read when the row is moved into the arrays, so pass arrays this tick
        owns (not buffers it will overwrite).
        """
        if self.ticks >= self.capacity:
            raise Fr5AdmittanceError(f"the log is full: it holds {self.capacity} ticks")
        if len(row) != self._width:
            raise Fr5AdmittanceError(
                f"log row {self.ticks} has {len(row)} values for {self._width} channels"
            )
        self._pending.append(row)
        self.ticks += 1
        if len(self._pending) >= FLUSH_TICKS:
            self.flush()

    @property
    def count(self) -> int:
        """Rows in the log so far: one for every ``every`` ticks appended (tick 0 first)."""
        return -(-self.ticks // self.every)

    def latest(self) -> dict[str, Any]:
        """Return the last appended tick as ``{channel: value}`` (e.g. for a live view)."""
        row = self._pending[-1] if self._pending else None
        if row is None:
            if self.ticks == 0:
                raise Fr5AdmittanceError("the log holds no tick yet")
            return {name: self._block[name][self._last_block_size - 1] for name in self._block}
        return dict(zip(self._arrays, row, strict=True))

    def flush(self) -> None:
        """Move the appended rows into the arrays (or the spool)."""
        rows = self._pending
        if not rows:
            return
        n = len(rows)
        first_tick = self.ticks - n
        for column, values in zip(self._block_columns, zip(*rows, strict=True), strict=True):
            _fill(column[:n], values)
        self._pending = []
        self._last_block_size = n
        block = {name: column[:n] for name, column in self._block.items()}
        if self.on_block is not None:
            self.on_block(block)
        offset = (-first_tick) % self.every  # the first kept tick of the block
        keep = slice(offset, n, self.every)
        kept = len(range(offset, n, self.every))
        while kept:
            room = self._columns[0].shape[0] - self._held
            take = min(kept, room)
            part = slice(keep.start, keep.start + take * self.every, self.every)
            for array, column in zip(self._columns, self._block_columns, strict=True):
                array[self._held : self._held + take] = column[part]
            self._held += take
            kept -= take
            keep = slice(part.stop, n, self.every)
            if self.spooled and self._held == self._columns[0].shape[0]:
                self._spill()

    def _spill(self) -> None:
        """Append the chunk in memory to the spool files and empty it."""
        if not self._spool:
            self._spool_dir.mkdir(parents=True, exist_ok=True)
            for name in self._arrays:
                self._spool[name] = open(self._spool_dir / f"{name}.raw", "wb")  # noqa: SIM115
        for name, array in self._arrays.items():
            array[: self._held].tofile(self._spool[name])
        self._spooled_rows += self._held
        self._held = 0

    def view(self) -> dict[str, np.ndarray]:
        """Return the channels trimmed to the rows recorded so far (views, no copy)."""
        self.flush()
        if self.spooled:
            raise Fr5AdmittanceError(
                f"the log of {self.count} rows is streamed to disk: read it with blocks()"
            )
        return {name: array[: self.count] for name, array in self._arrays.items()}

    def blocks(
        self, size: int = CHUNK_TICKS, channels: tuple[str, ...] | None = None
    ) -> Iterator[dict[str, np.ndarray]]:
        """Yield the rows recorded so far in order, in blocks of at most ``size`` rows."""
        self.flush()
        names = list(self._arrays) if channels is None else list(channels)
        for handle in self._spool.values():
            handle.flush()
        for start in range(0, self._spooled_rows, size):
            rows = min(size, self._spooled_rows - start)
            yield {name: self._read_spool(name, start, rows) for name in names}
        for start in range(0, self._held, size):
            stop = min(self._held, start + size)
            yield {name: self._arrays[name][start:stop] for name in names}

    def _read_spool(self, name: str, start: int, rows: int) -> np.ndarray:
        shape = self.shapes[name]
        per_row = int(np.prod(shape))
        with open(self._spool_dir / f"{name}.raw", "rb") as handle:
            handle.seek(8 * per_row * start)
            flat = np.fromfile(handle, dtype=np.float64, count=per_row * rows)
        return flat.reshape(rows, *shape)

    def sampled(self, max_rows: int) -> dict[str, np.ndarray]:
        """Return every channel with at most ``max_rows`` rows: every s-th row (for plots)."""
        self.flush()
        stride = max(1, -(-self.count // max_rows))
        if not self.spooled and stride == 1:
            return self.view()
        parts: dict[str, list[np.ndarray]] = {name: [] for name in self._arrays}
        seen = 0
        for block in self.blocks():
            n = next(iter(block.values())).shape[0]
            first = (-seen) % stride
            for name, values in block.items():
                parts[name].append(np.array(values[first::stride]))
            seen += n
        return {
            name: np.concatenate(chunks) if chunks else np.empty((0, *self.shapes[name]))
            for name, chunks in parts.items()
        }

    def save(self, stem: str | Path, write_csv: bool = True) -> tuple[Path, Path | None]:
        """Write ``stem.npz`` (and ``stem.csv``) atomically; return both paths."""
        stem = Path(stem)
        npz = self.save_npz(stem.with_suffix(".npz"))
        return npz, self.save_csv(stem.with_suffix(".csv")) if write_csv else None

    def save_npz(self, path: str | Path) -> Path:
        """Write the channels, units and :attr:`meta` to ``path`` (``.npz``) atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.flush()
        meta = dict(self.meta, units=self.units, ticks=self.count, every=self.every)
        return atomic_write(path, lambda f: self._write_npz(f, meta))

    def save_csv(self, path: str | Path) -> Path:
        """Write the channels to ``path`` as CSV (a header row with units) atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.flush()
        return atomic_write(path, self._write_csv, text=True)

    def close(self) -> None:
        """Remove the spool files (the log's rows on disk are gone after this)."""
        for handle in self._spool.values():
            handle.close()
        self._spool = {}
        if self._spool_dir is not None and self._spool_dir.exists():
            shutil.rmtree(self._spool_dir, ignore_errors=True)

    def _write_npz(self, handle, meta: Mapping[str, Any]) -> None:
        # np.savez's layout (one .npy member per channel), streamed a block at a time
        with zipfile.ZipFile(handle, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as archive:
            for name, shape in self.shapes.items():
                header = {"descr": "<f8", "fortran_order": False, "shape": (self.count, *shape)}
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array_header_2_0(member, header)
                    for block in self.blocks(channels=(name,)):
                        member.write(np.ascontiguousarray(block[name], dtype="<f8").tobytes())
            text = np.array(json.dumps(meta))
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, text, allow_pickle=False)
            archive.writestr(f"{_META_KEY}.npy", buffer.getvalue())

    def _write_csv(self, handle) -> None:
        columns: list[str] = []
        for name, shape in self.shapes.items():
            unit = f" [{self.units[name]}]" if self.units.get(name) else ""
            size = int(np.prod(shape))
            if size == 1:
                columns.append(f"{name}{unit}")
            else:
                columns.extend(f"{name}_{i}{unit}" for i in range(size))
        writer = csv.writer(handle)
        writer.writerow(columns)
        for block in self.blocks(CSV_BLOCK):
            n = next(iter(block.values())).shape[0]
            table = np.hstack([values.reshape(n, -1) for values in block.values()])
            writer.writerows(np.char.mod("%.9g", table).tolist())


def load_log(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a log written by :meth:`TickLog.save`; return ``(channels, meta)``.

    Raises:
        Fr5AdmittanceError: the file is missing, not a log, truncated or corrupt; the message
            names the path as given.
    """
    given = str(path)
    path = Path(path)
    if path.suffix != ".npz" and not path.exists():
        path = path.with_suffix(".npz")
    if path.is_dir():
        raise Fr5AdmittanceError(f"log file {given!r} is a directory: expected a log.npz file")
    if not path.is_file():
        raise Fr5AdmittanceError(f"log file {given!r} does not exist")
    if path.stat().st_size and not zipfile.is_zipfile(path):
        # np.load would read a .npy as one array, or call text "pickled data"
        raise Fr5AdmittanceError(
            f"log file {given!r} cannot be read: it is not an .npz archive (expected a log.npz "
            "written by `fr5-admittance polish`)"
        )
    try:
        with np.load(path, allow_pickle=False) as archive:
            channels = {k: archive[k] for k in archive.files if k != _META_KEY}
            meta = json.loads(str(archive[_META_KEY])) if _META_KEY in archive.files else {}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as error:
        reason = str(error) or type(error).__name__
        raise Fr5AdmittanceError(
            f"log file {given!r} cannot be read: {reason} (expected a log.npz written by "
            "`fr5-admittance polish`)"
        ) from None
    if not isinstance(meta, dict):
        raise Fr5AdmittanceError(f"log file {given!r} has no valid metadata")
    return channels, meta
