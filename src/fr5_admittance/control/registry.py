"""The force controllers by name: ``controller.kind`` and ``--controller`` pick one here.

Each controller registers a name, a factory ``factory(settings, dt) -> ForceController``
(``settings`` maps dotted setting names to values, e.g. ``settings["controller.b"]``), the
settings it reads (they join every scenario's schema), and, where a theory exists, a
stability check run before any simulation. Any registered controller can be preceded by the
tracking differentiator: ``"TD+" + name`` shapes its setpoint (settings ``td.*``), and
followed by registered wrappers: ``name + "+ILC"`` learns across raster passes (a wrapper
adds to the inner controller's behaviour; the kind ``"TD+IAC+ILC"`` is IAC, wrapped by ILC,
with the TD in front).

Registering from outside the package::

    from fr5_admittance import register_controller
    register_controller("PI", lambda settings, dt: MyPI(settings["controller.kp"], dt),
                        settings=[Setting("controller.kp", 1e-4, unit="m/(N s)", ...)])
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..config import Setting
from ..errors import ConfigError, InvalidParameter
from ..registry import Registry
from .controller import ForceController

__all__ = [
    "CONTROLLERS",
    "TD_PREFIX",
    "ControllerEntry",
    "build_controller",
    "check_controller",
    "controller_kinds",
    "controller_settings",
    "kind_settings",
    "parse_kind",
    "register_controller",
    "register_shaper",
    "register_wrapper",
    "wrapper_names",
]

#: The prefix that puts the tracking differentiator in front of a controller.
TD_PREFIX = "TD+"

#: ``stability(settings, dt, (k_e_min, k_e_max), changed, dt_key)``: raise
#: ``UnstableSettings`` naming the setting at fault (``changed``: the setting names the user
#: set, named first; ``dt_key``: the setting that holds ``dt``, e.g. ``"sim.dt"``).
StabilityCheck = Callable[..., None]
Factory = Callable[[Mapping[str, Any], float], ForceController]


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller.

    Attributes:
        name: its ``controller.kind``.
        factory: ``factory(settings, dt) -> ForceController`` (a fresh controller).
        settings: the settings it reads (added to every scenario's schema).
        stability: its stability check, or ``None`` if no theory is known.
        doc: one line saying what it is (for ``--help``).
    """

    name: str
    factory: Factory
    settings: tuple[Setting, ...] = ()
    stability: StabilityCheck | None = None
    doc: str = ""


CONTROLLERS: Registry[ControllerEntry] = Registry(
    "controller", "controller.kind", "fr5_admittance.control"
)
#: The setpoint shaper: ``(wrap(settings, dt, controller) -> ForceController, settings)``.
_SHAPER: dict[str, Any] = {}
#: The wrappers a kind may end with: name -> ``(wrap(settings, dt, controller), settings, doc)``.
_WRAPPERS: dict[str, tuple[Callable[..., ForceController], tuple[Setting, ...], str]] = {}


def register_controller(
    name: str,
    factory: Factory,
    settings: Iterable[Setting] = (),
    stability: StabilityCheck | None = None,
    doc: str = "",
    replace: bool = False,
) -> ControllerEntry:
    """Register a force controller under ``name`` (see the module doc); return its entry."""
    if not callable(factory):
        raise ConfigError(f"controller {name!r}: factory {factory!r} is not callable")
    entry = ControllerEntry(name, factory, tuple(settings), stability, doc)
    return CONTROLLERS.register(name, entry, replace)


def register_shaper(wrap: Callable[..., ForceController], settings: Iterable[Setting]) -> None:
    """Register the setpoint shaper that ``TD+`` puts in front of a controller."""
    _SHAPER.update(wrap=wrap, settings=tuple(settings))


def register_wrapper(
    name: str,
    wrap: Callable[..., ForceController],
    settings: Iterable[Setting] = (),
    doc: str = "",
    replace: bool = False,
) -> None:
    """Register a wrapper ``wrap(settings, dt, controller) -> ForceController`` as ``+name``."""
    if not isinstance(name, str) or not name or "+" in name or name == TD_PREFIX[:-1]:
        raise ConfigError(f"wrapper name {name!r} is not allowed: expected a name without '+'")
    if name in _WRAPPERS and not replace:
        raise ConfigError(f"a wrapper named {name!r} is registered already (pass replace=True)")
    _WRAPPERS[name] = (wrap, tuple(settings), doc)


def wrapper_names() -> tuple[str, ...]:
    """Return the registered wrappers' names (each may end a kind: ``"IAC+ILC"``)."""
    CONTROLLERS.names()  # the built-in wrappers register as their modules are imported
    return tuple(_WRAPPERS)


def controller_kinds() -> tuple[str, ...]:
    """Return every selectable kind: each registered name, then each with ``TD+`` before it.

    (Any of them may also end with registered wrappers, ``+ILC``: see :func:`parse_kind`.)
    """
    names = CONTROLLERS.names()
    return names + tuple(TD_PREFIX + n for n in names)


