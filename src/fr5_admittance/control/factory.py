"""Build a controller by name: ``"AC"``, ``"AAC"``, ``"TD+AAC"`` or ``"TD+AC"``."""

from __future__ import annotations

from .._checks import one_of
from ..errors import InvalidParameter
from .adaptive import AdaptiveAdmittanceController
from .admittance import AdmittanceController
from .controller import ForceController
from .shaped import SetpointShapedController
from .td import TrackingDifferentiator

__all__ = ["CONTROLLER_KINDS", "make_controller"]

#: Names accepted by :func:`make_controller`.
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
    """Return a fresh controller of the given kind.

    Settings a kind does not use are ignored (``sigma``/``ki`` for AC, ``r0``/``h0`` without a
    TD), so one settings set can build every kind for a comparison.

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
    try:
        return _build(kind, m, b, dt, k, sigma, ki, r0, h0, r0_unit)
    except InvalidParameter as error:
        # name the scenario setting, not the constructor's argument
        prefix = "td." if error.name in ("r0", "h0") else "controller."
        name = "sim.dt" if error.name == "dt" else prefix + error.name
        if "." in error.name:
            raise
        raise InvalidParameter(name, error.value, error.allowed, error.hint) from None


def _build(kind, m, b, dt, k, sigma, ki, r0, h0, r0_unit) -> ForceController:
    inner_kind = kind.removeprefix("TD+")
    inner: ForceController
    if inner_kind == "AAC":
        inner = AdaptiveAdmittanceController(m, b, dt, sigma=sigma, ki=ki, k=k)
    else:
        inner = AdmittanceController(m, b, dt, k=k)
    if inner_kind == kind:
        return inner
    if r0 is None:
        raise InvalidParameter("r0", r0, f"a TD speed factor > 0 [{r0_unit}] for {kind!r}")
    shaper = TrackingDifferentiator(r0, dt, h0=h0, r0_unit=r0_unit)
    return SetpointShapedController(shaper, inner)
