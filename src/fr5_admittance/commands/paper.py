"""``fr5-admittance paper``: reproduce the paper's simulation (Fig. 5, Figs. 7-9) in one go.

Runs the tracking differentiator of Fig. 5, then AC, AAC and TD+AAC on the plane, slope and
sine surfaces with the 1-D model of :mod:`fr5_admittance.sim.paper1d`, plus the same nine runs
at a slower control rate (same integral gain K_I = sigma/dt, and same sigma) to show what the
paper's unstated control period changes. Writes the figures, prints the paper's numbers beside
ours, and can rewrite the README's generated block.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import textwrap
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._checks import non_negative, positive
from .._output import check_file, check_folder
from .._readme import block_of, markers, update_block
from ..analysis.metrics import ForceMetrics, StepMetrics, force_metrics, step_metrics
from ..config import Config, Schema, Setting, scenario_path
from ..control import TrackingDifferentiator
from ..errors import InvalidParameter
from ..sim import paper1d
from ..sim.paper1d import (
    CONTROLLERS,
    SURFACES,
    Paper1DResult,
    Servo,
    Stiffness,
    Surface,
    prepare,
    simulate,
)
from ..sim.resources import PAPER_TICK_SECONDS, Estimate, check_estimate

__all__ = [
    "README_END",
    "README_START",
    "Reproduction",
    "RunSummary",
    "TDRun",
    "claims_table",
    "load_settings",
    "readme_block",
    "readme_block_of",
    "register",
    "reproduce",
    "runs_table",
    "settings_schema",
    "td_curves",
    "to_json",
    "update_readme",
    "write_figures",
]

#: Fig. 5 of the paper (Section III): TD step of 10 N with h = 0.01 s and three speed factors.
FIG5_STEP = 10.0  # [N]
FIG5_H = 0.01  # [s]
FIG5_R0 = (10.0, 100.0, 1000.0)  # [N/s^2]
#: Long enough for the slowest Fig. 5 curve (2*sqrt(10/10) = 2 s) to settle visibly [s].
FIG5_DURATION = 3.0

#: Steady-state bands the paper reports in Section V.A [N] (text under Figs. 8 and 9).
PAPER_BANDS = {
    ("slope", "AC"): 1.2,
    ("slope", "TD+AAC"): 0.01,
    ("sine", "AC"): 4.0,
    ("sine", "TD+AAC"): 0.7,
}
#: Two runs "agree" when they differ by at most this fraction ...
AGREEMENT_TOLERANCE = 0.05
#: ... of the reference value, or of this floor for bands smaller than it [N]: the paper's
#: finest reported band (+-0.01 N), below which a relative comparison means nothing.
BAND_FLOOR = 0.01

#: Markers of the README block this command owns.
README_BLOCK = "paper"
README_START, README_END = markers(README_BLOCK)
#: The shipped scenario read unless ``--config`` is given.
SCENARIO = "paper"
#: Where figures go unless ``--out`` is given (relative to the working directory).
DEFAULT_OUT = Path("results") / "paper"
FIGURE_FILES = {
    "td": "fig5_td.png",
    "plane": "fig7_plane.png",
    "slope": "fig8_slope.png",
    "sine": "fig9_sine.png",
}
FIGURE_TITLES = {
    "plane": "Fig. 7: force tracking on the plane",
    "slope": "Fig. 8: force tracking on the slope",
    "sine": "Fig. 9: force tracking on the sine surface",
}


def _positive(unit: str) -> Callable[[str, Any], float]:
    return lambda key, value: positive(key, value, unit)


def _non_negative(unit: str) -> Callable[[str, Any], float]:
    return lambda key, value: non_negative(key, value, unit)


def _ticks(key: str, value: int) -> int:
    if value < 0:
        raise InvalidParameter(key, value, "an integer >= 0 [ticks]")
    return value


def settings_schema() -> Schema:
    """Return the schema of the ``paper`` settings (defaults: ``scenarios/paper.toml``)."""
    pos, nonneg = _positive, _non_negative
    return Schema(
        [
            Setting("sim.dt", 1e-4, unit="s", doc="control period lambda", check=pos("s")),
            Setting("sim.duration", 20.0, unit="s", doc="length of each run", check=pos("s")),
            Setting(
                "sim.steady_window", 5.0, unit="s", doc="final window for band/RMS", check=pos("s")
            ),
            Setting(
                "sim.initial_gap", 0.0, unit="m", doc="tool-surface gap at t=0", check=nonneg("m")
            ),
            Setting("sim.servo_tau", 0.0, unit="s", doc="servo lag, 0 = ideal", check=nonneg("s")),
            Setting(
                "sim.delay_ticks", 0, kind="int", unit="ticks", doc="command delay", check=_ticks
            ),
            Setting("controller.m", 1.0, unit="kg", doc="virtual mass", check=pos("kg")),
            Setting("controller.b", 125.0, unit="N s/m", doc="virtual damping", check=pos("N s/m")),
            Setting("controller.k", 0.0, unit="N/m", doc="virtual stiffness", check=nonneg("N/m")),
            Setting("controller.sigma", 0.002, doc="adaptation rate per tick", check=pos("")),
            Setting("td.r0", 500.0, unit="N/s^2", doc="TD speed factor", check=pos("N/s^2")),
            Setting("td.h0", 0.0, unit="s", doc="TD filter factor, 0 = dt", check=nonneg("s")),
            Setting("setpoint.force", 50.0, unit="N", doc="desired force", check=pos("N")),
            Setting(
                "env.stiffness",
                paper1d.DEFAULT_STIFFNESS,
                unit="N/m",
                doc="mean stiffness",
                check=pos("N/m"),
            ),
            Setting(
                "env.stiffness_amplitude",
                paper1d.DEFAULT_STIFFNESS_AMPLITUDE,
                unit="N/m",
                doc="stiffness variation",
                check=nonneg("N/m"),
            ),
            Setting(
                "env.stiffness_period",
                paper1d.DEFAULT_STIFFNESS_PERIOD,
                unit="s",
                doc="its period",
                check=pos("s"),
            ),
            Setting(
                "env.slope_rate", paper1d.DEFAULT_SLOPE_RATE, unit="m/s", doc="slope rise rate"
            ),
            Setting(
                "env.sine_amplitude", paper1d.DEFAULT_SINE_AMPLITUDE, unit="m", doc="sine amplitude"
            ),
            Setting(
                "env.sine_period",
                paper1d.DEFAULT_SINE_PERIOD,
                unit="s",
                doc="sine period",
                check=pos("s"),
            ),
            Setting(
                "variants.dt", 1e-3, unit="s", doc="period of the rate variants", check=pos("s")
            ),
        ]
    )


def load_settings(config: str | Path | None = None, overrides: tuple[str, ...] = ()) -> Config:
    """Return the settings from ``config`` (the shipped ``paper.toml`` if None) and overrides."""
    path = scenario_path(SCENARIO) if config is None else Path(config)
    return settings_schema().load(path, overrides)


@dataclass(frozen=True)
class TDRun:
    """One Fig. 5 curve.

    Attributes:
        r0: TD speed factor [N/s^2].
        t: times [s].
        value: TD output v1 [N].
        metrics: reach time and overshoot.
        expected_reach_time: minimum-time estimate ``2*sqrt(step/r0)`` [s].
    """

    r0: float
    t: np.ndarray
    value: np.ndarray
    metrics: StepMetrics
    expected_reach_time: float


@dataclass(frozen=True)
class RunSummary:
    """One force-tracking run and its metrics.

    Attributes:
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        controller: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``.
        dt: control period [s].
        sigma: adaptation rate per tick [-].
        variant: label of the run set (``"reference"``, ``"same K_I"``, ``"same sigma"``).
        result: the time histories.
        metrics: force metrics, None if the run diverged.
    """

    surface: str
    controller: str
    dt: float
    sigma: float
    variant: str
    result: Paper1DResult
    metrics: ForceMetrics | None


@dataclass(frozen=True)
class Reproduction:
    """Everything one ``paper`` run computes.

    Attributes:
        settings: the settings used.
        td: the Fig. 5 curves.
        runs: the nine reference runs (surfaces x controllers).
        variants: the same nine runs at ``variants.dt``, same K_I then same sigma.
    """

    settings: Config
    td: list[TDRun]
    runs: list[RunSummary]
    variants: list[RunSummary]

    def run(self, surface: str, controller: str, variant: str = "reference") -> RunSummary:
        """Return the run of one surface, controller and variant."""
        pool = self.runs if variant == "reference" else self.variants
        for item in pool:
            if (item.surface, item.controller, item.variant) == (surface, controller, variant):
                return item
        raise KeyError((surface, controller, variant))


def td_curves() -> list[TDRun]:
    """Run the TD of Fig. 5 (a 10 N step from rest at h = 0.01 s)."""
    ticks = int(round(FIG5_DURATION / FIG5_H))
    t = np.arange(ticks + 1) * FIG5_H
    curves = []
    for r0 in FIG5_R0:
        td = TrackingDifferentiator(r0, FIG5_H)
        # the first sample is the TD's initial state, then one value per tick
        value = np.array([td.value] + [td.step(FIG5_STEP) for _ in range(ticks)])
        curves.append(
            TDRun(
                r0=r0,
                t=t,
                value=value,
                metrics=step_metrics(t, value, FIG5_STEP),
                expected_reach_time=2.0 * math.sqrt(FIG5_STEP / r0),
            )
        )
    return curves


def reproduce(
    settings: Config,
    *,
    allow_unstable: bool = False,
    progress: Callable[[str], None] | None = None,
) -> Reproduction:
    """Run the whole reproduction: Fig. 5 and the 3 x 3 runs, plus the two rate variants.

    Every controller is built and its loop checked for stability before anything runs.

    Args:
        settings: checked settings (see :func:`settings_schema`).
        allow_unstable: run unstable settings anyway (to show the divergence).
        progress: called with one line per finished run (e.g. to print on stderr).

    Returns:
        The curves, runs and metrics.

    Raises:
        InvalidParameter: inconsistent settings (e.g. a window longer than the run).
        UnstableSettings: an unstable loop, unless ``allow_unstable``.
    """
    say = progress or (lambda line: None)
    s = settings
    dt, duration, window = s["sim.dt"], s["sim.duration"], s["sim.steady_window"]
    if window > duration:
        raise InvalidParameter("sim.steady_window", window, f"<= sim.duration = {duration:g} [s]")
    stiffness = Stiffness(
        s["env.stiffness"], s["env.stiffness_amplitude"], s["env.stiffness_period"]
    )
    servo = Servo(s["sim.servo_tau"], s["sim.delay_ticks"])
    surfaces = {
        kind: Surface(kind, s["env.slope_rate"], s["env.sine_amplitude"], s["env.sine_period"])
        for kind in SURFACES
    }
    sigma = s["controller.sigma"]
    rate_sets = [
        ("reference", dt, sigma),
        # same integral gain K_I = sigma/dt at the slower rate
        ("same K_I", s["variants.dt"], sigma * s["variants.dt"] / dt),
        # the paper's sigma read literally at the slower rate
        ("same sigma", s["variants.dt"], sigma),
    ]
    jobs = []
    changed = {k for k, source in s.sources.items() if source == "--set"}
    owners = {
        "controller.m": "m",
        "controller.b": "b",
        "env.stiffness": "k_e",
        "env.stiffness_amplitude": "k_e",
        "controller.sigma": "sigma",
    }
    for variant, period, gain in rate_sets:
        dt_key = "sim.dt" if variant == "reference" else "variants.dt"
        suspects = tuple(
            dict.fromkeys(
                owners.get(key, "dt") for key in changed if key in owners or key == dt_key
            )
        )
        for kind in CONTROLLERS:
            # built here, checked for stability before any run starts
            controller, _ = prepare(
                kind,
                m=s["controller.m"],
                b=s["controller.b"],
                dt=period,
                k=s["controller.k"],
                sigma=gain,
                r0=s["td.r0"],
                h0=s["td.h0"] or None,
                stiffness=stiffness,
                allow_unstable=allow_unstable,
                keys={"dt": dt_key},
                suspects=suspects,
            )
            jobs.append((variant, period, gain, kind, controller))

    started = time.perf_counter()
    td = td_curves()
    say(f"paper: Fig. 5 TD ({len(td)} curves) in {time.perf_counter() - started:.2f} s")
    runs: list[RunSummary] = []
    variants: list[RunSummary] = []
    for variant, period, gain, kind, controller in jobs:
        for surface in SURFACES:
            started = time.perf_counter()
            result = simulate(
                controller,
                f_desired=s["setpoint.force"],
                duration=duration,
                surface=surfaces[surface],
                stiffness=stiffness,
                initial_gap=s["sim.initial_gap"],
                servo=servo,
            )
            metrics = None
            if result.diverged_at is None:
                metrics = force_metrics(result.t, result.force, s["setpoint.force"], window)
            summary = RunSummary(surface, kind, period, gain, variant, result, metrics)
            (runs if variant == "reference" else variants).append(summary)
            state = "" if metrics else f", DIVERGED at t = {result.diverged_at:.4g} s"
            say(
                f"paper: {surface:5s} {kind:6s} dt = {period:g} s sigma = {gain:g}"
                f"{state} in {time.perf_counter() - started:.2f} s"
            )
    order = {name: i for i, name in enumerate(SURFACES)}
    runs.sort(key=lambda r: order[r.surface])
    variants.sort(key=lambda r: (r.variant != "same K_I", order[r.surface]))
    return Reproduction(settings=settings, td=td, runs=runs, variants=variants)


def _run_dict(run: RunSummary) -> dict[str, Any]:
    m = run.metrics
    return {
        "surface": run.surface,
        "controller": run.controller,
        "dt_s": run.dt,
        "sigma": run.sigma,
        "peak_N": float(np.max(run.result.force)) if m is None else m.peak,
        "overshoot_N": None if m is None else m.overshoot,
        "steady_state_band_N": None if m is None else m.steady_state_band,
        "rms_N": None if m is None else m.rms,
        "settling_time_s": None if m is None else m.settling_time,
        "rise_time_s": None if m is None else m.rise_time,
        "diverged_at_s": run.result.diverged_at,
    }


def to_json(rep: Reproduction) -> dict[str, Any]:
    """Return the machine-readable table (see the command's ``--help`` for the keys)."""
    return {
        "td": [
            {
                "r0": c.r0,
                "reach_time_s": c.metrics.reach_time,
                "expected_reach_time_s": c.expected_reach_time,
                "overshoot": c.metrics.overshoot,
            }
            for c in rep.td
        ],
        "runs": [_run_dict(r) for r in rep.runs],
        "variants": [{"variant": r.variant, **_run_dict(r)} for r in rep.variants],
        "agreement": {variant: _agreement(rep, variant) for variant in ("same K_I", "same sigma")},
    }


def _agreement(rep: Reproduction, variant: str) -> dict[str, float | None]:
    """Largest deviation of a variant from the reference runs, as a fraction.

    Peaks compare relative to the reference peak; steady bands relative to the reference band
    or ``BAND_FLOOR``, whichever is larger. None if a run diverged.
    """
    peaks, bands = [], []
    for ref in rep.runs:
        other = rep.run(ref.surface, ref.controller, variant)
        if ref.metrics is None or other.metrics is None:
            return {"peak": None, "steady_state_band": None}
        peaks.append(abs(other.metrics.peak - ref.metrics.peak) / ref.metrics.peak)
        scale = max(ref.metrics.steady_state_band, BAND_FLOOR)
        bands.append(abs(other.metrics.steady_state_band - ref.metrics.steady_state_band) / scale)
    return {"peak": max(peaks), "steady_state_band": max(bands)}


def _n(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _per_controller(rep: Reproduction, surface: str, variant: str, field: str) -> str:
    values = []
    for kind in CONTROLLERS:
        run = rep.run(surface, kind, variant)
        if run.metrics is None:
            values.append("diverged")
        elif field == "peak":
            values.append(_n(run.metrics.peak, 2))
        else:
            values.append("±" + _n(run.metrics.steady_state_band, 3))
    return " / ".join(values) + " N"


def _band_pair(rep: Reproduction, surface: str, variant: str) -> str:
    ac, td = rep.run(surface, "AC", variant), rep.run(surface, "TD+AAC", variant)
    if ac.metrics is None or td.metrics is None:
        return "diverged"
    return f"±{ac.metrics.steady_state_band:.3f} → ±{td.metrics.steady_state_band:.3f} N"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100.0 * value:.2f} %"


def claims_table(rep: Reproduction) -> str:
    """Return the paper's claims beside ours as a Markdown table."""
    s = rep.settings
    slow = s["variants.dt"]
    head = (
        f"| Result | Paper | Ours, dt = {s['sim.dt'] * 1e3:g} ms, sigma = {s['controller.sigma']:g}"
        f" | dt = {slow * 1e3:g} ms, same K_I | dt = {slow * 1e3:g} ms, same sigma |"
    )
    rows = [head, "|---|---|---|---|---|"]
    reach = " / ".join(_n(c.metrics.reach_time, 2) for c in rep.td)
    expect = " / ".join(f"{c.expected_reach_time:.2f}" for c in rep.td)
    worst = max(c.metrics.overshoot for c in rep.td)
    r0s = " / ".join(f"{c.r0:g}" for c in rep.td)
    rows.append(
        f"| Fig. 5: TD reaches 99 % of {FIG5_STEP:g} N, r0 = {r0s} N/s² | "
        f"≈ 2√(10/r0) = {expect} s, no overshoot | {reach} s, overshoot ≤ {100 * worst:.3f} % "
        "| | |"
    )
    figures = {"plane": "Fig. 7", "slope": "Fig. 8", "sine": "Fig. 9"}
    for surface in SURFACES:
        cells = [_per_controller(rep, surface, v, "peak") for v in _VARIANTS]
        rows.append(
            f"| {surface.capitalize()}: peak force AC / AAC / TD+AAC | AAC above AC, TD+AAC "
            f"below AAC ({figures[surface]}) | " + " | ".join(cells) + " |"
        )
    cells = [_per_controller(rep, "plane", v, "band") for v in _VARIANTS]
    rows.append("| Plane: steady band AC / AAC / TD+AAC | not given | " + " | ".join(cells) + " |")
    for surface in ("slope", "sine"):
        paper = f"±{PAPER_BANDS[(surface, 'AC')]:g} → ±{PAPER_BANDS[(surface, 'TD+AAC')]:g} N"
        cells = [_band_pair(rep, surface, v) for v in _VARIANTS]
        rows.append(
            f"| {surface.capitalize()}: steady band AC → TD+AAC | {paper} | "
            + " | ".join(cells)
            + " |"
        )
    same_ki, same_sigma = _agreement(rep, "same K_I"), _agreement(rep, "same sigma")
    rows.append(
        "| Largest deviation from the reference runs: peak / steady band | | | "
        f"{_pct(same_ki['peak'])} / {_pct(same_ki['steady_state_band'])} | "
        f"{_pct(same_sigma['peak'])} / {_pct(same_sigma['steady_state_band'])} |"
    )
    return "\n".join(rows)


_VARIANTS = ("reference", "same K_I", "same sigma")


def runs_table(rep: Reproduction) -> str:
    """Return every reference run's metrics as a Markdown table."""
    window = rep.settings["sim.steady_window"]
    rows = [
        f"| Surface | Controller | Peak [N] | Overshoot [N] | Steady band, last {window:g} s "
        f"[N] | RMS error, last {window:g} s [N] | Settling time (2 %) [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in rep.runs:
        d = _run_dict(run)
        settle = d["settling_time_s"]
        rows.append(
            f"| {run.surface} | {run.controller} | {_n(d['peak_N'], 2)} | "
            f"{_n(d['overshoot_N'], 2)} | {_n(d['steady_state_band_N'], 3)} | "
            f"{_n(d['rms_N'], 3)} | "
            + ("never" if settle is None and d["diverged_at_s"] is None else _n(settle, 3))
            + " |"
        )
    return "\n".join(rows)


def _changed_settings(settings: Config) -> list[str]:
    shipped = load_settings()
    return [f"{k}={settings[k]!r}" for k in settings if settings[k] != shipped[k]]


def readme_block(rep: Reproduction, figure: str) -> str:
    """Return the README block (markers included) for these results.

    Args:
        rep: the reproduction.
        figure: path of the Fig. 9 PNG relative to the README, POSIX style.
    """
    changed = _changed_settings(rep.settings)
    settings_note = (
        "the shipped settings (`scenarios/paper.toml`)"
        if not changed
        else "the shipped settings changed by " + ", ".join(f"`--set {c}`" for c in changed)
    )
    sine = rep.run("sine", "TD+AAC", "same sigma").metrics
    sine_band = "diverged" if sine is None else f"±{sine.steady_state_band:.1f} N"
    slow_ms = rep.settings["variants.dt"] * 1e3
    sigma = rep.settings["controller.sigma"]
    dt_ms = rep.settings["sim.dt"] * 1e3
    same_ki = _agreement(rep, "same K_I")
    worst = None if same_ki["peak"] is None else max(same_ki.values())
    lines = [
        README_START,
        "## Reproducing the paper's simulation",
        "",
        "Generated by `fr5-admittance paper --update-readme README.md --figure "
        f"{figure}` with {settings_note}; a test keeps it current. The 1-D model, "
        "surfaces and stiffness follow the paper's Section V.A; the slope (0.01 m/s), the sine "
        "(0.01 m, 2 s) and the TD's r0 are not given in the paper and were chosen as documented "
        "in `scenarios/paper.toml`. Bands are max |F − F_d| over the last "
        f"{rep.settings['sim.steady_window']:g} s of each {rep.settings['sim.duration']:g} s run.",
        "",
        claims_table(rep),
        "",
        runs_table(rep),
        "",
        f"The paper's adaptation rate σ acts once per control tick, so it is an integral gain "
        f"K_I = σ/λ: at λ = {dt_ms:g} ms, σ = {sigma:g} means K_I = {sigma / (dt_ms * 1e-3):g} "
        "1/s, which gives the bands the paper reports. The paper does not state λ: at "
        f"λ = {slow_ms:g} ms the same σ = {sigma:g} gives only K_I = "
        f"{sigma / (slow_ms * 1e-3):g} 1/s and a sine band of {sine_band}, while keeping "
        f"K_I (σ = {sigma * slow_ms / dt_ms:g}) reproduces the {dt_ms:g} ms results within "
        f"{_pct(worst)} (peaks relative to ours at {dt_ms:g} ms; bands relative to ours, or "
        f"to {BAND_FLOOR:g} N where ours are smaller).",
        "",
        f"![Fig. 9 reproduced: force tracking on the sine surface]({figure})",
        README_END,
    ]
    return "\n".join(lines)


def update_readme(readme: str | Path, block: str) -> bool:
    """Replace the README's paper block (markers included) with ``block``; True if changed.

    Raises:
        ConfigError: the file is missing or lacks exactly one pair of markers.
    """
    return update_block(readme, README_BLOCK, block)


def readme_block_of(text: str) -> str:
    """Return the paper block (markers included) of a README's text, or '' if none."""
    return block_of(text, README_BLOCK)


def write_figures(rep: Reproduction, out: str | Path) -> dict[str, Path]:
    """Write Fig. 5 and Figs. 7-9 as PNG into ``out``; return name -> path."""
    from ..analysis.paper_plots import plot_force_tracking, plot_td_responses

    folder = Path(out)
    written = {
        "td": plot_td_responses(
            [(c.r0, c.t, c.value) for c in rep.td], FIG5_STEP, folder / FIGURE_FILES["td"]
        )
    }
    for surface in SURFACES:
        curves = {
            r.controller: (r.result.t, r.result.force) for r in rep.runs if r.surface == surface
        }
        written[surface] = plot_force_tracking(
            FIGURE_TITLES[surface],
            curves,
            rep.settings["setpoint.force"],
            folder / FIGURE_FILES[surface],
        )
    return written


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``paper`` sub-command."""
    parser = subparsers.add_parser(
        "paper",
        help="reproduce the paper's simulation (Figs. 5, 7-9) and its table",
        description=textwrap.fill(
            "Reproduce the paper's simulation: Fig. 5 (TD), then AC, AAC and TD+AAC on "
            "the plane, slope and sine surfaces (Figs. 7-9), plus the same runs at variants.dt "
            "with the same K_I and with the same sigma. --json prints one object: td[r0, "
            "reach_time_s, expected_reach_time_s, overshoot (fraction of the step)], runs and "
            "variants[surface, controller, dt_s, sigma, peak_N, overshoot_N, steady_state_band_N, "
            "rms_N (both over the final window), settling_time_s (2 percent band; null = never), "
            "rise_time_s, diverged_at_s], agreement[variant: largest peak / band deviation]."
        ),
        epilog="settings (defaults from the shipped paper.toml; change with --set KEY=VALUE):\n"
        + settings_schema().describe(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder for the PNGs")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--config", type=Path, help="settings TOML (default: shipped paper.toml)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one setting, e.g. --set controller.sigma=0.001 (repeatable)",
    )
    parser.add_argument(
        "--allow-unstable", action="store_true", help="run unstable settings to show divergence"
    )
    parser.add_argument(
        "--update-readme", type=Path, metavar="README", help="rewrite README's paper block"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="run a reproduction estimated longer than an hour (memory must still fit)",
    )
    parser.add_argument(
        "--figure",
        type=Path,
        default=Path("docs") / "paper-fig9.png",
        help="with --update-readme: where to write the README's Fig. 9 PNG",
    )
    parser.set_defaults(func=_main)


#: Bytes a 1-D run holds per tick: its result's eight arrays, kept for the figures.
RESULT_BYTES_PER_TICK = 8 * 8
#: Bytes the per-tick lists of the run in progress take per tick (four lists of floats).
LOOP_BYTES_PER_TICK = 4 * 32


def estimate_run(settings: Config) -> Estimate:
    """Return what a reproduction will cost: every run's ticks, time and memory."""
    duration = settings["sim.duration"]
    ticks = [round(duration / settings["sim.dt"])] * len(CONTROLLERS) * len(SURFACES)
    ticks += [round(duration / settings["variants.dt"])] * 2 * len(CONTROLLERS) * len(SURFACES)
    total = sum(ticks)
    memory = total * RESULT_BYTES_PER_TICK + max(ticks) * LOOP_BYTES_PER_TICK
    fine = min(settings["sim.dt"], settings["variants.dt"])
    cause = (
        f"sim.duration = {duration:g} s"
        if duration / fine > 1e6 and fine >= 1e-5
        else f"sim.duration = {duration:g} s at sim.dt = {settings['sim.dt']:g} s"
    )
    return Estimate("paper", total, total * PAPER_TICK_SECONDS, 0, memory, cause)


def _main(args: argparse.Namespace) -> int:
    started = time.perf_counter()
    settings = load_settings(args.config, tuple(args.overrides))
    check_estimate(estimate_run(settings), args.force)
    check_folder(args.out)
    if args.update_readme is not None:
        check_file(args.update_readme, "--update-readme")
        check_file(args.figure, "--figure", ".png")

    def progress(line: str) -> None:
        print(line, file=sys.stderr)

    rep = reproduce(settings, allow_unstable=args.allow_unstable, progress=progress)
    figures = write_figures(rep, args.out)
    for path in figures.values():
        progress(f"paper: wrote {path}")
    if args.update_readme is not None:
        from ..analysis.paper_plots import plot_force_tracking

        sine = plot_force_tracking(
            FIGURE_TITLES["sine"],
            {r.controller: (r.result.t, r.result.force) for r in rep.runs if r.surface == "sine"},
            settings["setpoint.force"],
            args.figure,
        )
        relative = Path(os.path.relpath(sine.resolve(), args.update_readme.resolve().parent))
        changed = update_readme(args.update_readme, readme_block(rep, relative.as_posix()))
        progress(f"paper: {'updated' if changed else 'unchanged'} {args.update_readme}")
    progress(f"paper: done in {time.perf_counter() - started:.1f} s")
    if args.json:
        print(json.dumps(to_json(rep), allow_nan=False))
    else:
        print(claims_table(rep))
        print()
        print(runs_table(rep))
    return 0
