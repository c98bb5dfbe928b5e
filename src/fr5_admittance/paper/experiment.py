"""The paper's polishing experiment (Section V.B) beside ours, with its source of error named.

The paper reports steady errors of AC 1.2 N, AAC 0.3 N and TD+AAC 0.2 N on the FR5. The
shipped ``fr5-experiment`` gives every controller the same sensor-noise band, so this module
runs the experiment with the part's registration error as the paper's likely source of error
(``fr5-experiment-tilted``: the real part tilted 2° along the passes), once more with a tilt
large enough to lift AC's band to the paper's 1.2 N, and once with an admittance stiffness k
(a controller setting the paper does not state for its experiment) that makes AC hold 1.2 N,
and sets the three controllers' steady errors beside the paper's.

The error measure is the one the paper's simulation numbers are (``±1.2 N`` and so on): the
band max |F − F_d| of the measured force over the final ``sim.steady_window`` of the pressing
phases; the RMS error over the same window is given beside it. The paper does not define the
experiment's measure.

:func:`mechanism` computes, from a scenario's settings, what the continuous-time admittance
loop says a tilt or a waviness needs to produce the paper's numbers (the README paragraph's
figures); :func:`run_cases` runs the cases; :func:`readme_block` writes the README's block.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .._readme import block_of, markers, update_block

__all__ = [
    "CONTROLLERS",
    "PAPER_PEAKS",
    "PAPER_STEADY_ERRORS",
    "README_BLOCK",
    "Case",
    "cases",
    "mechanism",
    "ordered_like_paper",
    "readme_block",
    "readme_block_of",
    "run_cases",
    "stiffness_for_paper_ac",
    "to_json",
    "update_readme",
]

#: The experiment's steady errors as the paper reports them (Section V.B) [N].
PAPER_STEADY_ERRORS = {"AC": 1.2, "AAC": 0.3, "TD+AAC": 0.2}
#: Its peak forces at first contact (Section V.B) [N].
PAPER_PEAKS = {"AAC": 15.8, "TD+AAC": 12.0}
#: The paper's controllers, in its order.
CONTROLLERS = ("AC", "AAC", "TD+AAC")
#: The README block this module owns.
README_BLOCK = "paper-experiment"
#: A case orders and scales as the paper's when each step AC -> AAC -> TD+AAC improves the band
#: by at least this fraction of the paper's improvement (see :func:`ordered_like_paper`).
RATIO_FRACTION = 0.5


@dataclass(frozen=True)
class Case:
    """One experiment run set: a scenario with a named assumption.

    Attributes:
        assumption: the assumed source of error (or setting), as the README names it.
        scenario: the shipped scenario.
        overrides: settings changed from the scenario (``--set`` style).
        plausible: whether it is a plausible source of error of the paper's set-up; only
            these count for the verdict "reproduced".
    """

    assumption: str
    scenario: str
    overrides: Mapping[str, Any]
    plausible: bool


def stiffness_for_paper_ac(settings: Mapping[str, Any]) -> float:
    """The admittance stiffness k [N/m] at which AC holds the paper's 1.2 N on a flat part.

    With the path planned on the surface, the tool presses in by F/k_e; an admittance with
    stiffness k then settles at ``k e = F - F_d`` with ``e = -F/k_e``, i.e. a steady error
    ``F_d k / (k_e + k)``; solved for the paper's AC error E: ``k = E k_e / (F_d - E)``.
    """
    error = PAPER_STEADY_ERRORS["AC"]
    return error * settings["env.stiffness"] / (settings["setpoint.force"] - error)


@functools.cache
def cases() -> tuple[Case, ...]:
    """The cases, in the README's order (the last one's k from the shipped experiment)."""
    from ..runs import load_scenario

    k = stiffness_for_paper_ac(load_scenario("fr5-experiment"))
    return (
        Case("none (sensor noise, servo lag, friction only)", "fr5-experiment", {}, True),
        Case(
            "part tilted 2° along the passes (registration error)",
            "fr5-experiment-tilted",
            {},
            True,
        ),
        Case(
            "part tilted 15° along the passes (not plausible: the tilt at which AC's band "
            "reaches the paper's 1.2 N)",
            "fr5-experiment-tilted",
            {"surface.tilt": math.radians(15.0)},
            False,
        ),
        Case(
            f"admittance stiffness k = {k:.0f} N/m (not a source of error: a controller "
            "setting the paper does not state for its experiment; the k at which AC holds "
            f"{PAPER_STEADY_ERRORS['AC']:g} N on the flat part)",
            "fr5-experiment",
            {"controller.k": k},
            False,
        ),
    )


def _ratio(s: complex, m: float, b: float, k_e: float, k_i: float) -> float:
    """|AAC / AC| force error for a surface motion at ``s`` (continuous loop, ideal servo)."""
    return abs(s * (m * s * s + b * s + k_e)) / abs(m * s**3 + b * s * s + k_e * s + k_e * k_i)


def mechanism(settings: Mapping[str, Any]) -> dict[str, float]:
    """What the admittance loop says a tilt or a waviness needs for the paper's numbers.

    With the part tilted by θ along a pass at feed v, the surface moves along the tool axis
    at v·tanθ, and a pure admittance (``m e'' + b e' = F − F_d``) holds a force error b·v·tanθ.
    The AAC adds ``K_I ∫(F_d − F)`` (``K_I = sigma/dt``), which removes a persistent error as
    ``exp(−K_I t)``: cutting AC's error to AAC's takes ``ln(E_AC/E_AAC)/K_I`` seconds, during
    which the surface rises ``E_AC/b`` per second. A waviness of frequency ω gives AAC / AC
    = |s(m s² + b s + k_e)| / |m s³ + b s² + k_e s + k_e K_I| at s = jω.

    Args:
        settings: a whole-arm scenario's settings (controller, feed, pass, stiffness, tilt).

    Returns:
        ``b_v_N`` (b·v, the AC error per unit slope), ``tilt_deg`` and ``tilt_error_N`` (the
        scenario's tilt and AC's steady error there), ``tilt_for_paper_deg`` (the tilt giving
        AC's steady error 1.2 N), ``k_i`` [1/s], ``adapt_time_s`` and ``adapt_rise_m`` (the
        time and surface rise for AAC to cut 1.2 N to 0.3 N), ``pass_time_s``, ``zeta`` (the
        admittance's damping ratio on the contact), ``wave_length_m`` and ``wave_amplitude_m``
        (the longest waviness for which AAC's error is 0.3/1.2 of AC's, and its amplitude for
        AC's 1.2 N), and ``k_i_1ms``, ``adapt_time_1ms_s``, ``adapt_rise_1ms_m`` (the same with
        sigma read per 1 ms tick).
    """
    m, b = settings["controller.m"], settings["controller.b"]
    dt, sigma = settings["sim.dt"], settings["controller.sigma"]
    k_i = settings["controller.ki"] or sigma / dt
    k_e, feed = settings["env.stiffness"], settings["path.feed"]
    tilt = settings["surface.tilt"]
    e_ac, e_aac = PAPER_STEADY_ERRORS["AC"], PAPER_STEADY_ERRORS["AAC"]
    target = e_aac / e_ac
    # the ratio rises from 0 with omega; bisect (in log omega) below the contact resonance
    lo, hi = 1e-9, math.sqrt(k_e / m)
    if _ratio(1j * hi, m, b, k_e, k_i) < target:
        raise ValueError("AAC / AC never reaches the paper's ratio below the resonance")
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        if _ratio(1j * mid, m, b, k_e, k_i) < target:
            lo = mid
        else:
            hi = mid
    omega = math.sqrt(lo * hi)
    s = 1j * omega
    gain_ac = abs(k_e * s * (m * s + b) / (m * s * s + b * s + k_e))  # [N per m of surface]
    adapt = math.log(e_ac / e_aac) / k_i
    k_i_1ms = sigma / 1e-3
    return {
        "b_v_N": b * feed,
        "tilt_deg": math.degrees(tilt),
        "tilt_error_N": b * feed * abs(math.tan(tilt)),
        "tilt_for_paper_deg": math.degrees(math.atan(e_ac / (b * feed))),
        "k_i": k_i,
        "adapt_time_s": adapt,
        "adapt_rise_m": e_ac / b * adapt,
        "pass_time_s": settings["path.length"] / feed,
        "zeta": b / (2.0 * math.sqrt(m * k_e)),
        "wave_length_m": 2.0 * math.pi * feed / omega,
        "wave_amplitude_m": e_ac / gain_ac,
        "k_i_1ms": k_i_1ms,
        "adapt_time_1ms_s": math.log(e_ac / e_aac) / k_i_1ms,
        "adapt_rise_1ms_m": e_ac / b * math.log(e_ac / e_aac) / k_i_1ms,
    }


Runner = Callable[[str, str, Mapping[str, Any]], dict[str, Any]]


def _default_run(plant: str | None) -> Runner:
    from ..runs import run_scenario

    def run(scenario: str, controller: str, overrides: Mapping[str, Any]) -> dict[str, Any]:
        return run_scenario(scenario, controller, plant, dict(overrides) or None)

    return run


def run_cases(
    plant: str | None = None,
    say: Callable[[str], None] | None = None,
    run: Runner | None = None,
) -> list[dict[str, Any]]:
    """Run every case with every controller; return ``[{case, controller, summary}, ...]``.

    Args:
        plant: ``plant.kind`` (the scenarios' own, the kinematic plant, by default).
        say: called with one line per finished run.
        run: ``run(scenario, controller, overrides) -> summary`` (``run_scenario`` by default).
    """
    run = run or _default_run(plant)
    results = []
    for case in cases():
        for controller in CONTROLLERS:
            summary = run(case.scenario, controller, case.overrides)
            results.append({"case": case, "controller": controller, "summary": summary})
            if say is not None:
                say(f"experiment: {case.scenario} {controller}: {summary['status']}")
    return results


def _summary(results: list[dict[str, Any]], case: Case, controller: str) -> dict[str, Any]:
    for r in results:
        if r["case"] == case and r["controller"] == controller:
            return r["summary"]
    raise KeyError((case.assumption, controller))


def _bands(results: list[dict[str, Any]], case: Case) -> dict[str, float | None]:
    return {c: _summary(results, case, c)["steady_state_band_N"] for c in CONTROLLERS}


def ordered_like_paper(bands: Mapping[str, float | None]) -> bool:
    """True if the bands fall AC > AAC > TD+AAC with each step at least half the paper's.

    A step "scales" when ours improves by at least :data:`RATIO_FRACTION` of the paper's
    improvement: ``ours - 1 >= RATIO_FRACTION * (paper - 1)`` for the ratios AC/AAC (paper 4)
    and AAC/TD+AAC (paper 1.5).
    """
    values = [bands[c] for c in CONTROLLERS]
    if any(v is None or v <= 0.0 for v in values):
        return False
    paper = [PAPER_STEADY_ERRORS[c] for c in CONTROLLERS]
    for i in range(len(values) - 1):
        ours, theirs = values[i] / values[i + 1], paper[i] / paper[i + 1]
        if ours - 1.0 < RATIO_FRACTION * (theirs - 1.0):
            return False
    return True


def _cell(summary: dict[str, Any]) -> str:
    band, rms = summary["steady_state_band_N"], summary["rms_N"]
    if band is None or rms is None:
        return f"{summary['status']}"
    return f"±{band:.3f} / {rms:.3f} N"


def table(results: list[dict[str, Any]]) -> str:
    """Return the paper's experiment row and one row per case, in Markdown."""
    window = _summary(results, cases()[0], "AC")["steady_window_s"]
    rows = [
        f"| Experiment (Section V.B): steady error, band / RMS of the measured force, last "
        f"{window:g} s | AC | AAC | TD+AAC | peak AAC → TD+AAC | ordered and scaled as the "
        "paper's |",
        "|---|---|---|---|---|---|",
        "| Paper | "
        + " | ".join(f"{PAPER_STEADY_ERRORS[c]:g} N" for c in CONTROLLERS)
        + f" | {PAPER_PEAKS['AAC']:g} → {PAPER_PEAKS['TD+AAC']:g} N | |",
    ]
    for case in cases():
        cells = [_cell(_summary(results, case, c)) for c in CONTROLLERS]
        peaks = [_summary(results, case, c)["peak_N"] for c in ("AAC", "TD+AAC")]
        peak = "n/a" if None in peaks else f"{peaks[0]:.1f} → {peaks[1]:.1f} N"
        ordered = "yes" if ordered_like_paper(_bands(results, case)) else "no"
        rows.append(
            f"| experiment, assumption: {case.assumption} (`{case.scenario}`"
            + "".join(f", `{k}={v:.4g}`" for k, v in case.overrides.items())
            + f") | {' | '.join(cells)} | {peak} | {ordered} |"
        )
    return "\n".join(rows)


def _n(value: float | None, fmt: str) -> str:
    return "n/a" if value is None else format(value, fmt)


def readme_block(results: list[dict[str, Any]], settings: Mapping[str, Any]) -> str:
    """Return the README block (markers included).

    Args:
        results: :func:`run_cases` on the kinematic plant.
        settings: the settings of ``fr5-experiment-tilted`` (for :func:`mechanism`).
    """
    start, end = markers(README_BLOCK)
    mech = mechanism(settings)
    none, tilted, steep, stiff = cases()
    b0, b2, b15 = _bands(results, none), _bands(results, tilted), _bands(results, steep)
    e_ac, e_aac, e_td = (PAPER_STEADY_ERRORS[c] for c in CONTROLLERS)
    steep_deg = math.degrees(steep.overrides["surface.tilt"])
    stiff_k = stiff.overrides["controller.k"]
    depth_mm = settings["setpoint.force"] / settings["env.stiffness"] * 1e3
    stiff_ac, stiff_aac, stiff_td = (_summary(results, stiff, c) for c in CONTROLLERS)
    gaps = [
        abs(b["AAC"] - b["TD+AAC"])
        for b in (_bands(results, c) for c in cases())
        if b["AAC"] is not None and b["TD+AAC"] is not None
    ]
    td_gap = max(gaps) if gaps else None
    reproduces = any(ordered_like_paper(_bands(results, c)) for c in cases() if c.plausible)
    verdict = (
        "**Reproduced** under a plausible assumption (see the table)."
        if reproduces
        else "**Not reproduced, and no plausible tilt, waviness, pad or payload setting does it:**"
    )
    reverses = (
        f", longer than a {mech['pass_time_s']:.0f} s pass (the raster reverses the slope "
        "before the integral catches up)"
        if mech["adapt_time_s"] > mech["pass_time_s"]
        else ""
    )
    peaks_hold = all(
        _summary(results, c, "AAC")["peak_N"] is not None
        and _summary(results, c, "TD+AAC")["peak_N"] is not None
        and _summary(results, c, "AAC")["peak_N"] > _summary(results, c, "TD+AAC")["peak_N"]
        for c in cases()
    )
    peaks = (
        "Its peaks (AAC above TD+AAC) do reproduce in every row."
        if peaks_hold
        else "Its peaks (AAC above TD+AAC) do not reproduce in every row."
    )
    lines = [
        start,
        "### The polishing experiment (Section V.B)",
        "",
        "Generated by `fr5-admittance experiment --update-readme README.md` (kinematic plant; "
        "`--plant mujoco` runs the same cases on the dynamic arm); a test keeps it current. "
        "The paper does not define the experiment's steady error; its simulation's errors are "
        "bands, so the first figure is the band max |F − F_d| of the measured force over the "
        "last seconds of the pressing phases, the second the RMS error there.",
        "",
        table(results),
        "",
        f"{verdict} a tilt θ of the real part along the passes moves the surface along the "
        f"tool axis at v·tanθ, and a pure admittance (k = 0) holds a force error b·v·tanθ "
        f"= {mech['b_v_N']:.3g} N × tanθ against it. At {mech['tilt_deg']:.3g}° that is "
        f"{mech['tilt_error_N']:.3f} N, under the sensor-noise band every controller has "
        f"without any error (±{_n(b0['AC'], '.3f')} N, above the paper's {e_aac:g} and "
        f"{e_td:g} N already); AC's steady {e_ac:g} N would need "
        f"θ = {mech['tilt_for_paper_deg']:.0f}°. At {steep_deg:g}° AC's band reaches "
        f"±{_n(b15['AC'], '.3f')} N, mostly the ringing of the lightly damped admittance "
        f"(ζ = {mech['zeta']:.2f} on the {settings['env.stiffness']:g} N/m pad) when the pass "
        f"starts, but AAC's is ±{_n(b15['AAC'], '.3f')} N: the paper's σ at the FR5's "
        f"{settings['sim.dt'] * 1e3:g} ms is an integral gain K_I = σ/λ = "
        f"{mech['k_i']:.3g} 1/s, and cutting {e_ac:g} N to {e_aac:g} N takes "
        f"ln({e_ac:g}/{e_aac:g}) / K_I = {mech['adapt_time_s']:.1f} s of a persistent "
        f"error{reverses}, while the surface climbs {e_ac:g} N / b × "
        f"{mech['adapt_time_s']:.1f} s = {mech['adapt_rise_m'] * 100:.0f} cm: no "
        f"registration error. Read per 1 ms tick (K_I = {mech['k_i_1ms']:.3g} 1/s) it would "
        f"still be {mech['adapt_rise_1ms_m'] * 1e3:.0f} mm. A waviness gives AC any band "
        f"(about b·A·2πv/L), but AAC's error is {e_aac:g}/{e_ac:g} of AC's only for "
        f"wavelengths above {mech['wave_length_m']:.1f} m at this feed, and there AC's "
        f"{e_ac:g} N needs an amplitude of {mech['wave_amplitude_m'] * 100:.0f} cm. The pad's "
        "compliance (k_e) and the tool's payload (compensated; a constant remainder at a "
        "constant tool orientation) do not enter b·v·tanθ, and a k = 0 admittance drives a "
        "constant offset out of the measured force. The TD shapes only the set-point step, so "
        f"TD+AAC's steady error is AAC's to within {_n(td_gap, '.3f')} N in every row "
        f"({mech['tilt_deg']:.3g}° tilt: ±{_n(b2['AAC'], '.3f')} and "
        f"±{_n(b2['TD+AAC'], '.3f')} N); the paper's "
        f"{e_aac:g} → {e_td:g} N cannot come from the TD's steady state. What does give "
        f"AC's {e_ac:g} N and AAC's cut without moving the part is a stiffness in the "
        "admittance, which the paper states (k = 0) for its simulation only: at "
        f"k = {stiff_k:.0f} N/m the pad's compression F_d/k_e = {depth_mm:.1f} mm stays a "
        f"force error F_d·k/(k_e + k) = {e_ac:g} N under AC ({_cell(stiff_ac)}), which the "
        f"AAC's integral removes over the run ({_cell(stiff_aac)}); TD+AAC again equals "
        f"AAC ({_cell(stiff_td)}). {peaks}",
        end,
    ]
    return "\n".join(lines)


def readme_block_of(text: str) -> str:
    """Return the experiment block (markers included) of a README's text, or '' if none."""
    return block_of(text, README_BLOCK)


def update_readme(readme: Any, block: str) -> bool:
    """Replace the README's experiment block with ``block``; True if changed."""
    return update_block(readme, README_BLOCK, block)


def to_json(results: list[dict[str, Any]], settings: Mapping[str, Any]) -> dict[str, Any]:
    """Return the ``--json`` object: the paper's numbers, each case's runs, the mechanism."""
    cases = []
    for case in cases():
        runs = {c: _summary(results, case, c) for c in CONTROLLERS}
        cases.append(
            {
                "assumption": case.assumption,
                "scenario": case.scenario,
                "overrides": dict(case.overrides),
                "plausible": case.plausible,
                "ordered_like_paper": ordered_like_paper(_bands(results, case)),
                "runs": {
                    c: {
                        k: runs[c][k]
                        for k in ("status", "peak_N", "steady_state_band_N", "rms_N", "plant")
                    }
                    for c in CONTROLLERS
                },
            }
        )
    return {
        "paper": {"steady_error_N": PAPER_STEADY_ERRORS, "peak_N": PAPER_PEAKS},
        "cases": cases,
        "mechanism": mechanism(settings),
    }
