"""Lazy package attributes: a name is imported from its module on first use.

Keeps ``import fr5_admittance`` (and its sub-packages) light, so the command line starts and
answers Ctrl-C at once, while ``from fr5_admittance.stack import ControllerStack`` works.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_getattr(package: str, homes: Mapping[str, str]) -> Callable[[str], Any]:
    """Return a module ``__getattr__`` that imports ``name`` from ``package.homes[name]``."""

    def __getattr__(name: str) -> Any:
        if name in homes:
            return getattr(importlib.import_module(f"{package}.{homes[name]}"), name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
