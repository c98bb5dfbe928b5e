"""Build the paper's controllers from explicit arguments: AC, AAC, TD+AC, TD+AAC."""

from __future__ import annotations

from .._checks import one_of
from ..errors import InvalidParameter
from . import adaptive, admittance, shaped  # noqa: F401  (they register AC, AAC and the TD)
from .controller import ForceController
from .registry import TD_PREFIX, build_controller

__all__ = ["CONTROLLER_KINDS", "make_controller"]

#: The paper's controllers, the kinds :func:`make_controller` builds.
CONTROLLER_KINDS = ("AC", "AAC", "TD+AAC", "TD+AC")


def make_controller(
    kind: str,
    *,
    m: float,
    b: float,
    dt: float,
    k: float = 0.0,
    sigma: float | None = None,
    ki: float | None = None,
    r0: float | None = None,
    h0: float | None = None,
    r0_unit: str = "N/s^2",
) -> ForceController:
    """Return a fresh AC, AAC, TD+AC or TD+AAC from explicit arguments.

    Settings a kind does not use are ignored (``sigma``/``ki`` for AC, ``r0``/``h0`` without a
    TD), so one settings set can build every kind for a comparison. (Any registered kind is
    built from scenario settings by :func:`~.registry.build_controller`.)

    Args:
        kind: one of :data:`CONTROLLER_KINDS`.
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        k: virtual stiffness [N/m].
        sigma: AAC adaptation rate per tick [-] (or give ``ki``).
        ki: AAC integral gain [1/s] (or give ``sigma``).
        r0: TD speed factor, in ``r0_unit``; required for the TD kinds.
        h0: TD filter factor [s]; defaults to ``dt``.
        r0_unit: ``"N/s^2"`` or ``"per_sample"``.

    Raises:
        InvalidParameter: unknown kind, or a missing / bad setting, named as the scenario's
            setting (``controller.sigma``, ``td.r0``, ``sim.dt``, ...).
    """
    one_of("controller.kind", kind, CONTROLLER_KINDS)
    if kind.startswith(TD_PREFIX) and r0 is None:
        raise InvalidParameter("td.r0", r0, f"a TD speed factor > 0 [{r0_unit}] for {kind!r}")
    if kind.endswith("AAC") and (sigma is None) == (ki is None):
        raise InvalidParameter(
            "controller.sigma", sigma, "exactly one of sigma [-] or ki [1/s]", f"got ki = {ki!r}"
        )
    settings = {
        "controller.m": m,
        "controller.b": b,
        "controller.k": k,
        "controller.sigma": sigma,
        "controller.ki": ki or 0.0,
        "td.r0": r0,
        "td.h0": h0 or 0.0,
        "td.r0_unit": r0_unit,
    }
    return build_controller(kind, settings, dt)
