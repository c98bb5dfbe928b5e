"""The runs of a sweep: design points x controllers x surfaces x replicas, each with its hash.

A run is a pure function of its settings: the base's settings with the spec's ``[set]``, the
point's values, the controller, the noise seed ``sim.seed`` and (arm) the plant
``plant.kind`` applied. Its :attr:`Run.run_id` is a content hash of exactly that (plus the
base's name, the 1-D surface and ``allow_unstable``), so a resumed sweep knows a run it has
done whatever the order, and a changed base file changes every hash.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any

from ..sim.resources import ARM_TICK_SECONDS, human_seconds
from .designs import design_points
from .spec import PLANT_KEY, Spec

__all__ = [
    "ARM_SETUP_SECONDS",
    "BATCH_RUN_TICK_SECONDS",
    "BATCH_TICK_SECONDS",
    "MUJOCO_SETUP_SECONDS",
    "MUJOCO_TICK_SECONDS",
    "SCALAR_TICK_SECONDS",
    "Run",
    "SweepEstimate",
    "estimate_sweep",
    "paper_chunks",
    "plan_runs",
    "run_hash",
]

#: Seconds a whole-arm run spends before its first tick (robot, IK and reachability checks),
#: about, measured on a 2-core machine (fr5-experiment: 0.3-0.4 s).
ARM_SETUP_SECONDS = 0.4
#: Seconds one tick of a MuJoCo-plant run takes beyond a kinematic one, and seconds its
#: set-up takes beyond a kinematic one's (building the model, identifying the tool's payload
#: from static poses), about: a 1100-tick run measured 1.2 s kinematic, 2.5 s on MuJoCo
#: without the identification, 4-5 s with it, on a loaded 2-core machine.
MUJOCO_TICK_SECONDS = 1e-3
MUJOCO_SETUP_SECONDS = 2.5
#: Seconds one tick of the scalar 1-D loop takes, about (measured 2-6 us).
SCALAR_TICK_SECONDS = 4e-6
#: Seconds one tick of a 1-D batch chunk costs whatever its size, and per run in it, about
#: (measured 25-40 us and 30-60 ns on a shared 2-core machine).
BATCH_TICK_SECONDS = 4e-5
BATCH_RUN_TICK_SECONDS = 6e-8
#: Seconds a Dask cluster of local processes takes to start and import the package, about.
CLUSTER_START_SECONDS = 5.0
#: Whole-arm runs whose size is estimated from their settings (spread over the sweep).
ESTIMATE_SAMPLES = 12


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes:
        index: its place in the sweep (design point, then controller, surface, replica).
        run_id: the content hash of its settings (:func:`run_hash`).
        point: ``{axis key: value}``.
        controller: the controller kind.
        surface: the 1-D surface, or None for an arm run.
        replica: which replica (0 ..).
        seed: the noise seed ``sim.seed``.
        overrides: the settings it gets on top of the base (``[set]``, the point, the seed).
        settings: every setting of the run.
    """

    index: int
    run_id: str
    point: dict[str, Any]
    controller: str
    surface: str | None
    replica: int
    seed: int | None
    overrides: dict[str, Any]
    settings: dict[str, Any]


