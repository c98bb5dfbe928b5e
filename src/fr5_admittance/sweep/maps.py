"""Maps of a finished (or partial) sweep: one metric over two axes, a panel per controller.

:func:`write_maps` draws ``DIR/maps/<metric>.png`` over the first two axes for the status
(the worst status of each cell: green only if every run in it completed), the overshoot,
the steady band and the RMS error; :func:`plot_map` draws any metric over any two columns
(``fr5-admittance sweep --plot DIR --x KEY --y KEY --metric M``). A cell holding several
runs (replicas, other axes) shows their ``max`` (the worst case) unless told otherwise.
Grid sweeps are drawn as heat maps, random and Latin-hypercube ones as scattered points.

On a 1-D sweep over the control period and the adaptation rate, the exact sampled stability
bound (:func:`fr5_admittance.control.max_stable_sigma` over the base's stiffness range) and
the paper's eq. 22 are drawn over the panels that adapt.
"""

from __future__ import annotations

import difflib
import functools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._output import safe_name
from ..errors import ConfigError
from .table import read_meta, read_results

__all__ = ["AGGREGATES", "MAP_METRICS", "STATUS_COLORS", "default_axes", "plot_map", "write_maps"]

#: The maps a sweep draws by default.
MAP_METRICS = ("status", "overshoot_N", "steady_state_band_N", "rms_N")
#: How the runs of one cell are combined.
AGGREGATES = ("max", "median", "mean", "min")
#: Status colours, from the best outcome to the worst; a cell shows its worst run.
STATUS_COLORS = {
    "completed": "#2ca02c",
    "force_not_reached": "#bcbd22",
    "contact_lost": "#dbdb8d",
    "no_contact": "#c7c7c7",
    "unreachable": "#ffbb78",
    "workspace_violation": "#ff9896",
    "solver_failure": "#e377c2",
    "sensor_fault": "#f7b6d2",
    "aborted_force_limit": "#ff7f0e",
    "diverged": "#d62728",
    "unstable": "#9467bd",
    "rejected": "#7f7f7f",
    "interrupted": "#17becf",
    "failed": "#000000",
}
_DPI = 110
_METADATA = {"Software": None}
_ANNOTATE_CELLS = 120
#: Periods at which the stability bound is computed for the overlay.
_BOUND_POINTS = 48


def _close(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.5)
    return f"; did you mean {close[0]!r}?" if close else ""


def _numeric(table, name: str) -> bool:
    import pyarrow as pa

    kind = table.schema.field(name).type
    return pa.types.is_floating(kind) or pa.types.is_integer(kind)


def _scale(meta: dict | None, key: str, values: np.ndarray) -> str:
    """``"log"``, ``"lin"`` or ``"list"`` (evenly spaced cells labelled by value)."""
    for axis in (meta or {}).get("axes", []):
        if axis["key"] == key:
            return axis["scale"]
    finite = values[np.isfinite(values)]
    if finite.size and np.all(finite > 0) and finite.max() / finite.min() > 50:
        return "log"
    return "lin"


def _edges(centres: np.ndarray, scale: str) -> np.ndarray:
    if centres.size == 1:
        c = centres[0]
        return (
            np.array([c * 0.8, c * 1.25])
            if scale == "log" and c > 0
            else np.array([c - 0.5, c + 0.5])
        )
    if scale == "log":
        logs = np.log(centres)
        mid = np.exp(0.5 * (logs[1:] + logs[:-1]))
        first = np.exp(2 * logs[0] - math.log(mid[0]))
        last = np.exp(2 * logs[-1] - math.log(mid[-1]))
    else:
        mid = 0.5 * (centres[1:] + centres[:-1])
        first, last = 2 * centres[0] - mid[0], 2 * centres[-1] - mid[-1]
    return np.concatenate(([first], mid, [last]))


def _aggregate(values: list[Any], agg: str) -> float:
    finite = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not finite:
        return math.nan
    return float(getattr(np, agg)(finite))


def _worst(statuses: list[str]) -> str:
    order = list(STATUS_COLORS)
    return max(statuses, key=lambda s: order.index(s) if s in order else len(order))


