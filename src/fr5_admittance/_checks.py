"""Small argument checks shared by every constructor; each raises :class:`InvalidParameter`."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from .errors import InvalidParameter

__all__ = [
    "count",
    "finite",
    "finite_array",
    "in_range",
    "non_negative",
    "one_of",
    "positive",
]


def _as_float(name: str, value: object, allowed: str) -> float:
    if isinstance(value, bool):
        raise InvalidParameter(name, value, allowed, "a number, not a boolean")
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, allowed, "not a number") from None
    if not math.isfinite(number):
        raise InvalidParameter(name, value, allowed, "must be finite")
    return number


def finite(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a finite float."""
    return _as_float(name, value, f"a finite number{_unit(unit)}")


def positive(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a float > 0."""
    allowed = f"> 0{_unit(unit)}"
    number = _as_float(name, value, allowed)
    if number <= 0.0:
        raise InvalidParameter(name, value, allowed)
    return number


def non_negative(name: str, value: object, unit: str = "") -> float:
    """Return ``value`` as a float >= 0."""
    allowed = f">= 0{_unit(unit)}"
    number = _as_float(name, value, allowed)
    if number < 0.0:
        raise InvalidParameter(name, value, allowed)
    return number


def count(name: str, value: object, minimum: int = 1) -> int:
    """Return ``value`` as an int >= ``minimum`` (a whole number, not a bool)."""
    allowed = f"a whole number >= {minimum}"
    number = _as_float(name, value, allowed)
    if not number.is_integer() or number < minimum:
        raise InvalidParameter(name, value, allowed)
    return int(number)


def in_range(
    name: str,
    value: object,
    low: float,
    high: float,
    unit: str = "",
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a float inside [low, high] (ends open where asked)."""
    allowed = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{_unit(unit)}"
    number = _as_float(name, value, f"a number in {allowed}")
    too_low = number <= low if low_open else number < low
    too_high = number >= high if high_open else number > high
    if too_low or too_high:
        raise InvalidParameter(name, value, f"a number in {allowed}")
    return number


def one_of(name: str, value: object, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``."""
    options = list(choices)
    if value not in options:
        raise InvalidParameter(name, value, "one of " + ", ".join(repr(c) for c in options))
    return str(value)


def finite_array(name: str, value: object, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float array, all finite, with the given shape if one is given."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, "an array of numbers") from None
    if shape is not None and array.shape != shape:
        raise InvalidParameter(name, value, f"an array of shape {shape}", f"got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(name, value, "finite numbers", "contains NaN or inf")
    return array


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""
