"""What a worker runs: one whole-arm run, or a chunk of 1-D runs, each turned into a row.

A row holds every key of ``polish --json`` (:data:`~fr5_admittance.runs.SUMMARY_KEYS`) plus
``error`` (the message of a run that did not run or raised, else None), ``wall_s`` (its
wall time, set-up included) and ``version`` (the package's). A run that fails never stops a
sweep: settings the stability check refuses give status ``unstable``, other refused
settings ``rejected``, an unexpected exception ``failed``, each with its message.

The functions take plain data (the base's text, the settings) so a worker that does not see
the driver's files, or runs another checkout, still runs exactly the run the driver planned.
"""

from __future__ import annotations

import hashlib
import tempfile
import time
from pathlib import Path
from typing import Any

from ..errors import Fr5AdmittanceError, UnstableSettings
from ..status import describe

__all__ = [
    "SWEEP_STATUSES",
    "arm_row",
    "paper_rows",
    "row_status",
    "status_meaning",
    "worker_version",
]

#: Row statuses a sweep adds to :data:`fr5_admittance.status.STATUSES`: runs that did not
#: run, and 1-D runs that ran away (the arm's safety supervisor ends those as aborts).
SWEEP_STATUSES = {
    "rejected": "the run's settings were refused before it ran (polish would exit 2): see error",
    "unstable": "the stability check refused the settings (allow_unstable = false): see error",
    "diverged": "the 1-D loop ran away (|e| beyond the surface's range plus 1 m): stopped",
}


def status_meaning(status: str) -> str:
    """Return what a row's status means, in words."""
    return SWEEP_STATUSES.get(status) or describe(status)


def row_status(error: BaseException) -> str:
    """Return the status of a run that raised ``error`` before or while running."""
    if isinstance(error, UnstableSettings):
        return "unstable"
    if isinstance(error, Fr5AdmittanceError):
        return "rejected"
    return "failed"


def _error_text(error: BaseException) -> str:
    if isinstance(error, Fr5AdmittanceError):
        return str(error)
    return f"{type(error).__name__}: {error}"


def worker_version() -> str:
    """Return the package version a worker runs (a sweep checks its workers with it)."""
    from .. import __version__

    return __version__


def _version() -> str:
    return worker_version()


_BASE_FILES: dict[str, str] = {}


def _base_file(name: str, text: str) -> str:
    """Return the scenario to run: the shipped one if its text is ``text``, else a copy.

    The copy, in a temporary folder of this process, is named ``NAME.toml`` so the run
    reports the same scenario name.
    """
    from ..config import scenario_names, scenario_path

    key = hashlib.sha256(f"{name}\n{text}".encode()).hexdigest()
    if key in _BASE_FILES:
        return _BASE_FILES[key]
    chosen = None
    if name in scenario_names(arm=True):
        shipped = scenario_path(name, arm=True)
        if shipped.read_text(encoding="utf-8-sig") == text:
            chosen = name
    if chosen is None:
        folder = Path(tempfile.mkdtemp(prefix="fr5-sweep-base-"))
        path = folder / f"{Path(name).stem}.toml"
        path.write_text(text, encoding="utf-8")
        chosen = str(path)
    _BASE_FILES[key] = chosen
    return chosen


def arm_row(
    name: str,
    text: str,
    controller: str,
    overrides: dict[str, Any],
    allow_unstable: bool = False,
) -> dict[str, Any]:
    """Run one whole-arm run with :func:`~fr5_admittance.runs.run_scenario`; return its row.

    The run is ``run_scenario(base, controller, None, overrides)``: what ``polish --json
    --scenario BASE --controller C --set KEY=VALUE ...`` prints, the plant being one of the
    overrides (``plant.kind``).

    Args:
        name: the base's name (a shipped scenario's, or a file's stem).
        text: the base file's text.
        controller: ``controller.kind``.
        overrides: ``{key: value}`` settings on top of the base (``plant.kind`` among them).
        allow_unstable: run settings the stability check refuses.
    """
    from ..runs import SUMMARY_KEYS, run_scenario

    start = time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
    row.update(
        scenario=Path(name).stem,
        plant=overrides.get("plant.kind"),
        controller=controller,
        error=None,
    )
    try:
        scenario = _base_file(name, text)
        row.update(
            run_scenario(scenario, controller, None, overrides, allow_unstable=allow_unstable)
        )
    except Exception as error:  # the sweep goes on: the run becomes a row saying why
        status = row_status(error)
        row.update(status=status, status_message=status_meaning(status), error=_error_text(error))
    row["wall_s"] = time.perf_counter() - start
    row["version"] = _version()
    return row


def paper_rows(
    name: str,
    items: list[tuple[int, dict[str, Any], str, str]],
    allow_unstable: bool = False,
    engine: str = "batch",
    changed: tuple[str, ...] = (),
) -> list[tuple[int, dict[str, Any]]]:
    """Run a chunk of 1-D runs; return ``[(index, row), ...]``.

    Args:
        name: the base's name.
        items: ``(index, settings, controller, surface)`` of each run.
        allow_unstable: skip the stability check.
        engine: ``"batch"`` (all together, :func:`~.batch1d.batch_rows`) or ``"scalar"``
            (one by one with :func:`~fr5_admittance.paper.loop.simulate`).
        changed: the settings the sweep sets (stability messages name those first).
    """
    from ..runs import SUMMARY_KEYS
    from .batch1d import batch_rows, paper_case, scalar_row
    from .spec import PAPER_PLANT

    start = time.perf_counter()
    out: list[tuple[int, dict[str, Any]]] = []
    valid = []
    for index, settings, controller, surface in items:
        try:
            case = paper_case(
                settings, controller, surface, allow_unstable=allow_unstable, changed=changed
            )
        except Exception as error:
            status = row_status(error)
            row: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
            row.update(
                scenario=name,
                plant=PAPER_PLANT,
                controller=controller,
                status=status,
                status_message=status_meaning(status),
                error=_error_text(error),
            )
            out.append((index, row))
        else:
            valid.append((index, case))
    if engine == "scalar":
        for index, case in valid:
            one = time.perf_counter()
            try:
                row = scalar_row(case, name)
                row["error"] = None
            except Exception as error:
                status = row_status(error)
                row = dict.fromkeys(SUMMARY_KEYS)
                row.update(scenario=name, plant=PAPER_PLANT, controller=case.kind, status=status)
                row["error"] = _error_text(error)
            row["status_message"] = status_meaning(row["status"])
            row["wall_s"] = time.perf_counter() - one
            out.append((index, row))
    elif valid:
        try:
            rows = batch_rows([case for _, case in valid], name)
            for row in rows:
                row["error"] = None
        except Exception as error:  # one bad chunk: every run in it says why
            rows = []
            for _, case in valid:
                row = dict.fromkeys(SUMMARY_KEYS)
                row.update(scenario=name, plant=PAPER_PLANT, controller=case.kind, status="failed")
                row["error"] = _error_text(error)
                rows.append(row)
        for (index, _), row in zip(valid, rows, strict=True):
            row["status_message"] = status_meaning(row["status"])
            out.append((index, row))
    share = (time.perf_counter() - start) / max(1, len(items))
    version = _version()
    for _, row in out:
        if engine != "scalar" or row.get("wall_s") is None:
            row["wall_s"] = share
        row["version"] = version
    out.sort(key=lambda pair: pair[0])
    return out
