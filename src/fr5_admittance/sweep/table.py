"""The results table of a sweep: ``DIR/results.parquet``, one row per run, kept as runs finish.

Every finished task (one arm run, or one chunk of 1-D runs) is written at once as its own
Parquet file under ``DIR/parts/`` (through a temporary file and an atomic rename), so a
Ctrl-C, a crash or a lost machine loses no finished run. The parts are merged into
``DIR/results.parquet`` (again atomically: the old table stays whole until the new one
replaces it) every :data:`MERGE_EVERY` parts and when the sweep ends or stops; a row is
identified by ``run_id``, the content hash of its settings, so a part merged twice (a crash
between the rename and the clean-up) is counted once. ``DIR/sweep.json`` says what the
columns are (axes and their scales, base, controllers) for ``--resume`` and ``--plot``.

Columns: one per axis, named by its key; ``controller``, ``surface`` (1-D sweeps),
``seed``, ``replica``, ``status``, ``error``, ``wall_s``; every key of ``polish --json``;
then ``run_index``, ``run_id`` and ``version``. The two keys of ``polish --json`` that hold
objects, ``payload`` and ``plant_info``, are kept as their JSON text (``json.loads`` gives
the summary's object back; :func:`decode` does it for a row).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..runs import SUMMARY_KEYS
from ..sim.log import atomic_write
from .spec import Spec

__all__ = [
    "MERGE_EVERY",
    "META_FILE",
    "PARTS_DIR",
    "RESULTS_FILE",
    "JSON_COLUMNS",
    "TIMING_COLUMNS",
    "ResultsTable",
    "columns_of",
    "decode",
    "read_meta",
    "read_results",
    "rows_of",
]

RESULTS_FILE = "results.parquet"
PARTS_DIR = "parts"
META_FILE = "sweep.json"
#: Parts merged into the table as they pile up (each merge rewrites the table).
MERGE_EVERY = 500
#: Columns that measure time, not the run: they differ between two runs of the same settings.
TIMING_COLUMNS = ("wall_s", "ticks_per_s", "ik_median_us", "ik_p99_us")

#: Keys of ``polish --json`` holding objects (or null): a column of their JSON text each.
JSON_COLUMNS = ("payload", "plant_info")

_STRING_KEYS = ("scenario", "robot", "plant", "controller", "status", "status_message", "reason")
_INT_KEYS = ("status_tick", "ticks", "ticks_planned")


def _json_text(value: Any) -> str | None:
    """A summary's object as JSON text (exact floats: ``json`` writes ``repr``)."""
    if value is None or isinstance(value, str):
        return value
    return json.dumps(value, separators=(",", ":"))


def decode(row: dict[str, Any]) -> dict[str, Any]:
    """Return a table row with its :data:`JSON_COLUMNS` turned back into objects."""
    out = dict(row)
    for name in JSON_COLUMNS:
        if isinstance(out.get(name), str):
            out[name] = json.loads(out[name])
    return out


def _arrow_type(kind: str):
    import pyarrow as pa

    return {
        "float": pa.float64(),
        "int": pa.int64(),
        "str": pa.string(),
        "bool": pa.bool_(),
        "floats": pa.list_(pa.float64()),
    }[kind]


def columns_of(spec: Spec) -> list[tuple[str, Any]]:
    """Return ``[(column, pyarrow type), ...]`` of the spec's results table, in order."""
    import pyarrow as pa

    columns = [(axis.key, _arrow_type(axis.kind)) for axis in spec.axes]
    columns.append(("controller", pa.string()))
    if spec.model == "paper":
        columns.append(("surface", pa.string()))
    columns += [
        ("seed", pa.int64()),
        ("replica", pa.int64()),
        ("status", pa.string()),
        ("error", pa.string()),
        ("wall_s", pa.float64()),
    ]
    for key in SUMMARY_KEYS:
        if key in ("controller", "status"):
            continue
        if key in _STRING_KEYS or key in JSON_COLUMNS:
            columns.append((key, pa.string()))
        elif key in _INT_KEYS:
            columns.append((key, pa.int64()))
        else:
            columns.append((key, pa.float64()))
    columns += [("run_index", pa.int64()), ("run_id", pa.string()), ("version", pa.string())]
    return columns


def _schema(columns):
    import pyarrow as pa

    return pa.schema([pa.field(name, kind) for name, kind in columns])


def rows_of(rows: list[dict[str, Any]], columns) -> Any:
    """Return the rows as a pyarrow Table with exactly these columns (missing keys null)."""
    import pyarrow as pa

    schema = _schema(columns)
    data = {}
    for name, kind in columns:
        values = [row.get(name) for row in rows]
        if name in JSON_COLUMNS:
            values = [_json_text(v) for v in values]
        elif pa.types.is_list(kind):
            values = [None if v is None else [float(x) for x in v] for v in values]
        elif pa.types.is_floating(kind):
            values = [None if v is None else float(v) for v in values]
        elif pa.types.is_integer(kind):
            values = [None if v is None else int(v) for v in values]
        data[name] = pa.array(values, type=kind)
    return pa.Table.from_pydict(data, schema=schema)


def _meta(spec: Spec, columns) -> dict[str, Any]:
    return {
        "spec": spec.origin,
        "base": spec.base,
        "model": spec.model,
        "plant": spec.plant,
        "design": spec.design,
        "controllers": list(spec.controllers),
        "surfaces": list(spec.surfaces),
        "axes": [
            {"key": a.key, "scale": a.scale, "kind": a.kind, "low": a.low, "high": a.high}
            for a in spec.axes
        ],
        "columns": [name for name, _ in columns],
        "base_settings": {
            k: list(v) if isinstance(v, tuple) else v for k, v in spec.base_config.items()
        },
    }