@functools.lru_cache(maxsize=16)
def _bounds(m: float, b: float, k: float, k_min: float, k_max: float, lo: float, hi: float):
    """``(periods, exact sigma bound, eq. 22 bound)`` over ``lo .. hi`` (a bound costs ~0.1 s)."""
    from ..control.stability import max_stable_sigma, paper_sigma_bound
    from ..errors import UnstableSettings

    periods = np.geomspace(lo, hi, _BOUND_POINTS) if lo > 0 else np.linspace(lo, hi, _BOUND_POINTS)
    exact = []
    for dt in periods:
        try:
            exact.append(max_stable_sigma(m, b, float(dt), k_min, k_max, k))
        except UnstableSettings:  # the admittance loop itself is unstable: no sigma is stable
            exact.append(0.0)
    paper = [paper_sigma_bound(m, b, float(dt)) for dt in periods]
    return periods, np.array(exact), np.array(paper)


def _bound_curve(meta: dict, dt_is_x: bool, lo: float, hi: float):
    """The exact and eq. 22 sigma bounds over periods ``lo .. hi`` at the base's settings."""
    base = meta["base_settings"]
    m, b, k = base["controller.m"], base["controller.b"], base["controller.k"]
    k_mean, k_amp = base["env.stiffness"], base["env.stiffness_amplitude"]
    periods, exact, paper = _bounds(m, b, k, k_mean - k_amp, k_mean + k_amp, float(lo), float(hi))
    label = f"m = {m:g} kg, b = {b:g} N s/m, k_e = {k_mean:g} ± {k_amp:g} N/m"
    return periods, exact, paper, dt_is_x, label


