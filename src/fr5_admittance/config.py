"""Scenario settings: TOML files plus ``--set key=value`` overrides, checked against a schema.

A :class:`Schema` lists every allowed dotted key (``controller.b``) with its type, default,
unit and an optional check. Loading flattens the TOML tables to dotted keys, applies the
overrides in order, and reports the first problem as a :class:`ConfigError` that names the key,
the value and what is allowed (with a "did you mean" suggestion for unknown keys).
"""

from __future__ import annotations

import difflib
import math
import stat
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import ConfigError, InvalidParameter

__all__ = [
    "PAPER_SETTINGS",
    "Config",
    "Schema",
    "Setting",
    "allows",
    "flatten",
    "setting",
    "scenario_names",
    "scenario_path",
]

_KINDS: dict[str, tuple[type, ...]] = {
    "float": (int, float),
    "int": (int,),
    "str": (str,),
    "bool": (bool,),
    "floats": (list, tuple),
}
#: Largest scenario file read [bytes]: a scenario is a few kB; anything bigger is not one.
MAX_SCENARIO_BYTES = 1 << 20


@dataclass(frozen=True)
class Setting:
    """One allowed key of a scenario.

    Attributes:
        key: dotted name, e.g. ``"controller.b"``.
        default: value used when neither the file nor an override sets it.
        kind: ``"float"``, ``"int"``, ``"str"``, ``"bool"`` or ``"floats"`` (a list of
            finite numbers, e.g. a joint configuration).
        unit: SI unit shown in messages and ``--help``, e.g. ``"N s/m"``.
        doc: one line saying what the setting does.
        check: optional ``check(key, value) -> value`` raising :class:`InvalidParameter`.
        choices: allowed values for a ``str`` setting.
        allowed: what is allowed, in words (for listings; ``""``: worked out from the kind,
            the choices and the check).
    """

    key: str
    default: Any
    kind: str = "float"
    unit: str = ""
    doc: str = ""
    check: Callable[[str, Any], Any] | None = None
    choices: tuple[str, ...] = ()
    allowed: str = ""

    def describe_allowed(self) -> str:
        """Return what the setting allows, in words (e.g. ``"> 0"``, ``"one of 'a', 'b'"``)."""
        if self.allowed:
            return self.allowed
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        text = getattr(self.check, "allowed", "")
        if text:
            return text
        return {
            "float": "any number",
            "int": "any integer",
            "str": "text",
            "bool": "true or false",
            "floats": "a list of numbers",
        }[self.kind]

    def convert(self, value: Any, origin: str) -> Any:
        """Return ``value`` checked and converted for this setting, or raise ConfigError."""
        accepted = _KINDS[self.kind]
        is_bool = isinstance(value, bool)
        if (is_bool and self.kind != "bool") or not isinstance(value, accepted):
            raise ConfigError(
                f"{origin}: {self.key} = {value!r} has the wrong type: expected {self._what()}"
            )
        if self.kind == "float":
            value = float(value)
            if not math.isfinite(value):
                raise ConfigError(
                    f"{origin}: {self.key} = {value!r} is not allowed: expected a finite "
                    f"number{self._unit()}"
                )
        if self.kind == "floats":
            numbers = [v for v in value if not isinstance(v, bool) and isinstance(v, int | float)]
            if len(numbers) != len(value) or not all(math.isfinite(v) for v in numbers):
                raise ConfigError(
                    f"{origin}: {self.key} = {value!r} is not allowed: expected a list of "
                    f"finite numbers{self._unit()}"
                )
            value = tuple(float(v) for v in numbers)
        if self.choices and value not in self.choices:
            raise ConfigError(
                f"{origin}: {self.key} = {value!r} is not allowed: expected one of "
                + ", ".join(repr(c) for c in self.choices)
            )
        if self.check is not None:
            try:
                value = self.check(self.key, value)
            except InvalidParameter as error:
                raise ConfigError(f"{origin}: {error}") from None
        return value

    def _what(self) -> str:
        names = {
            "float": "a number",
            "int": "an integer",
            "str": "a string",
            "bool": "true/false",
            "floats": "a list of numbers",
        }
        return names[self.kind] + self._unit()

    def _unit(self) -> str:
        return f" [{self.unit}]" if self.unit else ""


def setting(
    key: str,
    default: Any,
    unit: str = "",
    doc: str = "",
    check: Callable[[str, Any, str], Any] | None = None,
    kind: str = "float",
    choices: Iterable[str] = (),
) -> Setting:
    """Declare one :class:`Setting`; ``check(key, value, unit)`` is given the setting's unit.

    What the check allows, in words, is taken from its ``allowed`` attribute (see
    :func:`allows`).
    """
    bound = None if check is None else (lambda k, v: check(k, v, unit))
    allowed = getattr(check, "allowed", "") if check is not None else ""
    return Setting(key, default, kind, unit, doc, bound, tuple(choices), allowed)