def run_hash(spec: Spec, controller: str, surface: str | None, settings: dict[str, Any]) -> str:
    """Return the content hash (32 hex digits) of one run's settings."""
    payload = {
        "base": spec.name,
        "model": spec.model,
        "plant": spec.plant,
        "controller": controller,
        "surface": surface,
        "allow_unstable": spec.allow_unstable,
        "settings": {key: _plain(settings[key]) for key in sorted(settings)},
    }
    text = json.dumps(payload, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def plan_runs(spec: Spec) -> list[Run]:
    """Return every run of the spec, in sweep order."""
    base = dict(spec.base_config)
    surfaces: tuple[str | None, ...] = spec.surfaces or (None,)
    seeds: tuple[int | None, ...] = spec.replica_seeds or (None,)
    runs = []
    for point in design_points(spec):
        for controller in spec.controllers:
            for surface in surfaces:
                for replica, seed in enumerate(seeds):
                    overrides = {**spec.fixed, **point}
                    if "sim.seed" in point:
                        seed = int(point["sim.seed"])
                    else:
                        overrides["sim.seed"] = seed
                    if spec.model == "arm" and PLANT_KEY not in overrides:
                        overrides[PLANT_KEY] = spec.plant
                    settings = {**base, **overrides}
                    if spec.model == "arm":
                        settings["controller.kind"] = controller
                    runs.append(
                        Run(
                            index=len(runs),
                            run_id=run_hash(spec, controller, surface, settings),
                            point=dict(point),
                            controller=controller,
                            surface=surface,
                            replica=replica,
                            seed=seed,
                            overrides=overrides,
                            settings=settings,
                        )
                    )
    return runs


def paper_chunks(spec: Spec, runs: list[Run], workers: int, largest: int = 4096) -> list[list[Run]]:
    """Split 1-D runs into batch chunks: runs of one period and length together, in order.

    Chunks hold at most ``largest`` runs and are small enough that every worker gets a few.
    """
    groups: dict[tuple, list[Run]] = {}
    for run in runs:
        dt = run.settings["sim.dt"]
        ticks = int(round(run.settings["sim.duration"] / dt))
        groups.setdefault((dt, ticks), []).append(run)
    size = max(64, min(largest, math.ceil(len(runs) / max(1, 4 * workers))))
    chunks = []
    for members in groups.values():
        for start in range(0, len(members), size):
            chunks.append(members[start : start + size])
    return chunks


@dataclass(frozen=True)
class SweepEstimate:
    """A sweep's cost before it starts.

    Attributes:
        runs: runs to do.
        seconds: wall time on the workers, about [s].
        how: how it was estimated, in words.
    """

    runs: int
    seconds: float
    how: str

    def describe(self) -> str:
        """Return e.g. ``"400 runs, about 3.1 min (...)"``."""
        return f"{self.runs} runs, about {human_seconds(self.seconds)} ({self.how})"


def _arm_seconds(spec: Spec, run: Run) -> float:
    from ..sim.setup import plan_path, workpiece_from

    try:
        path = plan_path(run.settings, workpiece_from(run.settings))
    except Exception:  # refused settings: the run ends in its set-up
        return 0.05
    tick, setup = ARM_TICK_SECONDS, ARM_SETUP_SECONDS
    if run.settings.get(PLANT_KEY) == "mujoco":
        tick += MUJOCO_TICK_SECONDS
        setup += MUJOCO_SETUP_SECONDS
    return len(path) * tick + setup


def _on_arrays(run: Run) -> bool:
    """Whether the batch engine runs this 1-D run on arrays (else the scalar loop does)."""
    from ..paper.runs import paper_sensor

    kind = run.controller.removeprefix("TD+")
    return kind in ("AC", "AAC") and paper_sensor(run.settings, run.settings["sim.dt"]) is None


def estimate_sweep(
    spec: Spec, runs: list[Run], workers: int, engine: str = "batch"
) -> SweepEstimate:
    """Return the sweep's time estimate from the runs' sizes (their ticks), not by running.

    Whole-arm runs: ticks from the planned path of up to :data:`ESTIMATE_SAMPLES` runs spread
    over the sweep, at :data:`~fr5_admittance.sim.resources.ARM_TICK_SECONDS` a tick (an
    upper figure) plus :data:`ARM_SETUP_SECONDS`. 1-D runs: every run's ticks, at the batch
    engine's cost per chunk tick and per run-tick (or the scalar loop's per tick).
    """
    workers = max(1, workers)
    if not runs:
        return SweepEstimate(0, 0.0, "nothing left to run")
    if spec.model == "arm":
        step = max(1, len(runs) // ESTIMATE_SAMPLES)
        sample = runs[::step][:ESTIMATE_SAMPLES]
        per_run = sum(_arm_seconds(spec, r) for r in sample) / len(sample)
        seconds = per_run * math.ceil(len(runs) / workers) + CLUSTER_START_SECONDS
        how = (
            f"{human_seconds(per_run)} a run from the run sizes, on {workers} worker"
            f"{'s' if workers > 1 else ''}"
        )
        return SweepEstimate(len(runs), seconds, how)
    if engine == "scalar":
        ticks = sum(round(r.settings["sim.duration"] / r.settings["sim.dt"]) for r in runs)
        seconds = ticks * SCALAR_TICK_SECONDS / workers + CLUSTER_START_SECONDS
        how = f"{ticks:.3g} ticks of the scalar 1-D loop on {workers} workers"
        return SweepEstimate(len(runs), seconds, how)
    work = 0.0
    ticks_total = 0
    from .batch1d import SCALAR_BELOW

    for chunk in paper_chunks(spec, runs, workers):
        first = chunk[0].settings
        ticks = round(first["sim.duration"] / first["sim.dt"])
        ticks_total += ticks * len(chunk)
        scalar = sum(not _on_arrays(run) for run in chunk)
        arrays = len(chunk) - scalar
        if arrays < SCALAR_BELOW:  # the batch engine runs so few one by one
            scalar, arrays = len(chunk), 0
        work += ticks * scalar * SCALAR_TICK_SECONDS
        if arrays:
            work += ticks * (BATCH_TICK_SECONDS + arrays * BATCH_RUN_TICK_SECONDS)
    seconds = work / workers + CLUSTER_START_SECONDS
    how = f"{ticks_total:.3g} run-ticks of the 1-D batch engine on {workers} workers"
    return SweepEstimate(len(runs), seconds, how)