def plot_map(
    folder: str | Path,
    x: str,
    y: str,
    metric: str,
    *,
    agg: str = "max",
    out: str | Path | None = None,
) -> Path:
    """Draw ``metric`` over columns ``x`` and ``y``, a panel per controller (and surface).

    Args:
        folder: the sweep's folder (its ``results.parquet``, parts and ``sweep.json``).
        x: the column (an axis) along the horizontal axis.
        y: the column along the vertical axis.
        metric: ``"status"`` or a numeric column (e.g. ``"overshoot_N"``).
        agg: how runs sharing a cell combine (:data:`AGGREGATES`).
        out: the PNG (default ``folder/maps/METRIC-X-Y.png``).

    Raises:
        ConfigError: unknown columns, a metric that is not a number, an unknown aggregate.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap, LogNorm, Normalize
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    from matplotlib.ticker import NullLocator

    folder = Path(folder)
    table = read_results(folder)
    meta = read_meta(folder) or {}
    names = table.column_names
    for what, name in (("--x", x), ("--y", y)):
        if name not in names:
            axes = [a["key"] for a in meta.get("axes", [])] or names
            raise ConfigError(
                f"{what} {name!r} is not a column of {str(folder)!r}"
                + _close(name, names)
                + f" (the axes: {', '.join(axes)})"
            )
        if not _numeric(table, name):
            raise ConfigError(f"{what} {name!r} is not a number column: expected an axis")
    if x == y:
        raise ConfigError(f"--x and --y are both {x!r}: expected two different axes")
    if metric not in names:
        raise ConfigError(f"--metric {metric!r} is not a column" + _close(metric, names))
    if metric != "status" and not _numeric(table, metric):
        raise ConfigError(f"--metric {metric!r} is not a number column: expected e.g. rms_N")
    if agg not in AGGREGATES:
        raise ConfigError(f"--agg {agg!r} is not allowed: expected one of {', '.join(AGGREGATES)}")

    data = table.to_pydict()
    xs = np.array([np.nan if v is None else float(v) for v in data[x]])
    ys = np.array([np.nan if v is None else float(v) for v in data[y]])
    surfaces = data.get("surface") or [None] * table.num_rows
    order = list(meta.get("controllers") or [])
    panels = sorted(
        set(zip(surfaces, data["controller"], strict=True)),
        key=lambda p: (str(p[0]), order.index(p[1]) if p[1] in order else len(order), p[1]),
    )
    panel_surfaces = sorted({p[0] for p in panels}, key=str)
    panel_controllers = list(dict.fromkeys(p[1] for p in panels))
    rows_n, cols_n = len(panel_surfaces), len(panel_controllers)
    x_scale, y_scale = _scale(meta, x, xs), _scale(meta, y, ys)
    x_values = np.unique(xs[np.isfinite(xs)])
    y_values = np.unique(ys[np.isfinite(ys)])
    gridded = meta.get("design", "grid") == "grid" and x_values.size * y_values.size <= 250_000

    # cell values per panel
    cells: dict[tuple, dict[tuple[float, float], list[Any]]] = {p: {} for p in panels}
    for i in range(table.num_rows):
        panel = (surfaces[i], data["controller"][i])
        value = data[metric][i]
        cells[panel].setdefault((xs[i], ys[i]), []).append(value)
    per_cell = max((len(v) for c in cells.values() for v in c.values()), default=1)

    fig = Figure(figsize=(1.0 + 4.2 * cols_n, 0.8 + 3.6 * rows_n))
    FigureCanvasAgg(fig)
    grid = fig.subplots(rows_n, cols_n, squeeze=False, sharex=True, sharey=True)
    status_map = metric == "status"
    overlay = None
    dt_key = _dt_key(meta, x, y)
    if dt_key is not None and x_values.size and y_values.size:
        periods = x_values if x == dt_key else y_values
        overlay = _bound_curve(meta, x == dt_key, periods[0], periods[-1])
    present: list[str] = []
    if status_map:
        worst = {_worst(v) for c in cells.values() for v in c.values()}
        present = [s for s in STATUS_COLORS if s in worst] + sorted(worst - set(STATUS_COLORS))
        colors = [STATUS_COLORS.get(s, "#8c564b") for s in present]
        cmap = ListedColormap(colors)
        norm = Normalize(-0.5, len(present) - 0.5)
    else:
        finite = [_aggregate(v, agg) for c in cells.values() for v in c.values()]
        finite = np.array([v for v in finite if math.isfinite(v)])
        cmap = "viridis"
        if finite.size and np.all(finite > 0) and finite.max() / finite.min() > 100:
            norm = LogNorm(finite.min(), finite.max())
        elif finite.size:
            norm = Normalize(
                finite.min(), finite.max() if finite.max() > finite.min() else finite.min() + 1
            )
        else:
            norm = Normalize(0, 1)
    mappable = None
    for r, surface in enumerate(panel_surfaces):
        for c, controller in enumerate(panel_controllers):
            ax = grid[r][c]
            panel = (surface, controller)
            title = controller if surface is None else f"{controller}, {surface}"
            ax.set_title(title)
            if panel not in cells:
                ax.set_axis_off()
                continue
            values = cells[panel]

            def value_of(v):
                return present.index(_worst(v)) if status_map else _aggregate(v, agg)

            if gridded:
                Z = np.full((y_values.size, x_values.size), np.nan)
                for (cx, cy), v in values.items():
                    if math.isfinite(cx) and math.isfinite(cy):
                        Z[np.searchsorted(y_values, cy), np.searchsorted(x_values, cx)] = value_of(
                            v
                        )
                xe = _edges(x_values, x_scale if x_scale != "list" else "lin")
                ye = _edges(y_values, y_scale if y_scale != "list" else "lin")
                ax.set_facecolor("#dddddd")
                mappable = ax.pcolormesh(
                    xe, ye, np.ma.masked_invalid(Z), cmap=cmap, norm=norm, shading="flat"
                )
                if Z.size <= _ANNOTATE_CELLS and not status_map:
                    for iy in range(Z.shape[0]):
                        for ix in range(Z.shape[1]):
                            if math.isfinite(Z[iy, ix]):
                                cx = (
                                    math.sqrt(xe[ix] * xe[ix + 1])
                                    if x_scale == "log"
                                    else 0.5 * (xe[ix] + xe[ix + 1])
                                )
                                cy = (
                                    math.sqrt(ye[iy] * ye[iy + 1])
                                    if y_scale == "log"
                                    else 0.5 * (ye[iy] + ye[iy + 1])
                                )
                                ax.text(
                                    cx,
                                    cy,
                                    f"{Z[iy, ix]:.3g}",
                                    ha="center",
                                    va="center",
                                    fontsize=6,
                                    color="w",
                                )
            else:
                pts = [(cx, cy, value_of(v)) for (cx, cy), v in values.items()]
                px, py, pv = (np.array(a, dtype=float) for a in zip(*pts, strict=True))
                ax.set_facecolor("#f4f4f4")
                mappable = ax.scatter(
                    px,
                    py,
                    c=np.ma.masked_invalid(pv),
                    cmap=cmap,
                    norm=norm,
                    s=18,
                    edgecolors="none",
                )
                missing = ~np.isfinite(pv)
                if missing.any():
                    ax.scatter(px[missing], py[missing], marker="x", c="#888888", s=14)
            if x_scale == "log":
                ax.set_xscale("log")
                ax.xaxis.set_minor_locator(NullLocator())  # minor log ticks cost seconds
            if y_scale == "log":
                ax.set_yscale("log")
                ax.yaxis.set_minor_locator(NullLocator())
            if x_scale == "list" and gridded:
                ax.set_xticks(x_values)
            if y_scale == "list" and gridded:
                ax.set_yticks(y_values)
            if overlay is not None and controller != "AC":
                periods, exact, paper, dt_is_x, label = overlay
                lines = ((periods, exact), (periods, paper))
                if not dt_is_x:
                    lines = ((exact, periods), (paper, periods))
                ax.plot(*lines[0], "w-", linewidth=2.2)
                ax.plot(*lines[0], "k-", linewidth=1.2, label="exact sampled bound")
                ax.plot(*lines[1], "k--", linewidth=1.0, label="paper eq. 22")
                ax.set_xlim(*_edges(x_values, x_scale)[[0, -1]])
                ax.set_ylim(*_edges(y_values, y_scale)[[0, -1]])
                ax.legend(loc="best", fontsize=6, title=label, title_fontsize=6, framealpha=0.6)
            if r == rows_n - 1:
                ax.set_xlabel(x)
            if c == 0:
                ax.set_ylabel(y)
    what = "worst status" if status_map else f"{metric} ({agg})"
    if per_cell > 1:
        what += f", up to {per_cell} runs a cell"
    fig.suptitle(f"{Path(str(meta.get('spec', folder))).stem}: {what}")
    if status_map:
        fig.legend(
            handles=[Patch(color=STATUS_COLORS.get(s, "#8c564b"), label=s) for s in present],
            loc="lower center",
            ncol=min(6, len(present)),
            fontsize=8,
        )
        _layout(fig, rows_n, cols_n, bottom=0.1)
    else:
        _layout(fig, rows_n, cols_n, right=0.9)
        if mappable is not None:
            bar_ax = fig.add_axes((0.93, 0.15, 0.015, 0.7))
            fig.colorbar(mappable, cax=bar_ax, label=metric)
    target = (
        Path(out)
        if out is not None
        else folder / "maps" / f"{safe_name(metric)}-{safe_name(x)}-{safe_name(y)}.png"
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=_DPI, metadata=_METADATA)
    return target


def _layout(fig, rows: int, cols: int, bottom: float = 0.0, right: float = 1.0) -> None:
    """Fixed margins (tight_layout measures every tick label and takes seconds here)."""
    width, height = fig.get_size_inches()
    fig.subplots_adjust(
        left=0.9 / width,
        right=right - 0.25 / width,
        bottom=bottom + 0.6 / height,
        top=1.0 - 0.75 / height,
        wspace=0.2,
        hspace=0.3,
    )


def _dt_key(meta: dict, x: str, y: str) -> str | None:
    """The period's key if the two axes are the 1-D period and adaptation rate, else None."""
    if meta.get("model") != "paper":
        return None
    if {x, y} == {"sim.dt", "controller.sigma"}:
        return "sim.dt"
    return None


