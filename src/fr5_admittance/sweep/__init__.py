"""Sweeps: one spec, many runs (whole-arm or the paper's 1-D loop), on Dask, into Parquet.

- :mod:`.spec`: the spec file, checked as a scenario is (:func:`load_spec`).
- :mod:`.designs`: grid, random and Latin-hypercube points (:func:`design_points`).
- :mod:`.plan`: the runs of a spec, each with the content hash of its settings
  (:func:`plan_runs`), and the sweep's time estimate.
- :mod:`.batch1d`: the 1-D loop on arrays over many runs, equal to the scalar loop.
- :mod:`.tasks`: what a worker runs: one arm run, or a chunk of 1-D runs, as table rows.
- :mod:`.table`: the results table (``results.parquet``), written as runs finish.
- :mod:`.runner`: the sweep on a Dask cluster (local or remote), with resume (:func:`run_sweep`).
- :mod:`.maps`: heat maps of two axes (:func:`write_maps`, :func:`plot_map`).

The heavy parts (Dask, pyarrow, matplotlib) are imported on first use: checking a spec needs
none of them (``pip install fr5-admittance[sweep]`` installs them).
"""

from __future__ import annotations

import importlib

__all__ = [
    "Axis",
    "Spec",
    "design_points",
    "load_spec",
    "parse_spec",
    "plan_runs",
    "plot_map",
    "read_results",
    "run_sweep",
    "write_maps",
]

_HOMES = {
    "Axis": "spec",
    "Spec": "spec",
    "load_spec": "spec",
    "parse_spec": "spec",
    "design_points": "designs",
    "plan_runs": "plan",
    "read_results": "table",
    "run_sweep": "runner",
    "plot_map": "maps",
    "write_maps": "maps",
}


def __getattr__(name: str):
    if name in _HOMES:
        return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
