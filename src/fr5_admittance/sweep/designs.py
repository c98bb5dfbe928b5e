"""Designs: the points of a sweep, each ``{axis key: value}``.

- ``grid``: every combination of the axes' values (the first axis varies slowest).
- ``random``: ``samples`` points, each axis drawn uniformly (log-uniformly on a log range, one
  of the values with equal chance on a list axis).
- ``lhs``: a Latin hypercube of ``samples`` points: each axis is cut into ``samples`` equal
  strata (in log on a log range) and every stratum holds exactly one point.

Random designs are reproducible: the same spec and ``seed`` give the same points.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from .spec import Spec

__all__ = ["design_points", "grid_points", "lhs_unit", "random_unit"]


def grid_points(spec: Spec) -> list[dict[str, Any]]:
    """Return every combination of the axes' values, the first axis varying slowest."""
    keys = spec.axis_keys
    return [
        dict(zip(keys, combo, strict=True))
        for combo in itertools.product(*(a.values for a in spec.axes))
    ]


def random_unit(samples: int, dims: int, seed: int) -> np.ndarray:
    """Return ``(samples, dims)`` uniform positions in [0, 1) from ``seed``."""
    rng = np.random.default_rng(seed)
    return rng.random((samples, dims))


def lhs_unit(samples: int, dims: int, seed: int) -> np.ndarray:
    """Return a ``(samples, dims)`` Latin hypercube in [0, 1): one point per stratum and axis."""
    rng = np.random.default_rng(seed)
    unit = np.empty((samples, dims))
    for j in range(dims):
        unit[:, j] = (rng.permutation(samples) + rng.random(samples)) / samples
    return unit


def design_points(spec: Spec) -> list[dict[str, Any]]:
    """Return the design's points, each ``{axis key: value}`` (values checked by the schema)."""
    if spec.design == "grid":
        return grid_points(spec)
    samples = int(spec.samples or 0)
    dims = len(spec.axes)
    unit = (random_unit if spec.design == "random" else lhs_unit)(samples, dims, spec.seed)
    columns = []
    for j, axis in enumerate(spec.axes):
        setting = spec.schema.settings[axis.key]
        columns.append(axis.draw(unit[:, j], setting, f"{spec.origin}: axes.{axis.key}"))
    return [dict(zip(spec.axis_keys, row, strict=True)) for row in zip(*columns, strict=True)]
