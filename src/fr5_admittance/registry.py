"""Named registries: controllers, surfaces and plants each add themselves by name.

A registry maps a name to an entry (a builder, its settings, ...). Built-in entries register
themselves when their module is imported, and a registry imports every module of its home
package the first time it is read, so adding a controller, a surface or a plant is one new
module and nothing else. Code outside the package registers at run time
(``fr5_admittance.register_controller(...)``); packages installed beside ours can do so from
an entry point in the group ``fr5_admittance.plugins`` (loaded on first use as well).
"""

from __future__ import annotations

import difflib
import importlib
import pkgutil
from collections.abc import Iterator
from importlib import metadata
from typing import Any, Generic, TypeVar

from .errors import ConfigError

__all__ = ["PLUGIN_GROUP", "Registry", "load_plugins", "version"]

T = TypeVar("T")

#: Entry-point group of plugins: each entry point is a module (or callable) that registers.
PLUGIN_GROUP = "fr5_admittance.plugins"

_version = 0
_plugins_loaded = False


def version() -> int:
    """Return a counter that grows whenever any registry changes (for caches)."""
    return _version


def load_plugins() -> None:
    """Import the installed plugins of :data:`PLUGIN_GROUP` (once)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for point in metadata.entry_points(group=PLUGIN_GROUP):
        loaded = point.load()
        if callable(loaded):
            loaded()


class Registry(Generic[T]):
    """Entries by name, filled by their modules and by users.

    Args:
        what: what an entry is, for messages (e.g. ``"controller"``).
        setting: the setting that names an entry (e.g. ``"controller.kind"``).
        home: the package whose modules register the built-in entries.
    """

    def __init__(self, what: str, setting: str, home: str) -> None:
        self.what = what
        self.setting = setting
        self.home = home
        self._entries: dict[str, T] = {}
        self._discovered = False

    def _discover(self) -> None:
        if self._discovered:
            return
        self._discovered = True
        package = importlib.import_module(self.home)
        for info in pkgutil.iter_modules(package.__path__, self.home + "."):
            importlib.import_module(info.name)
        load_plugins()

    def register(self, name: str, entry: T, replace: bool = False) -> T:
        """Add ``entry`` under ``name``; a second entry of a name needs ``replace``.

        The built-in entries are discovered first, so the order of the entries (and of their
        settings) does not depend on which module happened to be imported first.
        """
        global _version
        self._discover()
        if not isinstance(name, str) or not name or "+" in name or name != name.strip():
            raise ConfigError(
                f"{self.what} name {name!r} is not allowed: expected a non-empty name "
                "without '+' or surrounding spaces"
            )
        if name in self._entries and not replace:
            raise ConfigError(
                f"a {self.what} named {name!r} is registered already (pass replace=True)"
            )
        self._entries[name] = entry
        _version += 1
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (tests, notebooks)."""
        global _version
        self._entries.pop(name, None)
        _version += 1

    def names(self) -> tuple[str, ...]:
        """Return the registered names, in registration order."""
        self._discover()
        return tuple(self._entries)

    def get(self, name: str) -> T:
        """Return the entry of ``name``, or raise one clear :class:`ConfigError`."""
        self._discover()
        entry = self._entries.get(name)
        if entry is None:
            close = difflib.get_close_matches(str(name), list(self._entries), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(
                f"{self.setting} = {name!r} is not allowed: expected one of "
                + ", ".join(repr(n) for n in self._entries)
                + hint
            )
        return entry

    def settings(self) -> list:
        """Return the ``settings`` of every entry, each key once (the first entry's wins)."""
        seen: dict[str, Any] = {}
        for entry in self:
            for setting in getattr(entry, "settings", ()):
                seen.setdefault(setting.key, setting)
        return list(seen.values())

    def __iter__(self) -> Iterator[T]:
        self._discover()
        return iter(list(self._entries.values()))

    def __contains__(self, name: object) -> bool:
        self._discover()
        return name in self._entries
