"""A sweep on Dask distributed: the spec's runs mapped over a cluster, rows written as they come.

Without a scheduler address the sweep starts its own cluster of local worker processes,
``LocalCluster(n_workers=N, threads_per_worker=1, processes=True)`` (N = the machine's cores
by default); with ``scheduler="tcp://HOST:PORT"`` it runs the same tasks on an existing
cluster (``dask scheduler`` / ``dask worker tcp://HOST:PORT``, or dask-jobqueue), whose
workers must have this package installed. Tasks go out with ``client.map`` and come back
with ``as_completed``; a task whose worker is lost is rescheduled by Dask, one that kills
its workers again and again (``KilledWorker``) becomes rows of status ``failed``. Whole-arm
runs are one task each, 1-D runs go in chunks to the batch engine.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from .._output import DeferredInterrupt, check_folder
from ..errors import ConfigError
from ..sim.resources import human_seconds
from .plan import Run, estimate_sweep, paper_chunks, plan_runs
from .spec import Spec
from .table import ResultsTable

__all__ = ["DEFAULT_RETRIES", "SweepProgress", "SweepReport", "run_sweep", "start_client"]

#: Times a task that raised is tried again (a worker lost is rescheduled besides).
DEFAULT_RETRIES = 2
#: Seconds to wait for a scheduler given by address.
CONNECT_TIMEOUT = 10.0
#: Statuses of runs that did not run (their row says why).
REFUSED = ("rejected", "unstable")


@dataclass
class SweepReport:
    """What a sweep did.

    Attributes:
        results: the results table's path.
        runs: runs in the spec.
        skipped: runs already in the table (``resume``).
        done: runs finished now.
        statuses: ``{status: rows}`` over the whole table's runs done now.
        seconds: wall time of the sweep [s].
        workers: workers used.
        interrupted: the sweep was stopped before every run was done.
    """

    results: Path
    runs: int
    skipped: int
    done: int
    statuses: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    workers: int = 0
    interrupted: bool = False

    def as_dict(self) -> dict[str, Any]:
        """Return the report as JSON-ready data."""
        return {
            "results": str(self.results),
            "runs": self.runs,
            "skipped": self.skipped,
            "done": self.done,
            "statuses": dict(sorted(self.statuses.items())),
            "seconds": self.seconds,
            "workers": self.workers,
            "interrupted": self.interrupted,
        }


class SweepProgress:
    """A progress line on stderr: runs done, failed, refused, and the time left.

    Redrawn in place on a terminal, a line per 10 % elsewhere.
    """

    def __init__(self, total: int, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled and total > 0
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._start = time.perf_counter()
        self._logged = -10
        self.done = self.failed = self.refused = 0

    def update(self, statuses: list[str]) -> None:
        """Count the rows of one finished task."""
        self.done += len(statuses)
        self.failed += sum(s == "failed" for s in statuses)
        self.refused += sum(s in REFUSED for s in statuses)
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self._start
        left = elapsed / self.done * (self.total - self.done) if self.done else math.inf
        percent = int(100 * self.done / self.total)
        eta = "?" if not math.isfinite(left) else human_seconds(left)
        text = (
            f"sweep {self.done}/{self.total} runs, {self.failed} failed, {self.refused} refused"
            f", {human_seconds(elapsed)} gone, {eta} left"
        )
        if self._tty:
            filled = 30 * percent // 100
            self.stream.write(f"\r[{'#' * filled}{'-' * (30 - filled)}] {text}   ")
            self.stream.flush()
        elif percent >= self._logged + 10 or self.done == self.total:
            self._logged = percent - percent % 10
            self.stream.write(text + "\n")
            self.stream.flush()

    def close(self) -> None:
        """End the line on a terminal."""
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()


def start_client(workers: int | None = None, scheduler: str | None = None):
    """Return ``(client, cluster)``: a new local cluster's, or one connected to ``scheduler``.

    Raises:
        ConfigError: Dask is not installed, or the scheduler cannot be reached.
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError(
            "the sweep needs Dask distributed and pyarrow: pip install 'fr5-admittance[sweep]'"
        ) from None
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as error:
            raise ConfigError(
                f"--scheduler {scheduler!r} cannot be reached: {error}; expected the address "
                "of a running `dask scheduler`, e.g. tcp://host:8786"
            ) from None
        return client, None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    return Client(cluster), cluster


