"""Adaptive admittance control (AAC, paper eqs. 12-13; Jung, Hsia and Bonitz, IEEE TCST 2004).

The paper writes the law as an adaptive damping ``db = b*phi/e'``. Since ``db*e' = b*phi``, it is
exactly admittance control plus integral force feedback:

    m e'' + b (e' + phi) + k e = F - F_d,    phi += sigma*(F_d - F)/b  (previous tick's error)

so ``b*phi = sigma * sum of past (F_d - F)``, an integral gain ``K_I = sigma/dt`` [1/s]. The
``b*phi`` term is implemented directly; ``b*phi/e'`` is never formed (``e' -> 0`` at rest).
"""

from __future__ import annotations

from .._checks import finite, positive
from ..config import setting
from ..errors import InvalidParameter
from ..settings import non_negative_check, positive_check
from .admittance import ADMITTANCE_SETTINGS, AdmittanceController
from .registry import register_controller
from .stability import admittance_stability

__all__ = ["ADAPTATION_SETTINGS", "AdaptiveAdmittanceController"]


class AdaptiveAdmittanceController(AdmittanceController):
    """Admittance controller with the Jung-Hsia-Bonitz adaptive (integral) term.

    Per tick: first ``phi += sigma*(F_d_prev - F_prev)/b`` with the previous tick's errors
    (``phi_0 = 0``, so phi stays 0 on the first tick), then
    ``e_dd = (F - F_d - b*(e_dot + phi) - k*e)/m``, ``e_dot += dt*e_dd``, ``e += dt*e_dot``.

    Give exactly one of ``sigma`` (per tick, the paper's) or ``ki`` (rate-invariant).
    The continuous loop with a spring ``k_e`` is stable iff ``K_I < b/m`` for every ``k_e``
    (Routh), so ``K_I >= b/m`` is rejected; see :mod:`.stability` for the exact sampled bound.

    Args:
        m: virtual mass [kg], > 0.
        b: virtual damping [N s/m], > 0.
        dt: control period [s], > 0.
        sigma: adaptation rate per tick [-], in ``(0, dt*b/m)``.
        ki: integral gain ``sigma/dt`` [1/s], in ``(0, b/m)``.
        k: virtual stiffness [N/m], >= 0.

    Attributes:
        name: ``"AAC"``.
        sigma: adaptation rate per tick [-].
        ki: integral gain [1/s].
        phi: adaptive term [m/s]; ``b*phi`` is the integral force [N].
    """

    name = "AAC"

    def __init__(
        self,
        m: float,
        b: float,
        dt: float,
        sigma: float | None = None,
        ki: float | None = None,
        k: float = 0.0,
    ) -> None:
        super().__init__(m, b, dt, k)
        ki_max = self.b / self.m
        if (sigma is None) == (ki is None):
            raise InvalidParameter(
                "sigma", sigma, "exactly one of sigma [-] or ki [1/s]", f"got ki = {ki!r}"
            )
        if sigma is not None:
            sigma = positive("sigma", sigma)
            if sigma >= ki_max * self.dt:
                raise InvalidParameter(
                    "sigma",
                    sigma,
                    f"0 < sigma < dt*b/m = {ki_max * self.dt:g}",
                    "K_I = sigma/dt >= b/m is unstable for every stiffness (Routh)",
                )
            self.sigma = sigma
        else:
            ki = positive("ki", ki, "1/s")
            if ki >= ki_max:
                raise InvalidParameter(
                    "ki", ki, f"0 < ki < b/m = {ki_max:g} [1/s]", "unstable for every stiffness"
                )
            self.sigma = ki * self.dt
        self.ki = self.sigma / self.dt
        self.phi = 0.0
        self._error_prev = 0.0  # F_d - F of the previous tick [N]
        self._hold_integral = False

    def reset(self) -> None:
        """Return to rest and forget the integral."""
        super().reset()
        self.phi = 0.0
        self._error_prev = 0.0
        self._hold_integral = False

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick.

        Args:
            f_desired: force setpoint F_d [N], positive pressing.
            f_measured: measured contact force F [N], positive pressing.

        Returns:
            The correction ``e`` [m] along the outward normal.
        """
        if not self._hold_integral:
            self.phi += self.sigma * self._error_prev / self.b
        self._hold_integral = False
        self._error_prev = f_desired - f_measured
        self.setpoint = f_desired
        return self._advance(f_measured - f_desired - self.b * self.phi)

    def realised(self, e_realised: float) -> None:
        """Anti-windup: back-calculation plus conditional integration.

        As for :meth:`AdmittanceController.realised`: ``e = e_realised`` and a rate pushing into
        the blocked direction is zeroed. In addition, the next tick's integral update (which adds
        this tick's error, ``sigma*(F_d - F)/b``, to ``phi``) is skipped when that update would
        push ``e`` further into the blocked direction; ``phi`` keeps its value, so the integral
        cannot wind up while the correction is clamped.
        """
        e_realised = finite("e_realised", e_realised, "m")
        blocked = self._blocked_direction(e_realised)
        # A phi increment of sigma*err/b adds -sigma*err to m*e'', i.e. pushes e along -err.
        if blocked * -self._error_prev > 0.0:
            self._hold_integral = True
        super().realised(e_realised)


#: The adaptation's settings (defaults: the paper's Section V.A).
ADAPTATION_SETTINGS = (
    setting(
        "controller.sigma",
        0.002,
        "",
        "AAC adaptation rate per tick (paper V.A)",
        positive_check,
    ),
    setting(
        "controller.ki",
        0.0,
        "1/s",
        "AAC integral gain sigma/dt; 0 = use sigma",
        non_negative_check,
    ),
)


def _adaptive(settings, dt: float) -> AdaptiveAdmittanceController:
    ki = settings["controller.ki"] or None
    return AdaptiveAdmittanceController(
        settings["controller.m"],
        settings["controller.b"],
        dt,
        sigma=None if ki else settings["controller.sigma"],
        ki=ki,
        k=settings["controller.k"],
    )


register_controller(
    "AAC",
    _adaptive,
    ADMITTANCE_SETTINGS + ADAPTATION_SETTINGS,
    admittance_stability(adaptive=True),
    "adaptive admittance control: AC plus the integral b*phi (paper eqs. 12-13)",
)
