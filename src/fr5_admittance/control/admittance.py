"""Admittance control (AC, paper eq. 2 and 8): ``m e'' + b e' + k e = F - F_d``."""

from __future__ import annotations

from .._checks import finite, non_negative, positive
from ..config import setting
from ..settings import non_negative_check, positive_check
from .registry import register_controller
from .stability import admittance_stability

__all__ = ["ADMITTANCE_SETTINGS", "AdmittanceController"]


class AdmittanceController:
    """Admittance controller, integrated with semi-implicit Euler once per tick.

    Per tick: ``e_dd = (F - F_d - b*e_dot - k*e)/m``, ``e_dot += dt*e_dd``, ``e += dt*e_dot``.
    With ``k = 0`` (the paper's choice, eq. 7) it reaches ``F = F_d`` on a fixed surface for any
    surface position and stiffness.

    Args:
        m: virtual mass [kg], > 0.
        b: virtual damping [N s/m], > 0.
        dt: control period [s], > 0.
        k: virtual stiffness [N/m], >= 0.

    Attributes:
        name: ``"AC"``.
        e: correction along the outward normal [m].
        e_dot: its rate [m/s].
        setpoint: force setpoint used at the last tick [N].
    """

    name = "AC"

    def __init__(self, m: float, b: float, dt: float, k: float = 0.0) -> None:
        self.m = positive("m", m, "kg")
        self.b = positive("b", b, "N s/m")
        self.dt = positive("dt", dt, "s")
        self.k = non_negative("k", k, "N/m")
        self.e = 0.0
        self.e_dot = 0.0
        self.setpoint = 0.0

    def reset(self) -> None:
        """Return to rest at zero correction."""
        self.e = 0.0
        self.e_dot = 0.0
        self.setpoint = 0.0

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick.

        Args:
            f_desired: force setpoint F_d [N], positive pressing.
            f_measured: measured contact force F [N], positive pressing.

        Returns:
            The correction ``e`` [m] along the outward normal.
        """
        self.setpoint = f_desired
        return self._advance(f_measured - f_desired)

    def realised(self, e_realised: float) -> None:
        """Anti-windup by back-calculation after the robot realised ``e_realised`` [m].

        Sets ``e = e_realised``. If that differs from the commanded ``e``, the direction from
        realised to commanded is blocked; a rate ``e_dot`` pointing that way is set to zero, a
        rate pointing back out of the limit is kept.
        """
        e_realised = finite("e_realised", e_realised, "m")
        blocked = self._blocked_direction(e_realised)
        if blocked * self.e_dot > 0.0:
            self.e_dot = 0.0
        self.e = e_realised

    def restart(self, f_measured: float) -> None:
        """Touch-down: nothing to restart (the admittance acts on the force as it is)."""

    def _blocked_direction(self, e_realised: float) -> float:
        """Return +1 if outward motion was blocked, -1 if inward, 0 if nothing was."""
        shortfall = self.e - e_realised
        return float(int(shortfall > 0.0) - int(shortfall < 0.0))

    def _advance(self, drive: float) -> float:
        """Integrate ``m e'' = drive - b e' - k e`` over one tick; ``drive`` in [N]."""
        e_dd = (drive - self.b * self.e_dot - self.k * self.e) / self.m
        self.e_dot += self.dt * e_dd
        self.e += self.dt * self.e_dot
        return self.e


#: The admittance's settings (defaults: the paper's Section V.A).
ADMITTANCE_SETTINGS = (
    setting("controller.m", 1.0, "kg", "virtual mass (paper V.A)", positive_check),
    setting("controller.b", 125.0, "N s/m", "virtual damping (paper V.A)", positive_check),
    setting("controller.k", 0.0, "N/m", "virtual stiffness (paper V.A: 0)", non_negative_check),
)


def _admittance(settings, dt: float) -> AdmittanceController:
    return AdmittanceController(
        settings["controller.m"], settings["controller.b"], dt, settings["controller.k"]
    )


register_controller(
    "AC",
    _admittance,
    ADMITTANCE_SETTINGS,
    admittance_stability(adaptive=False),
    "admittance control, m e'' + b e' + k e = F - F_d (paper eq. 8)",
)