def _check_workers(client, say: Callable[[str], None]) -> int:
    """Return the number of workers; refuse ones without this package, warn on other versions."""
    from .. import __version__
    from .tasks import worker_version

    try:
        versions = client.run(worker_version)
    except Exception as error:
        raise ConfigError(
            f"the cluster's workers cannot run fr5_admittance ({type(error).__name__}: {error}): "
            "install the package on every worker"
        ) from None
    if not versions:
        raise ConfigError("the cluster has no workers: start some with `dask worker ADDRESS`")
    others = sorted({v for v in versions.values() if v != __version__})
    if others:
        say(
            f"warning: workers run fr5-admittance {', '.join(others)}, this is {__version__}; "
            "each row records the version that ran it"
        )
    return len(versions)


def _row(spec: Spec, run: Run, result: dict[str, Any]) -> dict[str, Any]:
    """A table row: the run's identity, then the worker's summary."""
    row = dict(result)
    row.update(run.point)
    row.update(
        controller=run.controller,
        surface=run.surface,
        seed=run.seed,
        replica=run.replica,
        run_index=run.index,
        run_id=run.run_id,
    )
    return row


def _failed_rows(spec: Spec, runs: list[Run], error: BaseException) -> list[dict[str, Any]]:
    from .. import __version__
    from ..runs import SUMMARY_KEYS
    from .tasks import status_meaning

    rows = []
    for run in runs:
        result: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
        result.update(
            scenario=spec.name,
            plant=spec.plant,
            status="failed",
            status_message=status_meaning("failed"),
            error=f"the task failed on the cluster: {type(error).__name__}: {error}",
            version=__version__,
        )
        rows.append(_row(spec, run, result))
    return rows


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def run_sweep(
    spec: Spec,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    resume: bool = False,
    engine: str = "batch",
    progress: bool = True,
    say: Callable[[str], None] | None = None,
    on_rows: Callable[[list[dict[str, Any]]], None] | None = None,
    retries: int = DEFAULT_RETRIES,
    chunk_runs: int = 4096,
) -> SweepReport:
    """Run the spec's runs on a Dask cluster; write ``out/results.parquet``; return a report.

    Args:
        spec: the checked spec.
        out: the sweep's folder.
        workers: local worker processes (default: the cores); ignored with a scheduler.
        scheduler: address of an existing cluster's scheduler.
        client: an existing ``distributed.Client`` to use (not closed here).
        resume: skip the runs the table already holds (by settings hash).
        engine: 1-D runs: ``"batch"`` or ``"scalar"``.
        progress: draw the progress line.
        say: called with each line of information (default: stderr).
        on_rows: called with the rows of each finished task after they are saved.
        retries: times a task that raised is tried again.
        chunk_runs: most 1-D runs in one batch task.

    On Ctrl-C (or any exception from ``on_rows``) the runs finished so far are saved and
    merged, the cluster's remaining tasks cancelled, and the error re-raised (a
    ``KeyboardInterrupt`` saying how many runs were saved).

    Raises:
        ConfigError: the folder cannot be written or holds another sweep, Dask is missing,
            the scheduler cannot be reached.
    """
    say = say or (lambda line: print(line, file=sys.stderr))
    if engine not in ("batch", "scalar"):
        raise ConfigError(f"engine {engine!r} is not known: expected 'batch' or 'scalar'")
    started = time.perf_counter()
    check_folder(out)
    runs = plan_runs(spec)
    table = ResultsTable(out, spec, resume)
    pending = [run for run in runs if run.run_id not in table.done]
    skipped = len(runs) - len(pending)
    report = SweepReport(table.path, len(runs), skipped, 0)
    own = client is None
    planned_workers = workers or os.cpu_count() or 1
    estimate = estimate_sweep(spec, pending, planned_workers, engine)
    say(
        f"sweep {spec.origin}: {len(runs)} runs ({_count(spec.points(), 'point')} x "
        + _count(len(spec.controllers), "controller")
        + (f" x {_count(len(spec.surfaces), 'surface')}" if spec.surfaces else "")
        + (f" x {spec.replicas} replicas" if spec.replicas > 1 else "")
        + ")"
        + (f", {skipped} already in {table.path}" if skipped else "")
        + f"; to run: {estimate.describe()}"
    )
    if not pending:
        table.close()
        report.statuses = {}
        report.seconds = time.perf_counter() - started
        return report
    cluster = None
    futures: list[Any] = []
    bar = SweepProgress(0, enabled=False)
    try:
        if own:
            client, cluster = start_client(workers, scheduler)
        report.workers = _check_workers(client, say)
        table.open()
        bar = SweepProgress(len(pending), enabled=progress)  # its clock starts here
        futures, members = _submit(
            client, spec, pending, engine, retries, chunk_runs, report.workers
        )
        from distributed import as_completed

        for future in as_completed(futures):
            task_runs = members[future.key]
            try:
                result = future.result()
            except Exception as error:  # KilledWorker and the like: rows that say so
                rows = _failed_rows(spec, task_runs, error)
            else:
                if spec.model == "arm":
                    rows = [_row(spec, task_runs[0], result)]
                else:
                    by_index = dict(result)
                    rows = [_row(spec, run, by_index[run.index]) for run in task_runs]
            with DeferredInterrupt() as interrupt:
                table.add(rows)
            report.done += len(rows)
            for row in rows:
                report.statuses[row["status"]] = report.statuses.get(row["status"], 0) + 1
            bar.update([row["status"] for row in rows])
            if interrupt.pending:
                raise KeyboardInterrupt
            if on_rows is not None:
                on_rows(rows)
    except BaseException as error:
        report.interrupted = True
        bar.close()
        _stop(client, futures)
        with DeferredInterrupt():
            table.merge()
        if isinstance(error, KeyboardInterrupt):
            raise KeyboardInterrupt(
                f"interrupted: {skipped + report.done} of {len(runs)} runs are saved in "
                f"{table.path}; run again with --resume to do the rest"
            ) from None
        raise
    finally:
        if own and client is not None:
            _close(client, cluster)
    bar.close()
    with DeferredInterrupt():
        table.close()
    report.seconds = time.perf_counter() - started
    return report


