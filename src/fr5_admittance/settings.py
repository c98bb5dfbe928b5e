"""The settings shared by every scenario: one key, one meaning, in the 1-D and the arm runs.

Fragments of :class:`~fr5_admittance.config.Setting` declared once: the loop, the set force,
the contact, the surface's motion under the tool, the F/T sensor and the servo. The
controllers' own settings (``controller.*``, ``td.*``) come from the controller registry
(:func:`~fr5_admittance.control.registry.controller_settings`). The arm scenarios
(``sim/arm_settings.py``) and the paper's 1-D reproduction (``paper/settings.py``) build
their schemas from these, so ``servo.tau`` or ``surface.slope_rate`` mean the same thing in
both. Defaults are the paper's Section V.A values.
"""

from __future__ import annotations

from typing import Any

from ._checks import count, in_range, non_negative, positive
from .config import Setting, allows, setting
from .errors import InvalidParameter

__all__ = [
    "CONTACT",
    "LOG",
    "MAX_SEED",
    "MOTION",
    "SENSOR",
    "SERVO",
    "SETPOINT",
    "SIM",
    "SERVO_KINDS",
    "fraction_check",
    "non_negative_check",
    "positive_check",
    "range_check",
    "ticks_check",
]

#: Largest noise seed (numpy's generators take any non-negative integer; 32 bits is plenty).
MAX_SEED = 2**32 - 1
#: Joint / position servo models.
SERVO_KINDS = ("ideal", "lag")
#: The largest set force [N] a scenario may ask for: ten times a 5 kg cobot's payload force
#: class; beyond it the numbers mean nothing for polishing.
MAX_FORCE = 1e4
#: The stiffest contact [N/m] a scenario may have (steel on steel is ~1e9).
MAX_STIFFNESS = 1e9
#: Largest surface motion under the tool: rise rate [m/s] and sine amplitude [m] (beyond the
#: arm's reach in a second).
MAX_SLOPE_RATE = 1.0
MAX_SINE_AMPLITUDE = 0.5


@allows("> 0")
def positive_check(key: str, value: Any, unit: str) -> float:
    """``> 0``."""
    return positive(key, value, unit)


@allows(">= 0")
def non_negative_check(key: str, value: Any, unit: str) -> float:
    """``>= 0``."""
    return non_negative(key, value, unit)


@allows("a whole number >= 0")
def ticks_check(key: str, value: Any, unit: str) -> int:
    """A whole number of ticks ``>= 0``."""
    return count(key, value, 0)


@allows("(0, 1]")
def fraction_check(key: str, value: Any, unit: str) -> float:
    """A fraction in ``(0, 1]``."""
    return in_range(key, value, 0.0, 1.0, unit, low_open=True)


@allows("a whole number >= 1")
def _at_least_one(key: str, value: Any, unit: str) -> int:
    return count(key, value, 1)


@allows(f"a whole number in [0, {MAX_SEED}]")
def _seed(key: str, value: Any, unit: str) -> int:
    if not 0 <= value <= MAX_SEED:
        raise InvalidParameter(key, value, f"an integer in [0, {MAX_SEED}]")
    return value


def range_check(low: float, high: float, low_open: bool = False, high_open: bool = False):
    """A check of a number in ``[low, high]`` (ends open where asked)."""

    @allows(f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}")
    def check(key: str, value: Any, unit: str) -> float:
        return in_range(key, value, low, high, unit, low_open=low_open, high_open=high_open)

    return check


def _up_to(limit: float, low_open: bool = True):
    return range_check(0.0, limit, low_open)


def _within(limit: float):
    return range_check(-limit, limit)


#: The loop.
SIM: tuple[Setting, ...] = (
    setting(
        "sim.dt", 0.001, "s", "control period (the FR5's ServoJ is 8 ms)", range_check(0, 1, True)
    ),
    setting(
        "sim.steady_window",
        5.0,
        "s",
        "final window of the pressing phases for the steady-state band and RMS",
        positive_check,
    ),
    setting("sim.seed", 0, "", "seed of the sensor noise, in [0, 2^32 - 1]", _seed, kind="int"),
)
#: The set force.
SETPOINT: tuple[Setting, ...] = (
    setting(
        "setpoint.force",
        50.0,
        "N",
        f"desired pressing force (paper V.A: 50 N), in (0, {MAX_FORCE:g}]",
        _up_to(MAX_FORCE),
    ),
)
#: The contact along the normal.
CONTACT: tuple[Setting, ...] = (
    setting(
        "env.stiffness",
        6000.0,
        "N/m",
        f"mean contact stiffness (paper V.A), in (0, {MAX_STIFFNESS:g}]",
        _up_to(MAX_STIFFNESS),
    ),
    setting(
        "env.stiffness_amplitude",
        200.0,
        "N/m",
        "its sinusoidal variation (paper V.A)",
        non_negative_check,
    ),
    setting(
        "env.stiffness_period",
        8.0,
        "s",
        "period of the variation (paper: sin(pi t/4))",
        positive_check,
    ),
    setting("env.damping", 0.0, "N s/m", "contact damping along the normal", non_negative_check),
)
#: How the real part moves under the tool (the paper's slope and sine, in time).
MOTION: tuple[Setting, ...] = (
    setting(
        "surface.slope_rate",
        0.01,
        "m/s",
        f"rise rate of the slope under the tool (paper 1-D slope), in [-{MAX_SLOPE_RATE:g}, "
        f"{MAX_SLOPE_RATE:g}]",
        _within(MAX_SLOPE_RATE),
    ),
    setting(
        "surface.sine_amplitude",
        0.01,
        "m",
        f"sine amplitude (paper 1-D sine), in [0, {MAX_SINE_AMPLITUDE:g}]",
        _up_to(MAX_SINE_AMPLITUDE, low_open=False),
    ),
    setting(
        "surface.sine_period",
        2.0,
        "s",
        "sine period under the tool (paper 1-D sine)",
        positive_check,
    ),
)
#: The F/T sensor.
SENSOR: tuple[Setting, ...] = (
    setting("sensor.noise_std", 0.0, "N", "white noise on each force axis", non_negative_check),
    setting("sensor.bias", 0.0, "N", "constant bias on the force along the tool axis"),
    setting(
        "sensor.delay_ticks", 0, "ticks", "transport delay of the readings", ticks_check, "int"
    ),
    setting(
        "sensor.cutoff_hz", 0.0, "Hz", "first-order low-pass cut-off; 0 = none", non_negative_check
    ),
)
#: The position servo between the command and the tool.
SERVO: tuple[Setting, ...] = (
    setting("servo.kind", "ideal", "", "servo model", kind="str", choices=SERVO_KINDS),
    setting("servo.tau", 0.0, "s", "first-order lag time constant", range_check(0.0, 10.0)),
    setting("servo.delay_ticks", 0, "ticks", "transport delay of the command", ticks_check, "int"),
)
#: The log.
LOG: tuple[Setting, ...] = (
    setting(
        "log.every",
        1,
        "ticks",
        "keep one tick in this many in the log (the metrics still see every tick)",
        _at_least_one,
        kind="int",
    ),
    setting("log.csv", True, "", "also write the log as CSV (log.csv)", kind="bool"),
    setting(
        "log.plots",
        True,
        "",
        "also draw the force, path and joints figures (force.png, path.png, joints.png)",
        kind="bool",
    ),
)