def allows(text: str) -> Callable[[Callable], Callable]:
    """Mark a check function with what it allows, in words (``@allows("> 0")``)."""

    def mark(check: Callable) -> Callable:
        check.allowed = text  # type: ignore[attr-defined]
        return check

    return mark


class Config(Mapping[str, Any]):
    """Checked settings, a read-only mapping from dotted key to value."""

    def __init__(self, values: Mapping[str, Any], sources: Mapping[str, str]) -> None:
        self._values = dict(values)
        self.sources = dict(sources)

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def section(self, prefix: str) -> dict[str, Any]:
        """Return ``{name: value}`` for every key ``prefix.name`` (one level)."""
        start = prefix + "."
        return {k[len(start) :]: v for k, v in self._values.items() if k.startswith(start)}

    def as_nested(self) -> dict[str, Any]:
        """Return the settings as nested tables, the shape of a TOML scenario."""
        nested: dict[str, Any] = {}
        for key, value in self._values.items():
            *tables, name = key.split(".")
            node = nested
            for table in tables:
                node = node.setdefault(table, {})
            node[name] = value
        return nested


class Schema:
    """The allowed keys of one kind of scenario.

    Args:
        settings: the settings every scenario of this kind has.
        providers: callables returning more settings, asked again whenever a registry
            changes (the settings of the registered controllers, surfaces and plants).
        other: ``other() -> (schema, where)``: the other kind of scenario, whose keys an
            unknown key is looked up in so the error can say where it belongs (``where``,
            e.g. "a whole-arm setting: fr5-admittance polish takes it").
    """

    def __init__(
        self,
        settings: Iterable[Setting],
        providers: Iterable[Callable[[], Iterable[Setting]]] = (),
        other: Callable[[], tuple[Schema, str]] | None = None,
    ) -> None:
        self._other = other
        self._static: dict[str, Setting] = {}
        for setting in settings:
            if setting.key in self._static:
                raise ValueError(f"duplicate setting {setting.key!r}")
            self._static[setting.key] = setting
        self._providers = tuple(providers)
        self._merged: tuple[int, dict[str, Setting]] | None = None

    @property
    def settings(self) -> dict[str, Setting]:
        """Every allowed key, by name: the schema's own, then the providers'."""
        if not self._providers:
            return self._static
        from .registry import version

        if self._merged is None or self._merged[0] != version():
            merged = dict(self._static)
            for provider in self._providers:
                for setting in provider():
                    merged.setdefault(setting.key, setting)
            self._merged = (version(), merged)
        return self._merged[1]

    def defaults(self) -> Config:
        """Return every setting at its default."""
        return self.load()

    def load(
        self,
        path: str | Path | None = None,
        overrides: Sequence[str] = (),
        values: Mapping[str, Any] | None = None,
        options: Mapping[str, tuple[str, Any]] | None = None,
    ) -> Config:
        """Return the defaults, updated by a TOML file, a mapping, ``key=value`` strings, options.

        ``options``: ``{key: (option, value)}``, settings given by a command-line option of
        their own (``--controller``); an error names the option as the user typed it.
        """
        merged = {key: s.default for key, s in self.settings.items()}
        sources = {key: "default" for key in self.settings}
        if path is not None:
            origin = str(path)
            table = _read_toml(Path(path))
            if not table:  # an empty file (or only comments) is a mistake, not "the defaults"
                raise ConfigError(
                    f"scenario file {origin!r} holds no settings: expected tables such as "
                    "[controller] or [path] (`fr5-admittance settings` lists every key)"
                )
            for key, value in flatten(table).items():
                merged[key] = self._setting(key, origin).convert(value, origin)
                sources[key] = origin
        for key, value in (values or {}).items():
            merged[key] = self._setting(key, "values").convert(value, "values")
            sources[key] = "values"
        for text in overrides:
            key, value = parse_override(text)
            origin = f"--set {text}"
            merged[key] = self._setting(key, origin).convert(value, origin)
            sources[key] = "--set"
        for key, (option, value) in (options or {}).items():
            origin = f"{option} {value}"
            merged[key] = self._setting(key, origin).convert(value, origin)
            sources[key] = option
        return Config(merged, sources)

    def _setting(self, key: str, origin: str) -> Setting:
        setting = self.settings.get(key)
        if setting is None:
            close = difflib.get_close_matches(key, list(self.settings), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            if self._other is not None:
                schema, where = self._other()
                if key in schema.settings:
                    hint = f" here: it is {where}"
            raise ConfigError(f"{origin}: unknown setting {key!r}{hint}")
        return setting

    def describe(self) -> str:
        """Return one line per setting: key, default, unit and doc."""
        lines = []
        for s in self.settings.values():
            unit = f" [{s.unit}]" if s.unit else ""
            lines.append(f"{s.key} = {s.default!r}{unit}  {s.doc}".rstrip())
        return "\n".join(lines)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key=value``; the value is read as a TOML value, else taken as a string."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected key=value, e.g. --set controller.b=125")
    key, raw = (part.strip() for part in text.split("=", 1))
    if not key:
        raise ConfigError(f"--set {text!r}: the key is empty")
    if raw == "":
        raise ConfigError(f"--set {text!r}: the value for {key!r} is empty")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    if isinstance(value, str) and raw.lower() in {"nan", "+nan", "-nan", "inf", "+inf", "-inf"}:
        value = float(raw)
    return key, value


