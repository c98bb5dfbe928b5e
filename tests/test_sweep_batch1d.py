"""The 1-D batch engine equals the scalar loop (paper1d.simulate) run by run."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_admittance.commands.paper import settings_schema
from fr5_admittance.config import scenario_path
from fr5_admittance.control import stability
from fr5_admittance.errors import Fr5AdmittanceError, InvalidParameter, UnstableSettings
from fr5_admittance.sweep.batch1d import (
    batch_rows,
    batch_run,
    loop_is_stable,
    paper_case,
    paper_keys,
    scalar_row,
    scalar_run,
)

SCHEMA = settings_schema()
KEYS = paper_keys(SCHEMA)
BASE = dict(SCHEMA.load(scenario_path("paper")))
RTOL = 1e-9


def _random_cases(count: int, seed: int):
    """Random runs over every feature of the loop; about a fifth of them diverge."""
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < count:
        s = dict(BASE)
        s[KEYS["m"]] = float(rng.choice([1.0, 2.0]))
        s[KEYS["dt"]] = float(rng.choice([1e-4, 1e-3, 2e-3, 5e-3]))
        s[KEYS["duration"]] = float(rng.choice([0.5, 1.0, 1.5]))
        s[KEYS["steady_window"]] = 0.2
        s[KEYS["sigma"]] = float(rng.uniform(0.01, 0.95)) * s[KEYS["dt"]] * 125.0 / s[KEYS["m"]]
        s[KEYS["stiffness"]] = float(10 ** rng.uniform(3, 6.3))
        s[KEYS["stiffness_amplitude"]] = float(rng.choice([0.0, 200.0]))
        s[KEYS["delay_ticks"]] = int(rng.integers(0, 5))
        s[KEYS["servo_tau"]] = float(rng.choice([0.0, 0.01]))
        s[KEYS["initial_gap"]] = float(rng.choice([0.0, 0.001]))
        s[KEYS["k"]] = float(rng.choice([0.0, 0.0, 100.0]))
        s[KEYS["r0"]] = float(rng.choice([500.0, 2000.0]))
        s[KEYS["force"]] = float(rng.choice([10.0, 50.0]))
        kind = str(rng.choice(["AC", "AAC", "TD+AAC"]))
        surface = str(rng.choice(["plane", "slope", "sine"]))
        try:
            cases.append(paper_case(s, kind, surface, allow_unstable=True, keys=KEYS))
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


def test_the_batch_engine_equals_the_scalar_loop_on_100_random_runs():
    cases = _random_cases(100, seed=2026)
    want = [scalar_run(c) for c in cases]
    got = batch_run(cases, record=True)
    diverged = sum(w.diverged_at is not None for w in want)
    assert 10 <= diverged <= 60  # both kinds of run are in the test
    assert len({c.dt for c in cases}) == 4 and {c.kind for c in cases} == {"AC", "AAC", "TD+AAC"}
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        what = f"run {i}: {cases[i]}"
        assert g.ticks == w.ticks, what  # stopped at the same tick
        assert (g.diverged_at is None) == (w.diverged_at is None), what
        for name in ("force", "setpoint", "e", "x"):
            _close(getattr(g, name), getattr(w, name), f"{what}: {name}")
        for name in ("peak", "overshoot", "band", "rms", "settling", "rise", "diverged_at"):
            _close(getattr(g, name), getattr(w, name), f"{what}: {name}")


def test_batch_rows_equal_scalar_rows_but_for_the_timing():
    cases = _random_cases(12, seed=5)
    scalar = [scalar_row(c) for c in cases]
    batch = batch_rows(cases)  # groups this small run on the scalar loop: the same rows
    for s, b in zip(scalar, batch, strict=True):
        for key in s:
            if key == "ticks_per_s":
                continue
            if isinstance(s[key], float):
                assert b[key] == pytest.approx(s[key], rel=RTOL, abs=1e-12), key
            else:
                assert b[key] == s[key], key
    assert {r["status"] for r in scalar} <= {"completed", "diverged"}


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


def test_a_10000_run_map_is_a_few_seconds_not_minutes():
    import time

    s = dict(BASE, **{KEYS["dt"]: 1e-3, KEYS["duration"]: 1.0, KEYS["steady_window"]: 0.5})
    cases = []
    for k in np.geomspace(1e3, 1e5, 100):
        for sigma in np.linspace(0.001, 0.1, 100):
            run = dict(s, **{KEYS["stiffness"]: float(k), KEYS["sigma"]: float(sigma)})
            cases.append(paper_case(run, "AAC", "plane", allow_unstable=True, keys=KEYS))
    start = time.process_time()
    results = batch_run(cases)
    seconds = time.process_time() - start
    assert len(results) == 10_000
    # 1000 ticks a run: the scalar loop takes ~2-3 s per 1000 runs here, the batch well under
    assert seconds < 15.0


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


def test_cases_refuse_what_the_paper_loop_refuses():
    with pytest.raises(InvalidParameter, match="controller.sigma"):  # above the Routh bound
        paper_case(dict(BASE, **{KEYS["sigma"]: 0.5}), "AAC", "plane", keys=KEYS)
    with pytest.raises(InvalidParameter, match=KEYS["steady_window"]):
        paper_case(dict(BASE, **{KEYS["steady_window"]: 30.0}), "AAC", "plane", keys=KEYS)
    with pytest.raises(UnstableSettings, match="unstable"):
        paper_case(dict(BASE, **{KEYS["dt"]: 0.02, KEYS["sigma"]: 0.1}), "AAC", "plane", keys=KEYS)
    with pytest.raises(InvalidParameter):
        paper_case(BASE, "TD+AC", "plane", keys=KEYS)
    case = paper_case(
        dict(BASE, **{KEYS["dt"]: 0.02, KEYS["sigma"]: 0.1}),
        "AAC",
        "plane",
        allow_unstable=True,
        keys=KEYS,
    )
    assert case.dt == 0.02