def read_meta(folder: str | Path) -> dict[str, Any] | None:
    """Return a sweep folder's ``sweep.json``, or None if it has none."""
    path = Path(folder) / META_FILE
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise ConfigError(
            f"{str(path)!r} cannot be read as a sweep's description: {error}"
        ) from None


def has_results(folder: str | Path) -> bool:
    """Whether ``folder`` holds rows of a sweep (its table or parts of it)."""
    folder = Path(folder)
    return (folder / RESULTS_FILE).is_file() or bool(_parts(folder))


def _parts(folder: Path) -> list[Path]:
    parts = folder / PARTS_DIR
    if not parts.is_dir():
        return []
    return sorted(
        p for p in parts.iterdir() if p.name.endswith(".parquet") and not p.name.startswith(".")
    )


def _read(path: Path):
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path)
    except Exception as error:  # a damaged file: say which
        raise ConfigError(f"{str(path)!r} is not a readable Parquet table: {error}") from None


def _combine(tables):
    """Concatenate tables, keep the last row of each run_id, sort by run_index."""
    import numpy as np
    import pyarrow as pa

    tables = [t for t in tables if t.num_rows]
    if not tables:
        return None
    table = pa.concat_tables(tables, promote_options="permissive")
    ids = table.column("run_id").to_pylist()
    last = {run_id: i for i, run_id in enumerate(ids)}
    if len(last) != len(ids):
        table = table.take(pa.array(sorted(last.values())))
    order = np.argsort(np.asarray(table.column("run_index").to_pylist()), kind="stable")
    return table.take(pa.array(order))


def read_results(folder: str | Path):
    """Return every row a sweep folder holds (table and unmerged parts) as a pyarrow Table.

    Raises:
        ConfigError: the folder holds no results, or a file in it is damaged.
    """
    folder = Path(folder)
    tables = []
    if (folder / RESULTS_FILE).is_file():
        tables.append(_read(folder / RESULTS_FILE))
    tables += [_read(p) for p in _parts(folder)]
    table = _combine(tables)
    if table is None:
        raise ConfigError(
            f"{str(folder)!r} holds no sweep results (no {RESULTS_FILE} and no parts)"
        )
    return table


class ResultsTable:
    """The results of one sweep folder, written as runs finish.

    Args:
        folder: the sweep's folder (``--out``).
        spec: the sweep.
        resume: continue the results already there (else the folder must hold none).

    Attributes:
        done: the ``run_id`` of every run the table already holds.

    Raises:
        ConfigError: the folder holds results but ``resume`` is off, or holds another
            sweep's (other columns).
    """

    def __init__(self, folder: str | Path, spec: Spec, resume: bool = False) -> None:
        self.folder = Path(folder)
        self.columns = columns_of(spec)
        self.path = self.folder / RESULTS_FILE
        self._parts_dir = self.folder / PARTS_DIR
        existing = self.path.is_file() or bool(_parts(self.folder))
        self.done: set[str] = set()
        if existing and not resume:
            raise ConfigError(
                f"--out {str(self.folder)!r} already holds a sweep's results: pass --resume to "
                "continue it, or choose another --out"
            )
        names = [name for name, _ in self.columns]
        if existing:
            meta = read_meta(self.folder)
            held = read_results(self.folder)
            if (meta and meta.get("columns") != names) or held.column_names != names:
                raise ConfigError(
                    f"--out {str(self.folder)!r} holds a sweep with other columns ("
                    + ", ".join(held.column_names[:6])
                    + ", ...): --resume continues the same spec only; choose another --out"
                )
            self.done = set(held.column("run_id").to_pylist())
        self._meta = _meta(spec, self.columns)
        self._opened = False
        self._written = 0
        self._since_merge = 0
        self._stamp = f"{os.getpid()}-{int(time.time() * 1000)}"

    def open(self) -> None:
        """Create the folder and write ``sweep.json`` (the first write does it if not done)."""
        if self._opened:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        self._parts_dir.mkdir(exist_ok=True)
        text = json.dumps(self._meta, indent=2, allow_nan=False) + "\n"
        atomic_write(self.folder / META_FILE, lambda f: f.write(text), text=True)
        self._opened = True

    def add(self, rows: list[dict[str, Any]]) -> Path | None:
        """Write the rows of one finished task as a part file now; return its path."""
        if not rows:
            return None
        import pyarrow.parquet as pq

        self.open()
        table = rows_of(rows, self.columns)
        path = self._parts_dir / f"part-{self._stamp}-{self._written:06d}.parquet"
        atomic_write(path, lambda f: pq.write_table(table, f))
        self._written += 1
        self._since_merge += 1
        self.done.update(row["run_id"] for row in rows)
        if self._since_merge >= MERGE_EVERY:
            self.merge()
        return path

    def merge(self) -> Path | None:
        """Merge every part into ``results.parquet`` (atomically); return its path."""
        import pyarrow.parquet as pq

        parts = _parts(self.folder)
        if not parts:
            return self.path if self.path.is_file() else None
        tables = [_read(self.path)] if self.path.is_file() else []
        tables += [_read(p) for p in parts]
        table = _combine(tables)
        self._since_merge = 0
        if table is None:
            return None
        atomic_write(self.path, lambda f: pq.write_table(table, f))
        for part in parts:
            part.unlink(missing_ok=True)
        return self.path

    def close(self) -> Path | None:
        """Merge the parts, then remove the parts folder if nothing is left in it."""
        path = self.merge()
        if not self._opened:
            return path
        try:
            self._parts_dir.rmdir()
        except OSError:  # not empty (another process's parts) or gone
            pass
        return path
