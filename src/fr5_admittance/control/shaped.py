"""Setpoint shaping by composition: a tracking differentiator in front of any controller."""

from __future__ import annotations

from ..config import setting
from ..errors import InvalidParameter
from ..settings import non_negative_check, positive_check
from .controller import ForceController, uses_estimate
from .registry import register_shaper
from .td import R0_UNITS, TrackingDifferentiator

__all__ = ["TD_SETTINGS", "SetpointShapedController"]

#: Largest relative mismatch of the TD and controller periods treated as equal (float noise).
_DT_MATCH_RTOL = 1e-9


class SetpointShapedController:
    """Feeds ``shaper.step(f_desired)`` to ``controller`` as its setpoint (TD+AAC, TD+AC).

    Args:
        shaper: the tracking differentiator; its period must equal the controller's.
        controller: any :class:`ForceController` (AC, AAC, ...); if it reads the contact
            estimate (``observe``), so does the shaped controller (the estimate goes to it).

    Attributes:
        name: ``"TD+"`` followed by the inner controller's name.
        shaper: the TD.
        controller: the inner controller.
    """

    def __init__(self, shaper: TrackingDifferentiator, controller: ForceController) -> None:
        if abs(shaper.dt - controller.dt) > _DT_MATCH_RTOL * controller.dt:
            raise InvalidParameter(
                "shaper.dt", shaper.dt, f"the controller's period {controller.dt!r} [s]"
            )
        self.shaper = shaper
        self.controller = controller
        self.name = "TD+" + controller.name
        self._initial = shaper.value
        if uses_estimate(controller):  # the inner controller reads the contact estimate
            self.observe = controller.observe

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.controller.dt

    @property
    def e(self) -> float:
        """Correction along the outward normal [m]."""
        return self.controller.e

    @property
    def e_dot(self) -> float:
        """Rate of the correction [m/s]."""
        return self.controller.e_dot

    @property
    def setpoint(self) -> float:
        """Shaped setpoint used at the last tick [N]."""
        return self.controller.setpoint

    def reset(self) -> None:
        """Reset the inner controller and restart the TD from its initial value at rest."""
        self.shaper.reset(self._initial, 0.0)
        self.controller.reset()

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick; return the inner controller's correction ``e`` [m]."""
        return self.controller.step(self.shaper.step(f_desired), f_measured)

    def realised(self, e_realised: float) -> None:
        """Forward the realised correction [m] to the inner controller's anti-windup."""
        self.controller.realised(e_realised)

    def restart(self, f_measured: float) -> None:
        """Touch-down: the TD shapes the setpoint from the force felt, ``f_measured`` [N]."""
        self.shaper.reset(value=f_measured)
        self.controller.restart(f_measured)


#: The tracking differentiator's settings (``TD+`` controllers).
TD_SETTINGS = (
    setting("td.r0", 500.0, "", "TD speed factor, in td.r0_unit", positive_check),
    setting("td.r0_unit", "N/s^2", "", "unit of td.r0", kind="str", choices=R0_UNITS),
    setting(
        "td.h0",
        0.0,
        "s",
        "TD filter factor; 0 = the control period",
        non_negative_check,
    ),
)


def _shaped(settings, dt: float, controller: ForceController) -> SetpointShapedController:
    shaper = TrackingDifferentiator(
        settings["td.r0"], dt, h0=settings["td.h0"] or None, r0_unit=settings["td.r0_unit"]
    )
    return SetpointShapedController(shaper, controller)


register_shaper(_shaped, TD_SETTINGS)
