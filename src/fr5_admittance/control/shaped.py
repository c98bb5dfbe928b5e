"""Setpoint shaping by composition: a tracking differentiator in front of any controller."""

from __future__ import annotations

from ..errors import InvalidParameter
from .controller import ForceController
from .td import TrackingDifferentiator

__all__ = ["SetpointShapedController"]

#: Largest relative mismatch of the TD and controller periods treated as equal (float noise).
_DT_MATCH_RTOL = 1e-9


class SetpointShapedController:
    """Feeds ``shaper.step(f_desired)`` to ``controller`` as its setpoint (TD+AAC, TD+AC).

    Args:
        shaper: the tracking differentiator; its period must equal the controller's.
        controller: any :class:`ForceController` (AC, AAC, ...).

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
