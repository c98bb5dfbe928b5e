"""The 1-D batch engine equals the scalar loop (``paper.loop.simulate``) run by run, and a 1-D
row equals the run of ``fr5-admittance paper``."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_admittance.config import scenario_path
from fr5_admittance.control import stability
from fr5_admittance.errors import Fr5AdmittanceError, InvalidParameter, UnstableSettings
from fr5_admittance.paper.settings import PAPER_SCHEMA
from fr5_admittance.sweep.batch1d import (
    batch_rows,
    batch_run,
    loop_is_stable,
    paper_case,
    scalar_row,
    scalar_run,
)

BASE = dict(PAPER_SCHEMA.load(scenario_path("paper")))
RTOL = 1e-9
KINDS = ["AC", "AAC", "TD+AC", "TD+AAC"]


def _random_settings(rng: np.random.Generator) -> tuple[dict, str, str]:
    """One random 1-D run over every feature of the loop the batch engine steps."""
    s = dict(BASE)
    s["controller.m"] = float(rng.choice([1.0, 2.0]))
    s["sim.dt"] = float(rng.choice([1e-4, 1e-3, 2e-3, 5e-3]))
    s["sim.duration"] = float(rng.choice([0.5, 1.0, 1.5]))
    s["sim.steady_window"] = 0.2
    stiff = rng.random() < 0.3  # stiff contact at a slow rate: the sampled loop runs away
    if stiff:
        s["sim.dt"] = 5e-3
    bound = s["sim.dt"] * s["controller.b"] / s["controller.m"]  # Routh: sigma < dt b / m
    if rng.random() < 0.2:  # the rate-invariant gain instead of sigma
        s["controller.ki"] = float(rng.uniform(0.01, 0.95)) * bound / s["sim.dt"]
    else:
        s["controller.sigma"] = float(rng.uniform(0.01, 0.95)) * bound
    s["env.stiffness"] = float(10 ** rng.uniform(5, 6.5) if stiff else 10 ** rng.uniform(3, 6.3))
    s["env.stiffness_amplitude"] = float(rng.choice([0.0, 200.0]))
    s["env.stiffness_period"] = float(rng.choice([8.0, 0.7]))
    s["env.damping"] = float(rng.choice([0.0, 0.0, 20.0]))
    s["servo.delay_ticks"] = int(rng.integers(0, 5))
    if rng.random() < 0.4:
        s["servo.kind"], s["servo.tau"] = "lag", float(rng.choice([0.002, 0.01]))
    else:  # an ideal servo ignores its tau
        s["servo.kind"], s["servo.tau"] = "ideal", float(rng.choice([0.0, 0.01]))
    s["sim.initial_gap"] = float(rng.choice([0.0, 0.001]))
    s["controller.k"] = float(rng.choice([0.0, 0.0, 100.0]))
    if rng.random() < 0.3:
        s["td.r0_unit"], s["td.r0"] = "per_sample", float(rng.choice([0.01, 0.05]))
    else:
        s["td.r0"] = float(rng.choice([500.0, 2000.0]))
    s["td.h0"] = float(rng.choice([0.0, 0.0, 0.01]))
    s["setpoint.force"] = float(rng.choice([10.0, 50.0]))
    s["surface.slope_rate"] = float(rng.choice([0.01, -0.02]))
    s["surface.sine_amplitude"] = float(rng.choice([0.01, 0.002]))
    s["surface.sine_period"] = float(rng.choice([2.0, 0.3]))
    return s, str(rng.choice(KINDS)), str(rng.choice(["plane", "slope", "sine"]))


def _random_cases(count: int, seed: int):
    """Random runs over every feature of the loop; some diverge (13 of the 100 of seed 2026)."""
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < count:
        s, kind, surface = _random_settings(rng)
        try:
            cases.append(paper_case(s, kind, surface, allow_unstable=True))
        except Fr5AdmittanceError:
            continue
    return cases


def _close(got, want, what):
    if want is None or got is None:
        assert got is None and want is None, what
        return
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, what
    scale = np.maximum(np.abs(want), 1e-12)
    assert np.all(np.abs(got - want) <= RTOL * scale), what


METRICS = ("peak", "overshoot", "band", "rms", "settling", "rise", "diverged_at")
TRUE_METRICS = ("peak_true", "overshoot_true", "band_true", "rms_true")


def test_the_batch_engine_equals_the_scalar_loop_on_100_random_runs():
    cases = _random_cases(100, seed=2026)
    want = [scalar_run(c) for c in cases]
    got = batch_run(cases, record=True)
    diverged = sum(w.diverged_at is not None for w in want)
    assert 10 <= diverged <= 60  # both kinds of run are in the test
    assert all(c.arrays for c in cases)  # every run went through the arrays
    assert len({c.dt for c in cases}) == 4 and {c.kind for c in cases} == set(KINDS)
    assert {c.ideal for c in cases} == {True, False} and {c.damping for c in cases} == {0, 20}
    exact = 0
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        what = f"run {i}: {cases[i]}"
        assert g.ticks == w.ticks, what  # stopped at the same tick
        assert (g.diverged_at is None) == (w.diverged_at is None), what
        for name in ("force", "measured", "setpoint", "e", "x"):
            _close(getattr(g, name), getattr(w, name), f"{what}: {name}")
        for name in METRICS + TRUE_METRICS:
            _close(getattr(g, name), getattr(w, name), f"{what}: {name}")
        exact += all(np.array_equal(getattr(g, n), getattr(w, n)) for n in ("force", "e", "x"))
    assert exact == len(cases)  # in practice to the last bit


def test_batch_rows_equal_scalar_rows_but_for_the_timing():
    cases = _random_cases(12, seed=5)
    scalar = [scalar_row(c) for c in cases]
    batch = batch_rows(cases)  # groups this small run on the scalar loop: the same rows
    arrays = [dict(zip(r, r.values(), strict=True)) for r in batch_rows(cases * 12)[:12]]
    for s, b, a in zip(scalar, batch, arrays, strict=True):
        for key in s:
            if key == "ticks_per_s":
                continue
            for other in (b, a):
                if isinstance(s[key], float):
                    assert other[key] == pytest.approx(s[key], rel=RTOL, abs=1e-12), key
                else:
                    assert other[key] == s[key], key
    assert {r["status"] for r in scalar} == {"completed", "diverged"}
    assert all(r["peak_true_N"] == r["peak_N"] for r in scalar)  # exact readings


@pytest.mark.slow  # 16 runs on arrays one by one: the 100-run test covers the arrays
def test_chunks_of_one_period_and_mixed_chunks_agree():
    cases = _random_cases(16, seed=9)
    together = batch_run(cases, scalar_below=0)  # on arrays, however small the groups
    alone = [batch_run([c], scalar_below=0)[0] for c in cases]
    scalar = batch_run(cases)  # groups of one or two: the scalar loop
    for a, t, s in zip(alone, together, scalar, strict=True):
        for other in (t, s):
            assert a.ticks == other.ticks and a.peak == other.peak and a.band == other.band
            assert a.settling == other.settling and a.rise == other.rise
            assert (a.rms is None and other.rms is None) or a.rms == pytest.approx(
                other.rms, rel=1e-12
            )


def test_runs_with_a_sensor_model_or_another_controller_run_on_the_scalar_loop():
    from fr5_admittance import register_controller
    from fr5_admittance.control import AdmittanceController
    from fr5_admittance.control.registry import CONTROLLERS

    noisy = dict(BASE, **{"sim.duration": 0.3, "sim.steady_window": 0.1})
    noisy.update({"sensor.noise_std": 0.5, "sensor.cutoff_hz": 50.0, "sim.seed": 3})
    case = paper_case(noisy, "AAC", "sine", allow_unstable=True)
    assert not case.arrays
    other = dict(noisy, **{"sim.seed": 4})
    cases = [case] * 13 + [paper_case(other, "AAC", "sine", allow_unstable=True)]
    results = batch_run(cases)
    want = scalar_run(case)
    assert results[0].peak == want.peak and results[0].rms == want.rms
    assert results[0].peak != results[-1].peak  # another seed, other noise
    assert results[0].peak_true != results[0].peak  # the controller read the noisy force

    class Stiff(AdmittanceController):
        name = "STIFF"

    register_controller(
        "STIFF", lambda s, dt: Stiff(s["controller.m"], s["controller.b"], dt, 10.0)
    )
    try:
        plain = dict(BASE, **{"sim.duration": 0.3, "sim.steady_window": 0.1})
        custom = paper_case(plain, "STIFF", "plane")  # no stability check registered
        assert not custom.arrays
        got = batch_run([custom] * 12)[0]
        assert got.peak == scalar_run(custom).peak
    finally:
        CONTROLLERS.unregister("STIFF")


def test_the_stability_verdict_equals_the_spectral_radius():
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(300):
        m, b = float(rng.uniform(0.5, 5)), float(rng.uniform(20, 200))
        dt = float(10 ** rng.uniform(-4, -1.5))
        sigma = float(rng.choice([0.0, rng.uniform(0, 1.2) * dt * b / m]))
        k_lo = float(10 ** rng.uniform(2, 5))
        k_hi = k_lo * float(rng.uniform(1, 3))
        k = float(rng.choice([0.0, 50.0]))
        radius = stability._radii(m, b, dt, sigma, np.linspace(k_lo, k_hi, 201), k).max()
        if abs(radius - 1.0) < 1e-9:
            continue  # on the bound to rounding: either answer is right
        assert loop_is_stable(m, b, dt, sigma, k_lo, k_hi, k) == (radius < 1.0)
        checked += 1
    assert checked > 250


def test_cases_refuse_what_the_paper_command_refuses():
    # sigma beyond the Routh bound: the stability check first (as `paper`), then the controller
    with pytest.raises(UnstableSettings, match="controller.sigma"):
        paper_case(dict(BASE, **{"controller.sigma": 0.5}), "AAC", "plane")
    with pytest.raises(InvalidParameter, match="controller.sigma"):
        paper_case(dict(BASE, **{"controller.sigma": 0.5}), "AAC", "plane", allow_unstable=True)
    with pytest.raises(InvalidParameter, match="sim.steady_window"):
        paper_case(dict(BASE, **{"sim.steady_window": 30.0}), "AAC", "plane")
    with pytest.raises(InvalidParameter, match="servo.tau"):
        paper_case(dict(BASE, **{"servo.kind": "lag"}), "AC", "plane")
    with pytest.raises(InvalidParameter, match="surface.sine_period"):
        paper_case(
            dict(BASE, **{"sim.dt": 0.02, "surface.sine_period": 0.03}),
            "AC",
            "sine",
            allow_unstable=True,
        )
    paper_case(  # a period the plane does not care about
        dict(BASE, **{"sim.dt": 0.002, "surface.sine_period": 0.003}), "AC", "plane"
    )
    unstable = dict(BASE, **{"sim.dt": 0.02, "controller.sigma": 0.1})
    with pytest.raises(UnstableSettings, match="allow_unstable = true") as caught:
        paper_case(unstable, "AAC", "plane", changed=("sim.dt",))
    assert "sim.dt" in str(caught.value)  # the message names the setting at fault
    assert paper_case(unstable, "AAC", "plane", allow_unstable=True).dt == 0.02
    with pytest.raises(Fr5AdmittanceError, match="TD\\+ACC"):
        paper_case(BASE, "TD+ACC", "plane")


def test_a_1d_row_equals_the_run_of_the_paper_command():
    from fr5_admittance.paper import reproduce

    short = {"sim.duration": 1.5, "sim.steady_window": 0.5, "env.damping": 5.0}
    settings = PAPER_SCHEMA.load(scenario_path("paper"), values=short)
    rep = reproduce(settings)
    cases = [
        paper_case(dict(settings), run.controller, run.surface)
        for run in rep.runs  # the reference runs at sim.dt
    ]
    rows = batch_rows(cases * 2)[: len(cases)]  # 18 runs of one period: on arrays
    assert all(c.arrays for c in cases)
    for run, row in zip(rep.runs, rows, strict=True):
        m = run.metrics
        assert row["status"] == "completed" and row["controller"] == run.controller
        for key, value in (
            ("peak_N", m.peak),
            ("overshoot_N", m.overshoot),
            ("steady_state_band_N", m.steady_state_band),
            ("rms_N", m.rms),
            ("settling_time_s", m.settling_time),
            ("rise_time_s", m.rise_time),
        ):
            if value is None:
                assert row[key] is None, key
            else:
                assert row[key] == pytest.approx(value, rel=RTOL, abs=1e-12), key
