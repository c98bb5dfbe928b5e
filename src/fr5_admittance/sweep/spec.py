"""A sweep's spec: a TOML file naming a base scenario, controllers, a design and its axes.

The whole spec is checked before anything runs, as a scenario is: unknown keys (with a
"did you mean"), wrong types, empty axes, log ranges that are not > 0, axis keys the base's
settings schema does not have, values that schema refuses, unknown controllers. Each problem
is one :class:`~fr5_admittance.errors.ConfigError` line naming the spec, the key and what is
allowed. A spec looks like::

    base = "fr5-experiment"          # a shipped arm scenario, a TOML path, or "paper" (1-D)
    plant = "kinematic"              # a registered plant (kinematic, mujoco: the base's
                                     # plant.kind by default), or "1-D" (the default for "paper")
    controllers = ["AC", "TD+AAC"]   # default: the base's controller.kind ("TD+AAC" for 1-D)
    design = "grid"                  # grid | random | lhs
    samples = 100                    # random / lhs: the number of points (a grid ignores it)
    seed = 0                         # seed of the random / lhs design
    replicas = 1                     # runs per point and controller, each its own sim.seed
    replica_seeds = [1, 2, 3]        # optional: the sim.seed of each replica
    allow_unstable = false           # run settings the stability check refuses
    surfaces = ["plane"]             # 1-D only: plane | slope | sine, one run each

    [set]                            # settings every run gets (as --set)
    "path.length" = 0.01

    [axes]                           # each a --set key of the base
    "env.stiffness" = {log = [1e3, 1e5], n = 9}
    "servo.delay_ticks" = [0, 1, 2, 3, 4]
    "controller.b" = {lin = [50, 150], n = 3}

Keys may also be written as TOML dotted keys or sub-tables (``[axes.env] stiffness = ...``).
The keys are those of ``fr5-admittance settings``: the arm's (``polish``) for an arm base, the
paper's for ``"paper"``. An arm sweep may also sweep the plant itself (``"plant.kind" =
["kinematic", "mujoco"]``), then without ``plant``. Replicas of a 1-D sweep need a noisy
sensor (``sensor.noise_std`` > 0, set or swept): the loop is otherwise deterministic.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Config, Schema, Setting, _read_toml, scenario_path
from ..errors import ConfigError, Fr5AdmittanceError
from ..settings import MAX_SEED

__all__ = [
    "DESIGNS",
    "MAX_RUNS",
    "PAPER_BASE",
    "PAPER_PLANT",
    "PLANT_KEY",
    "SPEC_KEYS",
    "Axis",
    "Spec",
    "arm_plants",
    "load_spec",
    "parse_spec",
    "shipped_specs",
    "spec_path",
]

#: Design kinds: every combination of the axes' values, uniform random points, or a Latin
#: hypercube (each axis cut in ``samples`` strata, one point in each).
DESIGNS = ("grid", "random", "lhs")
#: The base that names the paper's 1-D loop (``fr5-admittance paper``'s shipped settings).
PAPER_BASE = "paper"
#: The plant of the paper's 1-D loop (a tool on a spring along one axis).
PAPER_PLANT = "1-D"
#: Largest sweep accepted [runs]: beyond it a spec is almost certainly a mistake.
MAX_RUNS = 1_000_000
#: The setting that names an arm run's plant.
PLANT_KEY = "plant.kind"

#: Every top-level key a spec may hold, with what it must be.
SPEC_KEYS = {
    "base": "a shipped arm scenario name, a TOML path, or 'paper'",
    "plant": "a registered arm plant (kinematic, mujoco) or '1-D' (the paper's loop)",
    "controllers": "a non-empty list of controller kinds",
    "surfaces": "1-D only: a non-empty list of 'plane', 'slope', 'sine'",
    "design": "one of 'grid', 'random', 'lhs'",
    "samples": "random / lhs: an integer >= 1 (checked, then unused by a grid)",
    "seed": f"an integer in [0, {MAX_SEED}]",
    "replicas": "an integer >= 1",
    "replica_seeds": "a list of integers, one per replica",
    "allow_unstable": "true or false",
    "set": "a table of settings every run gets",
    "axes": "a table: setting key -> list, {lin = [a, b], n = N} or {log = [a, b], n = N}",
}
_RANGE_KEYS = ("lin", "log", "n")


#: Plants whose package is an optional extra: plant -> (module, extra).
_PLANT_PACKAGES = {"mujoco": ("mujoco", "mujoco")}


def _check_plant_package(origin: str, plant: str) -> None:
    """Refuse a plant whose package is not installed here, before anything runs."""
    import importlib.util

    if plant not in _PLANT_PACKAGES:
        return
    module, extra = _PLANT_PACKAGES[plant]
    if importlib.util.find_spec(module) is None:
        raise ConfigError(
            f"{origin}: plant {plant!r} needs the {module!r} package, which is not installed "
            f"here: pip install -e '.[{extra}]' (and on every worker of a --scheduler cluster)"
        )


def arm_plants() -> tuple[str, ...]:
    """Return the whole-arm plants: every registered ``plant.kind``."""
    from ..plants.registry import PLANTS

    return tuple(PLANTS.names())


@dataclass(frozen=True)
class Axis:
    """One swept setting.

    Attributes:
        key: the setting (a ``--set`` key of the base).
        scale: ``"list"`` (given values), ``"lin"`` or ``"log"`` (a range).
        values: the grid values, checked and converted by the setting (empty for a range in
            a random / lhs design, which draws them).
        low: lower end of a range (as given), else None.
        high: upper end of a range (as given), else None.
        kind: the setting's kind (``"float"``, ``"int"``, ...).
    """

    key: str
    scale: str
    values: tuple[Any, ...]
    low: float | None = None
    high: float | None = None
    kind: str = "float"

    def draw(self, u: np.ndarray, setting: Setting, origin: str) -> list[Any]:
        """Return the values at the unit-interval positions ``u`` (random / lhs designs)."""
        if self.scale == "list":
            index = np.minimum((np.asarray(u) * len(self.values)).astype(int), len(self.values) - 1)
            return [self.values[i] for i in index]
        lo, hi = float(self.low), float(self.high)  # type: ignore[arg-type]
        if self.scale == "log":
            raw = np.exp(math.log(lo) + np.asarray(u) * (math.log(hi) - math.log(lo)))
        else:
            raw = lo + np.asarray(u) * (hi - lo)
        if self.kind == "int":
            raw = np.clip(np.round(raw), min(lo, hi), max(lo, hi))
            return [setting.convert(int(v), origin) for v in raw]
        return [setting.convert(float(v), origin) for v in raw]


@dataclass(frozen=True)
class Spec:
    """A checked sweep spec (see the module doc for the file).

    Attributes:
        origin: where it came from (the file name), used in messages.
        base: the base as given.
        model: ``"arm"`` (whole-arm runs) or ``"paper"`` (the 1-D loop).
        plant: the plant (``"1-D"``, or an arm plant; for an arm sweep over ``plant.kind``,
            the axis's values joined by ``|``).
        controllers: the controller kinds, each a run of every point.
        surfaces: the 1-D surfaces (``()`` for arm sweeps).
        design: ``"grid"``, ``"random"`` or ``"lhs"``.
        samples: points of a random / lhs design (None for a grid).
        seed: seed of the design.
        replicas: runs per point and controller.
        replica_seeds: the ``sim.seed`` of each replica (``()`` if ``sim.seed`` is an axis).
        allow_unstable: run settings the stability check refuses.
        fixed: ``{key: value}`` settings every run gets, checked.
        axes: the swept settings.
        base_path: the base's TOML file.
        base_text: the base file's text (shipped to workers that may not see the file).
        base_config: the base's settings with ``fixed`` applied.
        schema: the base's settings schema.
    """

    origin: str
    base: str
    model: str
    plant: str
    controllers: tuple[str, ...]
    surfaces: tuple[str, ...]
    design: str
    samples: int | None
    seed: int
    replicas: int
    replica_seeds: tuple[int, ...]
    allow_unstable: bool
    fixed: dict[str, Any]
    axes: tuple[Axis, ...]
    base_path: Path
    base_text: str = field(repr=False)
    base_config: Config = field(repr=False, compare=False)
    schema: Schema = field(repr=False, compare=False)

    @property
    def axis_keys(self) -> tuple[str, ...]:
        """The swept settings' keys, in spec order."""
        return tuple(axis.key for axis in self.axes)

    @property
    def name(self) -> str:
        """The base's name as runs report it (a file's stem)."""
        return Path(self.base).stem

    def points(self) -> int:
        """Return the number of design points."""
        if self.design == "grid":
            return math.prod(len(axis.values) for axis in self.axes)
        return int(self.samples or 0)

    def count(self) -> int:
        """Return the number of runs: points x controllers x surfaces x replicas."""
        return self.points() * len(self.controllers) * max(1, len(self.surfaces)) * self.replicas


def _close(word: str, choices, what: str) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else f"; expected {what}"


def _flatten_settings(table: Mapping[str, Any], prefix: str = "", axes: bool = False):
    """``{"a": {"b": v}}`` -> ``{"a.b": v}``; in ``axes`` a table with lin/log/n is a leaf."""
    flat: dict[str, Any] = {}
    for name, value in table.items():
        key = f"{prefix}{name}"
        is_range = axes and isinstance(value, Mapping) and any(k in value for k in _RANGE_KEYS)
        if isinstance(value, Mapping) and not is_range:
            flat.update(_flatten_settings(value, key + ".", axes))
        else:
            flat[key] = value
    return flat


def _integer(origin: str, key: str, value: Any, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{origin}: {key} = {value!r} has the wrong type: expected an integer")
    if value < low or (high is not None and value > high):
        span = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ConfigError(f"{origin}: {key} = {value!r} is not allowed: expected an integer {span}")
    return value


def _names(origin: str, key: str, value: Any, known, what: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(
            f"{origin}: {key} = {value!r} has the wrong type: expected a list of strings"
        )
    if not value:
        raise ConfigError(f"{origin}: {key} is empty: expected at least one of {what}")
    for name in value:
        if name not in known:
            raise ConfigError(
                f"{origin}: {key}: {name!r} is not known" + _close(name, known, f"one of {what}")
            )
    if len(set(value)) != len(value):
        twice = next(v for v in value if value.count(v) > 1)
        raise ConfigError(f"{origin}: {key} names {twice!r} twice")
    return tuple(value)


def _setting(origin: str, where: str, key: str, schema: Schema, base: str) -> Setting:
    setting = schema.settings.get(key)
    if setting is None:
        raise ConfigError(
            f"{origin}: {where}: {key!r} is not a setting of base {base!r}"
            + _close(key, schema.settings, "a --set key of the base")
        )
    return setting


def _axis(origin: str, key: str, raw: Any, setting: Setting, design: str) -> Axis:
    where = f"{origin}: axes.{key}"
    if isinstance(raw, list):
        if not raw:
            raise ConfigError(f"{where} is empty: expected at least one value")
        values = tuple(setting.convert(v, where) for v in raw)
        return Axis(key, "list", values, kind=setting.kind)
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{where} = {raw!r} has the wrong type: expected a list, {{lin = [a, b], n = N}} "
            "or {log = [a, b], n = N}"
        )
    for name in raw:
        if name not in _RANGE_KEYS:
            raise ConfigError(
                f"{where}: unknown key {name!r}" + _close(name, _RANGE_KEYS, "lin, log or n")
            )
    scales = [s for s in ("lin", "log") if s in raw]
    if len(scales) != 1:
        raise ConfigError(f"{where}: expected exactly one of lin = [a, b] or log = [a, b]")
    scale = scales[0]
    if setting.kind not in ("float", "int"):
        raise ConfigError(
            f"{where}: {setting.key} is a {setting.kind} setting: a {scale} range needs a "
            "number setting; give a list of values"
        )
    ends = raw[scale]
    if (
        not isinstance(ends, list)
        or len(ends) != 2
        or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in ends)
        or not all(math.isfinite(v) for v in ends)
    ):
        raise ConfigError(f"{where}: {scale} = {ends!r}: expected [a, b], two finite numbers")
    low, high = float(ends[0]), float(ends[1])
    if low == high:
        raise ConfigError(f"{where}: {scale} = {ends!r}: the two ends are equal; use a list")
    if scale == "log" and (low <= 0.0 or high <= 0.0):
        raise ConfigError(f"{where}: log = {ends!r}: a log range needs both ends > 0")
    for end in (low, high):  # both ends must be values the setting takes
        setting.convert(int(end) if setting.kind == "int" and end == int(end) else end, where)
    if setting.kind == "int" and not all(v == int(v) for v in (low, high)):
        raise ConfigError(f"{where}: {scale} = {ends!r}: {key} is an integer setting")
    if design != "grid":
        if "n" in raw:
            raise ConfigError(
                f"{where}: n is for design = 'grid'; a {design} design draws `samples` points"
            )
        return Axis(key, scale, (), low, high, setting.kind)
    if "n" not in raw:
        raise ConfigError(f"{where}: a {scale} range in a grid needs n, the number of values")
    n = raw["n"]
    if isinstance(n, bool) or not isinstance(n, int):
        raise ConfigError(f"{where}: n = {n!r} has the wrong type: expected an integer >= 2")
    if n < 2:
        if n < 1:
            raise ConfigError(f"{where}: n = {n!r}: the axis is empty; expected an integer >= 2")
        raise ConfigError(f"{where}: n = 1: expected an integer >= 2 (use a list for one value)")
    if n > MAX_RUNS:  # refused before the grid is built: 1e8 values would take minutes
        raise ConfigError(
            f"{where}: n = {n} is not allowed: expected an integer in [2, {MAX_RUNS}] (a sweep "
            f"is at most {MAX_RUNS} runs); make the axis coarser"
        )
    if scale == "log":
        grid = np.geomspace(low, high, n)
        grid[0], grid[-1] = low, high
    else:
        grid = np.linspace(low, high, n)
    if setting.kind == "int":
        rounded = np.round(grid)
        if np.any(np.abs(grid - rounded) > 1e-9 * np.maximum(1.0, np.abs(grid))):
            raise ConfigError(
                f"{where}: {scale} = {ends!r} with n = {n} gives values that are not whole "
                f"numbers ({', '.join(f'{v:g}' for v in grid)}); {key} is an integer setting"
            )
        values = tuple(setting.convert(int(v), where) for v in rounded)
    else:
        values = tuple(setting.convert(float(v), where) for v in grid)
    return Axis(key, scale, values, low, high, setting.kind)


def _base(origin: str, base: Any, plant: str) -> tuple[str, Path, str, Schema]:
    """Return ``(model, path, text, schema)`` of the base."""
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{origin}: base = {base!r} is not allowed: expected {SPEC_KEYS['base']}")
    paper = plant == PAPER_PLANT
    try:
        if paper:
            from ..paper.settings import PAPER_SCHEMA

            path = scenario_path(base)
            schema = PAPER_SCHEMA
        else:
            from ..sim.arm_settings import POLISH_SCHEMA

            path = scenario_path(base, arm=True)
            schema = POLISH_SCHEMA
        text = path.read_text(encoding="utf-8-sig") if path.is_file() else ""
        _read_toml(path)  # one clear message for a missing or broken file
    except Fr5AdmittanceError as error:
        raise ConfigError(f"{origin}: base = {base!r}: {error}") from None
    except OSError as error:
        raise ConfigError(f"{origin}: base = {base!r} cannot be read: {error.strerror}") from None
    return ("paper" if paper else "arm"), path, text, schema


def parse_spec(table: Mapping[str, Any], origin: str = "spec") -> Spec:
    """Return the checked :class:`Spec` of a spec's TOML tables.

    Raises:
        ConfigError: the first problem, in one line naming ``origin`` and the key.
    """
    for key in table:
        if key not in SPEC_KEYS:
            raise ConfigError(
                f"{origin}: unknown key {key!r}"
                + _close(key, SPEC_KEYS, "one of " + ", ".join(SPEC_KEYS))
            )
    if "base" not in table:
        raise ConfigError(f"{origin}: base is missing: expected {SPEC_KEYS['base']}")
    base = table["base"]
    arm = arm_plants()
    plants = (*arm, PAPER_PLANT)
    given_plant = table.get("plant")
    if given_plant is not None:
        if not isinstance(given_plant, str):
            raise ConfigError(
                f"{origin}: plant = {given_plant!r} has the wrong type: expected a string"
            )
        if given_plant not in plants:
            raise ConfigError(
                f"{origin}: plant {given_plant!r} is not known"
                + _close(given_plant, plants, "one of " + ", ".join(plants))
            )
    if base == PAPER_BASE and given_plant not in (None, PAPER_PLANT):
        raise ConfigError(
            f"{origin}: base 'paper' is the 1-D loop: plant must be {PAPER_PLANT!r}, "
            f"not {given_plant!r}"
        )
    paper = given_plant == PAPER_PLANT or (given_plant is None and base == PAPER_BASE)
    model, path, text, schema = _base(origin, base, PAPER_PLANT if paper else arm[0])

    design = table.get("design", "grid")
    if design not in DESIGNS:
        raise ConfigError(
            f"{origin}: design = {design!r} is not allowed"
            + (
                _close(design, DESIGNS, "one of grid, random, lhs")
                if isinstance(design, str)
                else "; expected one of grid, random, lhs"
            )
        )
    samples = table.get("samples")
    if design == "grid":
        # checked, then unused: a grid runs every combination of the axes
        if samples is not None:
            _integer(origin, "samples", samples, 1)
        samples = None
    else:
        if samples is None:
            raise ConfigError(f"{origin}: design = {design!r} needs samples, the number of points")
        samples = _integer(origin, "samples", samples, 1)
    seed = _integer(origin, "seed", table.get("seed", 0), 0, MAX_SEED)
    replicas = _integer(origin, "replicas", table.get("replicas", 1), 1)
    if replicas > MAX_RUNS:  # refused before a seed per replica is made
        raise ConfigError(
            f"{origin}: replicas = {replicas} is not allowed: expected an integer in "
            f"[1, {MAX_RUNS}] (a sweep is at most {MAX_RUNS} runs)"
        )
    allow_unstable = table.get("allow_unstable", False)
    if not isinstance(allow_unstable, bool):
        raise ConfigError(
            f"{origin}: allow_unstable = {allow_unstable!r} has the wrong type: expected true/false"
        )

    # --- fixed settings and the base ---------------------------------------------------------
    fixed_raw = table.get("set", {})
    if not isinstance(fixed_raw, Mapping):
        raise ConfigError(f"{origin}: set = {fixed_raw!r} has the wrong type: expected a table")
    fixed: dict[str, Any] = {}
    for key, value in _flatten_settings(fixed_raw).items():
        if key == "controller.kind":
            raise ConfigError(
                f"{origin}: set.controller.kind: list the controllers in `controllers` instead"
            )
        setting = _setting(origin, "set", key, schema, base)
        fixed[key] = setting.convert(value, f"{origin}: set.{key}")
    if PLANT_KEY in fixed and given_plant is not None:
        raise ConfigError(
            f"{origin}: plant = {given_plant!r} and set.{PLANT_KEY} = {fixed[PLANT_KEY]!r} both "
            "name the plant: keep one"
        )
    try:
        base_config = schema.load(path, values=fixed)
    except Fr5AdmittanceError as error:
        raise ConfigError(f"{origin}: base = {base!r}: {error}") from None

    # --- controllers and surfaces ------------------------------------------------------------
    from ..control.registry import controller_kinds

    kinds = controller_kinds()
    default_kinds = ["TD+AAC"] if model == "paper" else [base_config["controller.kind"]]
    controllers = _names(
        origin, "controllers", table.get("controllers", default_kinds), kinds, ", ".join(kinds)
    )
    surfaces: tuple[str, ...] = ()
    if model == "paper":
        from ..paper.loop import SURFACES

        surfaces = _names(
            origin, "surfaces", table.get("surfaces", ["plane"]), SURFACES, ", ".join(SURFACES)
        )
    elif "surfaces" in table:
        raise ConfigError(
            f"{origin}: surfaces is for the 1-D loop (base 'paper'); an arm scenario sets its "
            "surface with surface.* settings (sweep them as axes)"
        )

    # --- axes --------------------------------------------------------------------------------
    if "axes" not in table:
        raise ConfigError(f"{origin}: axes is missing: expected {SPEC_KEYS['axes']}")
    axes_raw = table["axes"]
    if not isinstance(axes_raw, Mapping):
        raise ConfigError(f"{origin}: axes = {axes_raw!r} has the wrong type: expected a table")
    flat_axes = _flatten_settings(axes_raw, axes=True)
    if not flat_axes:
        raise ConfigError(f"{origin}: axes is empty: expected at least one setting to sweep")
    axes = []
    for key, raw in flat_axes.items():
        if key == "controller.kind":
            raise ConfigError(
                f"{origin}: axes.controller.kind: list the controllers in `controllers` instead"
            )
        setting = _setting(origin, "axes", key, schema, base)
        if key in fixed:
            raise ConfigError(f"{origin}: {key} is both in set and in axes: keep one")
        if key == PLANT_KEY and given_plant is not None:
            raise ConfigError(
                f"{origin}: plant = {given_plant!r} and axes.{PLANT_KEY} both name the plant: "
                "keep one"
            )
        axes.append(_axis(origin, key, raw, setting, design))

    # --- the plant ---------------------------------------------------------------------------
    if model == "paper":
        plant = PAPER_PLANT
    elif PLANT_KEY in flat_axes:
        plant = "|".join(
            dict.fromkeys(str(v) for a in axes if a.key == PLANT_KEY for v in a.values)
        )
    else:
        plant = given_plant or str(base_config[PLANT_KEY])
    for name in plant.split("|"):
        _check_plant_package(origin, name)

    # --- replicas and their seeds ------------------------------------------------------------
    seeds: tuple[int, ...] = ()
    given = table.get("replica_seeds")
    if model == "paper" and (replicas != 1 or given is not None):
        noisy = "sensor.noise_std" in flat_axes or base_config["sensor.noise_std"] > 0.0
        if not noisy:
            raise ConfigError(
                f"{origin}: replicas = {replicas}: the 1-D loop without sensor noise "
                "(sensor.noise_std = 0) is deterministic, so every replica would be the same "
                "run; expected replicas = 1 and no replica_seeds, or a sensor.noise_std > 0"
            )
    if "sim.seed" in flat_axes and (replicas != 1 or given is not None):
        raise ConfigError(
            f"{origin}: sim.seed is an axis: the seeds come from it; expected replicas = 1 "
            "and no replica_seeds"
        )
    if given is not None:
        if not isinstance(given, list):
            raise ConfigError(
                f"{origin}: replica_seeds = {given!r} has the wrong type: expected a list "
                "of integers"
            )
        if len(given) != replicas:
            raise ConfigError(
                f"{origin}: replica_seeds holds {len(given)} seeds: expected one per "
                f"replica ({replicas})"
            )
        seeds = tuple(
            _integer(origin, f"replica_seeds[{i}]", s, 0, MAX_SEED) for i, s in enumerate(given)
        )
        if len(set(seeds)) != len(seeds):
            raise ConfigError(f"{origin}: replica_seeds repeats a seed: {list(seeds)}")
    elif "sim.seed" not in flat_axes:
        first = int(base_config["sim.seed"])
        if first + replicas - 1 > MAX_SEED:
            raise ConfigError(
                f"{origin}: replicas = {replicas} from sim.seed = {first} passes the "
                f"largest seed {MAX_SEED}: give replica_seeds"
            )
        seeds = tuple(first + r for r in range(replicas))

    spec = Spec(
        origin=origin,
        base=base,
        model=model,
        plant=plant,
        controllers=controllers,
        surfaces=surfaces,
        design=design,
        samples=samples,
        seed=seed,
        replicas=replicas,
        replica_seeds=seeds,
        allow_unstable=allow_unstable,
        fixed=fixed,
        axes=tuple(axes),
        base_path=path,
        base_text=text,
        base_config=base_config,
        schema=schema,
    )
    if spec.count() > MAX_RUNS:
        raise ConfigError(
            f"{origin}: {spec.count()} runs ({spec.points()} points x {len(controllers)} "
            f"controllers x {max(1, len(surfaces))} surfaces x {replicas} replicas): expected "
            f"at most {MAX_RUNS}; make the axes coarser"
        )
    return spec


def load_spec(path: str | Path) -> Spec:
    """Read and check a sweep spec file (a shipped spec's name under ``scenarios/sweeps`` too).

    Raises:
        ConfigError: the file cannot be read, is not TOML, or the spec is not valid.
    """
    file = spec_path(path)
    try:
        table = _read_toml(file)
    except ConfigError as error:  # the reader speaks of scenario files
        raise ConfigError(str(error).replace("scenario file", "sweep spec", 1)) from None
    return parse_spec(table, origin=str(path))


def shipped_specs() -> list[str]:
    """Return the names of the sweep specs shipped in ``scenarios/sweeps``."""
    from importlib import resources

    folder = resources.files("fr5_admittance") / "scenarios" / "sweeps"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def spec_path(name: str | Path) -> Path:
    """Return the path of a spec: a file, or a shipped spec's name."""
    candidate = Path(name)
    if candidate.suffix == ".toml" or candidate.exists() or "/" in str(name):
        return candidate
    names = shipped_specs()
    if str(name) not in names:
        close = difflib.get_close_matches(str(name), names, n=1)
        raise ConfigError(
            f"sweep spec {str(name)!r} does not exist: expected a .toml file or one of "
            + ", ".join(names)
            + (f"; did you mean {close[0]!r}?" if close else "")
        )
    from importlib import resources

    return Path(str(resources.files("fr5_admittance") / "scenarios" / "sweeps" / f"{name}.toml"))