def _submit(
    client, spec: Spec, pending: list[Run], engine: str, retries: int, chunk_runs: int, workers: int
):
    """Send the tasks; return ``(futures, {future key: runs})``."""
    from .tasks import arm_row, paper_rows

    members: dict[str, list[Run]] = {}
    if spec.model == "arm":
        keys = [f"fr5-sweep-arm-{run.run_id}-{run.index}" for run in pending]
        futures = client.map(
            arm_row,
            [spec.name] * len(pending),
            [spec.base_text] * len(pending),
            [run.controller for run in pending],
            [run.overrides for run in pending],
            [spec.allow_unstable] * len(pending),
            key=keys,
            retries=retries,
            pure=False,
        )
        for key, run in zip(keys, pending, strict=True):
            members[key] = [run]
        return futures, members
    chunks = paper_chunks(spec, pending, workers, chunk_runs)
    keys = [f"fr5-sweep-1d-{chunk[0].run_id}-{len(chunk)}-{i}" for i, chunk in enumerate(chunks)]
    items = [
        [(run.index, run.settings, run.controller, run.surface) for run in chunk]
        for chunk in chunks
    ]
    changed = (*spec.fixed, *spec.axis_keys)
    futures = client.map(
        paper_rows,
        [spec.name] * len(chunks),
        items,
        [spec.allow_unstable] * len(chunks),
        [engine] * len(chunks),
        [changed] * len(chunks),
        key=keys,
        retries=retries,
        pure=False,
    )
    for key, chunk in zip(keys, chunks, strict=True):
        members[key] = chunk
    return futures, members


def _stop(client, futures) -> None:
    if client is None or not futures:
        return
    try:
        client.cancel([f for f in futures if not f.done()])
    except Exception:  # the cluster may be gone already
        pass


def _close(client, cluster) -> None:
    try:
        client.close()
    finally:
        if cluster is not None:
            cluster.close()
