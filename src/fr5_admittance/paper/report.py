"""The paper's reproduction, reported: its JSON table, the claims checked, the README block.

Everything here reads a finished :class:`~.runs.Reproduction`: :func:`to_json` (the
``--json`` output), :func:`paper_claims` (the paper's claims against ours, one by one),
:func:`claims_table` and :func:`runs_table` (Markdown), :func:`readme_block` (the README's
generated block) and :func:`write_figures` (Fig. 5 and Figs. 7-9).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._readme import block_of, markers, update_block
from .loop import CONTROLLERS, SURFACES
from .runs import FIG5_STEP, Reproduction, RunSummary
from .settings import load_settings

__all__ = [
    "AGREEMENT_TOLERANCE",
    "BAND_FLOOR",
    "BAND_TOLERANCE",
    "FIGURE_FILES",
    "FIGURE_TITLES",
    "PAPER_BANDS",
    "README_BLOCK",
    "README_END",
    "README_START",
    "claims_table",
    "paper_claims",
    "readme_block",
    "readme_block_of",
    "runs_table",
    "to_json",
    "update_readme",
    "write_figures",
]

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

#: The README block the reproduction owns.
README_BLOCK = "paper"
README_START, README_END = markers(README_BLOCK)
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


#: A Fig. 5 reach time meets the paper's 2*sqrt(step/r0) within this fraction.
REACH_TOLERANCE = 0.10
#: "No overshoot" (Fig. 5): at most this fraction of the step.
OVERSHOOT_TOLERANCE = 1e-3
#: An AC steady band meets the paper's value within this fraction (the paper reads its
#: bands off plots, to one or two digits); a TD+AAC band meets it if it is no wider.
BAND_TOLERANCE = 0.10


def paper_claims(rep: Reproduction) -> list[dict[str, Any]]:
    """Check the paper's Section III/V.A claims against a reproduction.

    Returns:
        One ``{"claim", "paper", "ours", "met"}`` dict per claim.
    """
    claims: list[dict[str, Any]] = []

    def claim(text: str, paper: str, ours: str, met: bool) -> None:
        claims.append({"claim": text, "paper": paper, "ours": ours, "met": bool(met)})

    for curve in rep.td:
        reach = curve.metrics.reach_time
        ok = (
            reach is not None
            and abs(reach - curve.expected_reach_time)
            <= REACH_TOLERANCE * curve.expected_reach_time
            and curve.metrics.overshoot <= OVERSHOOT_TOLERANCE
        )
        ours = "never" if reach is None else f"{reach:.2f} s"
        claim(
            f"Fig. 5: TD r0 = {curve.r0:g} reaches the step without overshoot",
            f"{curve.expected_reach_time:.2f} s",
            f"{ours}, overshoot {100 * curve.metrics.overshoot:.3f} %",
            ok,
        )
    for surface in SURFACES:
        runs = {k: rep.run(surface, k).metrics for k in ("AC", "AAC", "TD+AAC")}
        if any(m is None for m in runs.values()):
            claim(f"{surface}: peaks AAC > AC, TD+AAC < AAC", "yes", "diverged", False)
            continue
        ac, aac, td = (runs[k].peak for k in ("AC", "AAC", "TD+AAC"))
        claim(
            f"{surface}: peak AAC above AC, TD+AAC below AAC",
            "yes",
            f"{ac:.2f} / {aac:.2f} / {td:.2f} N",
            aac > ac and td < aac,
        )
    for surface in ("slope", "sine"):
        for kind in ("AC", "TD+AAC"):
            paper = PAPER_BANDS[(surface, kind)]
            metrics = rep.run(surface, kind).metrics
            if metrics is None:
                claim(f"{surface}: {kind} steady band", f"±{paper:g} N", "diverged", False)
                continue
            band = metrics.steady_state_band
            met = band <= paper if kind == "TD+AAC" else abs(band - paper) <= BAND_TOLERANCE * paper
            claim(f"{surface}: {kind} steady band", f"±{paper:g} N", f"±{band:.3f} N", met)
    return claims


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
    or ``BAND_FLOOR``, whichever is larger. None if a run diverged or never pressed.
    """
    peaks, bands = [], []
    for ref in rep.runs:
        other = rep.run(ref.surface, ref.controller, variant)
        if ref.metrics is None or other.metrics is None or ref.metrics.peak <= 0.0:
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


def _changed_settings(settings) -> list[str]:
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