def _read_toml(path: Path) -> dict[str, Any]:
    """Return the tables of a TOML scenario file, or raise one ConfigError saying why not."""
    name = repr(str(path))
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ConfigError(f"scenario file {name} does not exist") from None
    except OSError as error:
        raise ConfigError(f"scenario file {name} cannot be read: {error.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise ConfigError(f"scenario file {name} is a directory: expected a TOML file")
    if not stat.S_ISREG(info.st_mode):  # a FIFO or a device would block or never end
        raise ConfigError(f"scenario file {name} is not a regular file: expected a TOML file")
    if info.st_size > MAX_SCENARIO_BYTES:
        raise ConfigError(
            f"scenario file {name} holds {info.st_size} bytes: expected a TOML scenario of "
            f"at most {MAX_SCENARIO_BYTES} bytes"
        )
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ConfigError(f"scenario file {name} cannot be read: {error.strerror}") from None
    try:
        text = data.decode("utf-8-sig")  # a UTF-8 byte-order mark is harmless
    except UnicodeDecodeError as error:
        raise ConfigError(
            f"scenario file {name} is not UTF-8 text (byte {error.start} is "
            f"0x{data[error.start]:02x}): expected a TOML file in UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"scenario file {name} is not valid TOML: {error}") from None
    except RecursionError:
        raise ConfigError(
            f"scenario file {name} nests its tables too deeply: expected a TOML scenario"
        ) from None


def flatten(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Return ``{"table.key": value}`` from nested tables (the inverse of ``as_nested``)."""
    flat: dict[str, Any] = {}
    for name, value in table.items():
        key = f"{prefix}{name}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, key + "."))
        else:
            flat[key] = value
    return flat


#: The shipped settings of the 1-D paper reproduction (``fr5-admittance paper``), which are
#: not a whole-arm scenario.
PAPER_SETTINGS = "paper"


def scenario_names(arm: bool = False) -> list[str]:
    """Return the names of the scenarios shipped with the package (``arm``: arm ones only)."""
    folder = resources.files("fr5_admittance") / "scenarios"
    names = sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))
    return [n for n in names if n != PAPER_SETTINGS] if arm else names


def scenario_path(name: str, arm: bool = False) -> Path:
    """Return the path of a shipped scenario by name, or ``name`` itself if it is a file.

    Args:
        name: a shipped scenario's name, or the path of a TOML file (any existing path, or
            any name ending in ``.toml``, is taken as a file; reading it checks it).
        arm: only whole-arm scenarios (``polish``): the paper's 1-D settings are refused
            with a message that names the command they belong to.
    """
    candidate = Path(name)
    try:
        exists = candidate.exists()
    except OSError as error:  # a name longer than the file system takes, say
        raise ConfigError(f"scenario {name[:60]!r}... cannot be a file: {error.strerror}") from None
    if candidate.suffix == ".toml" or exists or "/" in name:
        return candidate
    if arm and name == PAPER_SETTINGS:
        raise ConfigError(
            f"scenario {name!r} holds the settings of the 1-D paper reproduction: run "
            "`fr5-admittance paper` for it; the whole-arm scenarios are "
            + ", ".join(scenario_names(arm=True))
        )
    names = scenario_names(arm)
    if name not in names:
        close = difflib.get_close_matches(name, names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ConfigError(
            f"scenario {name!r} does not exist: expected a .toml file or one of "
            + ", ".join(names)
            + hint
        )
    return Path(str(resources.files("fr5_admittance") / "scenarios" / f"{name}.toml"))