def _number_axes(folder: Path) -> list[str]:
    meta = read_meta(folder) or {}
    return [a["key"] for a in meta.get("axes", []) if a.get("kind", "float") in ("float", "int")]


def default_axes(folder: str | Path) -> tuple[str, str]:
    """Return the first two number axes of the sweep in ``folder`` (the maps' x and y).

    Raises:
        ConfigError: the sweep has fewer than two number axes.
    """
    axes = _number_axes(Path(folder))
    if len(axes) < 2:
        raise ConfigError(
            f"{str(folder)!r} holds a sweep of fewer than two number axes: give --x and --y"
        )
    return axes[0], axes[1]


def write_maps(
    folder: str | Path,
    x: str | None = None,
    y: str | None = None,
    metrics: Sequence[str] = MAP_METRICS,
    agg: str = "max",
) -> list[Path]:
    """Draw ``folder/maps/METRIC.png`` for each metric over two axes.

    The axes default to the first two number axes of the sweep. Returns the files written
    (none for a sweep of fewer than two number axes).
    """
    folder = Path(folder)
    if x is None or y is None:
        axes = _number_axes(folder)
        if len(axes) < 2:
            return []
        x, y = axes[0], axes[1]
    written = []
    for metric in metrics:
        written.append(
            plot_map(
                folder, x, y, metric, agg=agg, out=folder / "maps" / f"{safe_name(metric)}.png"
            )
        )
    return written
