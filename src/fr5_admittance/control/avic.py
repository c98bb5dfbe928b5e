"""Adaptive variable impedance control (AVIC; Duan et al., Robotics and Autonomous Systems 2018).

The paper's AAC acts on the tool's own motion: on a moving surface its correction must lag
the surface to build the force error that drives it. Duan et al. write the same adaptive law
on the motion RELATIVE to the surface, using the surface's estimated velocity and
acceleration (from the online estimate):

    m (e'' - x_e'') + b (e' - x_e' + phi) + k e = F - F_d,   phi += sigma (F_d - F) / b

(``phi`` updated with the previous tick's error, as in AAC). With ``x_e' = x_e'' = 0`` this is
AAC exactly. With the true surface motion, the loop the force sees is AAC's on a still
surface, so its stability is AAC's (the same exact discrete check), whatever the surface does.
Out of contact the estimate gives no surface motion and AVIC is AAC.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .adaptive import ADAPTATION_SETTINGS, AdaptiveAdmittanceController, _adaptive
from .admittance import ADMITTANCE_SETTINGS
from .registry import register_controller
from .stability import admittance_stability

if TYPE_CHECKING:
    from ..estimation import ContactEstimate

__all__ = ["AdaptiveVariableImpedanceController"]


class AdaptiveVariableImpedanceController(AdaptiveAdmittanceController):
    """AAC on the motion relative to the estimated surface (see the module doc).

    Arguments and attributes as :class:`~.adaptive.AdaptiveAdmittanceController`, plus:

    Attributes:
        name: ``"AVIC"``.
        surface_rate: the surface's rate ``x_e'`` [m/s] used at the last tick.
        surface_accel: its acceleration ``x_e''`` [m/s^2].
    """

    name = "AVIC"

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.surface_rate = 0.0
        self.surface_accel = 0.0

    def reset(self) -> None:
        """Return to rest, forget the integral and the surface's motion."""
        super().reset()
        self.surface_rate = 0.0
        self.surface_accel = 0.0

    def observe(self, estimate: ContactEstimate) -> None:
        """Take the surface's motion from the estimate (none out of contact)."""
        if estimate.in_contact:
            self.surface_rate = estimate.surface_rate
            self.surface_accel = estimate.surface_accel
        else:
            self.surface_rate = self.surface_accel = 0.0

    def _advance(self, drive: float) -> float:
        """Integrate ``m (e'' - x_e'') = drive + b x_e' - b e' - k e`` over one tick [N]."""
        e_dd = (
            self.surface_accel
            + (drive + self.b * (self.surface_rate - self.e_dot) - self.k * self.e) / self.m
        )
        self.e_dot += self.dt * e_dd
        self.e += self.dt * self.e_dot
        return self.e


def _avic(settings, dt: float) -> AdaptiveVariableImpedanceController:
    aac = _adaptive(settings, dt)
    return AdaptiveVariableImpedanceController(aac.m, aac.b, dt, sigma=aac.sigma, k=aac.k)


register_controller(
    "AVIC",
    _avic,
    ADMITTANCE_SETTINGS + ADAPTATION_SETTINGS,
    admittance_stability(adaptive=True),
    "adaptive variable impedance (Duan et al. 2018): AAC relative to the estimated surface motion",
)
