"""Designs: grid, random and Latin hypercube counts, ranges and reproducible seeds; the runs of a
spec and their settings hashes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fr5_admittance.sweep.designs import design_points, lhs_unit
from fr5_admittance.sweep.plan import estimate_sweep, plan_runs, run_hash
from fr5_admittance.sweep.spec import parse_spec

AXES = {
    "env.stiffness": {"log": [1e3, 1e5], "n": 5},
    "servo.delay_ticks": [0, 1, 2],
    "controller.b": {"lin": [40.0, 60.0], "n": 2},
}


def _spec(**table):
    return parse_spec({"base": "fr5-experiment", **table}, "s.toml")


def test_grid_is_every_combination_first_axis_slowest():
    spec = _spec(axes=AXES)
    points = design_points(spec)
    assert len(points) == spec.points() == 5 * 3 * 2
    assert len({tuple(p.values()) for p in points}) == len(points)
    assert [p["env.stiffness"] for p in points[:6]] == [1e3] * 6
    assert np.allclose(sorted({p["env.stiffness"] for p in points}), np.geomspace(1e3, 1e5, 5))
    assert {p["servo.delay_ticks"] for p in points} == {0, 1, 2}
    assert all(isinstance(p["servo.delay_ticks"], int) for p in points)


@pytest.mark.parametrize("design", ["random", "lhs"])
def test_random_designs_have_the_asked_count_inside_the_ranges_and_repeat_by_seed(design):
    axes = {
        "env.stiffness": {"log": [1e3, 1e5]},
        "servo.delay_ticks": {"lin": [0, 4]},
        "controller.b": {"lin": [40.0, 60.0]},
        "path.kind": ["line", "raster"],
    }
    spec = _spec(axes=axes, design=design, samples=40, seed=7)
    points = design_points(spec)
    assert len(points) == spec.points() == 40
    k = np.array([p["env.stiffness"] for p in points])
    assert np.all((k >= 1e3) & (k <= 1e5))
    assert np.ptp(np.log10(k)) > 1.0  # spread in log, not bunched near 1e5
    delays = {p["servo.delay_ticks"] for p in points}
    assert delays <= {0, 1, 2, 3, 4} and len(delays) > 2
    assert all(isinstance(p["servo.delay_ticks"], int) for p in points)
    assert all(40.0 <= p["controller.b"] <= 60.0 for p in points)
    assert {p["path.kind"] for p in points} == {"line", "raster"}
    assert design_points(_spec(axes=axes, design=design, samples=40, seed=7)) == points
    assert design_points(_spec(axes=axes, design=design, samples=40, seed=8)) != points


def test_a_latin_hypercube_has_one_point_in_every_stratum_of_every_axis():
    unit = lhs_unit(50, 3, seed=3)
    assert unit.shape == (50, 3)
    for j in range(3):
        assert sorted(np.floor(unit[:, j] * 50).astype(int)) == list(range(50))
    spec = _spec(
        axes={"env.stiffness": {"log": [1e3, 1e5]}, "controller.b": {"lin": [40.0, 60.0]}},
        design="lhs",
        samples=20,
    )
    b = np.array([p["controller.b"] for p in design_points(spec)])
    assert sorted(np.floor((b - 40.0) / 20.0 * 20).astype(int)) == list(range(20))
    k = np.array([p["env.stiffness"] for p in design_points(spec)])
    assert sorted(np.floor(np.log10(k / 1e3) / 2.0 * 20).astype(int)) == list(range(20))


def test_runs_are_points_x_controllers_x_replicas_with_their_seeds():
    spec = _spec(axes=AXES, controllers=["AC", "AAC", "TD+AAC"], replicas=2)
    runs = plan_runs(spec)
    assert len(runs) == spec.count() == 30 * 3 * 2
    assert [r.index for r in runs] == list(range(len(runs)))
    assert {r.seed for r in runs} == {1, 2}  # the base's sim.seed = 1, then 2
    assert all(r.overrides["sim.seed"] == r.seed == r.settings["sim.seed"] for r in runs)
    assert all(r.settings["controller.kind"] == r.controller for r in runs)
    assert all(r.overrides["plant.kind"] == "kinematic" for r in runs)  # run alone the same
    assert len({r.run_id for r in runs}) == len(runs)
    given = plan_runs(_spec(axes=AXES, replicas=3, replica_seeds=[11, 5, 99]))
    assert sorted({r.seed for r in given}) == [5, 11, 99]


def test_a_run_hash_is_its_settings_content():
    spec = _spec(axes={"env.stiffness": [3000.0, 6000.0]})
    again = _spec(axes={"env.stiffness": [6000.0, 3000.0]})  # other order, same runs
    assert {r.run_id for r in plan_runs(spec)} == {r.run_id for r in plan_runs(again)}
    run = plan_runs(spec)[0]
    changed = dict(run.settings, **{"controller.b": 51.0})
    assert run_hash(spec, run.controller, None, changed) != run.run_id
    assert run_hash(spec, run.controller, None, dict(run.settings)) == run.run_id
    unstable = _spec(axes={"env.stiffness": [3000.0, 6000.0]}, allow_unstable=True)
    assert plan_runs(unstable)[0].run_id != run.run_id


def test_1d_runs_have_a_surface_and_the_base_seed():
    spec = parse_spec(
        {
            "base": "paper",
            "controllers": ["AC", "AAC"],
            "surfaces": ["plane", "slope", "sine"],
            "axes": {"controller.sigma": [0.001, 0.002]},
        },
        "p.toml",
    )
    runs = plan_runs(spec)
    assert len(runs) == 2 * 2 * 3
    assert {r.surface for r in runs} == {"plane", "slope", "sine"}
    assert {r.seed for r in runs} == {0}  # the paper's sim.seed (no sensor noise: unused)
    estimate = estimate_sweep(spec, runs, workers=2)
    assert estimate.runs == 12 and math.isfinite(estimate.seconds) and estimate.seconds > 0