def parse_kind(kind: str) -> tuple[bool, str, tuple[str, ...]]:
    """Split ``[TD+]NAME[+WRAPPER ...]`` into (shaped, name, wrappers); refuse unknown parts.

    Raises:
        ConfigError: the name is not a registered controller, or a wrapper is unknown.
    """
    if not isinstance(kind, str):
        raise ConfigError(f"controller.kind = {kind!r} is not allowed: expected a string")
    shaped = kind.startswith(TD_PREFIX)
    name, *wrappers = (kind.removeprefix(TD_PREFIX) if shaped else kind).split("+")
    known = wrapper_names()
    if name not in CONTROLLERS:
        kinds = controller_kinds()
        same_case = [k for k in kinds if k.lower() == kind.lower()]
        close = same_case or difflib.get_close_matches(kind, list(kinds), n=1)
        wrapped = f"; each may end with a wrapper: +{', +'.join(known)}" if known else ""
        raise ConfigError(
            f"controller.kind = {kind!r} is not allowed: expected a registered controller: "
            + ", ".join(kinds)
            + wrapped
            + (f" (did you mean {close[0]!r}?)" if close else "")
        )
    for wrapper in wrappers:
        if wrapper not in known:
            raise ConfigError(
                f"controller.kind = {kind!r} is not allowed: {wrapper!r} is not a registered "
                "wrapper (expected one of " + ", ".join(repr(w) for w in known) + ")"
            )
    return shaped, name, tuple(wrappers)


def _entry(kind: str) -> tuple[ControllerEntry, bool]:
    shaped, name, _ = parse_kind(kind)
    return CONTROLLERS.get(name), shaped


def build_controller(kind: str, settings: Mapping[str, Any], dt: float) -> ForceController:
    """Return a fresh controller of ``kind`` (``"TD+"`` prefix allowed) for the settings.

    Raises:
        InvalidParameter: a setting the controller refuses, named as the scenario's setting
            (``controller.sigma``, ``td.r0``, ``sim.dt``) even where its constructor names
            its own argument.
    """
    shaped, name, wrappers = parse_kind(kind)
    entry = CONTROLLERS.get(name)
    try:
        controller = entry.factory(settings, dt)
        for wrapper in wrappers:
            controller = _WRAPPERS[wrapper][0](settings, dt, controller)
        if shaped:
            controller = _SHAPER["wrap"](settings, dt, controller)
    except InvalidParameter as error:
        if "." in error.name:
            raise
        prefix = "td." if error.name in ("r0", "h0", "r0_unit") else "controller."
        name = "sim.dt" if error.name == "dt" else prefix + error.name
        raise InvalidParameter(name, error.value, error.allowed, error.hint) from None
    return controller


def check_controller(
    kind: str,
    settings: Mapping[str, Any],
    dt: float,
    stiffness: tuple[float, float],
    changed: Iterable[str] = (),
    dt_key: str = "sim.dt",
) -> bool:
    """Run ``kind``'s stability check, if it has one; return whether one ran.

    The TD does not change a loop's stability (it shapes the setpoint only), so ``TD+X`` is
    checked as ``X``; a wrapper's own settings are checked by their ranges, and ``X+ILC`` is
    checked as ``X`` (each pass runs on ``X``'s loop).

    Args:
        kind: the controller kind.
        settings: the run's settings.
        dt: the control period [s].
        stiffness: smallest and largest contact stiffness the run can meet [N/m].
        changed: the setting names the user set (the message names those first).
        dt_key: the setting that holds ``dt``.

    Raises:
        UnstableSettings: the check found the loop unstable (naming the setting at fault).
    """
    entry, _ = _entry(kind)
    if entry.stability is None:
        return False
    entry.stability(settings, dt, stiffness, tuple(changed), dt_key)
    return True


def controller_settings() -> list[Setting]:
    """Return the settings of every registered controller and of the shaper (no repeats)."""
    seen = {setting.key: setting for setting in CONTROLLERS.settings()}
    for setting in _SHAPER.get("settings", ()):
        seen.setdefault(setting.key, setting)
    for _, settings, _ in _WRAPPERS.values():
        for setting in settings:
            seen.setdefault(setting.key, setting)
    return list(seen.values())


def kind_settings(kind: str) -> tuple[Setting, ...]:
    """Return the settings a kind reads: its controller's, its wrappers', the TD's if shaped."""
    shaped, name, wrappers = parse_kind(kind)
    keys = list(CONTROLLERS.get(name).settings)
    for wrapper in wrappers:
        keys.extend(_WRAPPERS[wrapper][1])
    if shaped:
        keys.extend(_SHAPER.get("settings", ()))
    return tuple(keys)
