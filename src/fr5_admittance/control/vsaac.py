"""Variable-sigma AAC (VSAAC): the adaptation rate scheduled on the force error.

AAC's integral (``phi += sigma (F_d - F) / b``) is what removes the steady error on a moving
surface, and also what overshoots at contact: while the error is large the integral winds up.
VSAAC keeps sigma small while the error is large and raises it as the force nears the
setpoint:

    sigma = sigma_min + (sigma_max - sigma_min) exp(-(dF / (epsilon |F_d|))^2)

with ``dF`` the previous tick's error (the one the update integrates), ``sigma_min`` the
paper's AAC rate (``controller.sigma`` / ``controller.ki``) and ``sigma_max = ki_max dt``. Every
frozen sigma in between is checked by the exact discrete stability check of AAC at the
largest one (the loop's spectral radius grows with sigma over this range).
"""

from __future__ import annotations

import math

from .._checks import positive
from ..config import setting
from ..errors import InvalidParameter, UnstableSettings
from ..settings import non_negative_check, range_check
from .adaptive import ADAPTATION_SETTINGS, AdaptiveAdmittanceController, _adaptive
from .admittance import ADMITTANCE_SETTINGS
from .registry import register_controller
from .stability import SETTING_PARAMETERS, _cached_check, explain_instability

__all__ = [
    "DEFAULT_ERROR_FRACTION",
    "DEFAULT_KI_MAX_FRACTION",
    "VSAAC_SETTINGS",
    "VariableSigmaController",
]

#: The error [fraction of the set force] at which sigma is a third of the way up
#: (``exp(-1)``): 5 %, so a contact transient (errors of the whole set force) runs on the
#: paper's small sigma and the tracking near the setpoint on the large one.
DEFAULT_ERROR_FRACTION = 0.05
#: Default largest integral gain, as a fraction of the Routh bound ``b/m`` [-]: half of it,
#: well inside the exact discrete bound (which equals ``b/m`` for a stable admittance).
DEFAULT_KI_MAX_FRACTION = 0.5


class VariableSigmaController(AdaptiveAdmittanceController):
    """AAC whose adaptation rate follows the force error (see the module doc).

    Args:
        m: virtual mass [kg], > 0.
        b: virtual damping [N s/m], > 0.
        dt: control period [s], > 0.
        sigma: the smallest adaptation rate per tick [-] (or ``ki``).
        ki: the smallest integral gain [1/s] (or ``sigma``).
        k: virtual stiffness [N/m], >= 0.
        ki_max: the largest integral gain [1/s], in ``[ki, b/m)``.
        error_fraction: the error scale ``epsilon`` [fraction of the set force], > 0.

    Attributes:
        name: ``"VSAAC"``.
        sigma_min, sigma_max: the range of the adaptation rate per tick [-].
        sigma: the rate used at the last tick [-].
    """

    name = "VSAAC"

    def __init__(
        self,
        m: float,
        b: float,
        dt: float,
        sigma: float | None = None,
        ki: float | None = None,
        k: float = 0.0,
        ki_max: float | None = None,
        error_fraction: float = DEFAULT_ERROR_FRACTION,
    ) -> None:
        super().__init__(m, b, dt, sigma=sigma, ki=ki, k=k)
        bound = self.b / self.m
        ki_max = DEFAULT_KI_MAX_FRACTION * bound if ki_max is None else ki_max
        ki_max = positive("ki_max", ki_max, "1/s")
        if not self.ki <= ki_max < bound:
            raise InvalidParameter(
                "ki_max",
                ki_max,
                f"in [{self.ki:g}, {bound:g}) [1/s]: at least the smallest gain, below b/m",
            )
        self.sigma_min = self.sigma
        self.sigma_max = ki_max * self.dt
        self.error_fraction = positive("error_fraction", error_fraction)

    def reset(self) -> None:
        """Return to rest, forget the integral; sigma back to its smallest."""
        super().reset()
        self.sigma = self.sigma_min

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick with sigma scheduled on the error the integral takes."""
        scale = self.error_fraction * max(abs(f_desired), abs(self.setpoint), 1e-9)
        ratio = self._error_prev / scale
        self.sigma = self.sigma_min + (self.sigma_max - self.sigma_min) * math.exp(-ratio * ratio)
        return super().step(f_desired, f_measured)


#: VSAAC's own settings (with AC's and AAC's).
VSAAC_SETTINGS = (
    setting(
        "vsaac.ki_max",
        0.0,
        "1/s",
        "VSAAC largest integral gain near the setpoint; 0 = half of controller.b/controller.m",
        non_negative_check,
    ),
    setting(
        "vsaac.error_fraction",
        DEFAULT_ERROR_FRACTION,
        "",
        "VSAAC error scale of the sigma schedule, as a fraction of the set force",
        range_check(0.0, 10.0, low_open=True),
    ),
)


def _ki_max(settings) -> float:
    return settings["vsaac.ki_max"] or (
        DEFAULT_KI_MAX_FRACTION * settings["controller.b"] / settings["controller.m"]
    )


def _vsaac(settings, dt: float) -> VariableSigmaController:
    aac = _adaptive(settings, dt)
    try:
        return VariableSigmaController(
            aac.m,
            aac.b,
            dt,
            sigma=aac.sigma,
            k=aac.k,
            ki_max=_ki_max(settings),
            error_fraction=settings["vsaac.error_fraction"],
        )
    except InvalidParameter as error:
        name = {"ki_max": "vsaac.ki_max", "error_fraction": "vsaac.error_fraction"}
        raise InvalidParameter(
            name.get(error.name, error.name), error.value, error.allowed, error.hint
        ) from None


def _stability(settings, dt, stiffness, changed=(), dt_key="sim.dt") -> None:
    """AAC's exact discrete check at the largest sigma VSAAC uses."""
    ki_max = _ki_max(settings)
    sigma = ki_max * dt
    m, b, k = settings["controller.m"], settings["controller.b"], settings["controller.k"]
    k_e_min, k_e_max = stiffness
    if _cached_check(m, b, dt, sigma, k_e_min, k_e_max, k).stable:
        return
    names = {**SETTING_PARAMETERS, "vsaac.ki_max": "sigma", dt_key: "dt"}
    suspects = tuple(dict.fromkeys(names[key] for key in changed if key in names))
    keys = {
        "m": "controller.m",
        "b": "controller.b",
        "dt": dt_key,
        "k_e": "env.stiffness",
        "sigma": "vsaac.ki_max",
    }
    raise UnstableSettings(
        explain_instability(
            m, b, dt, sigma, k_e_min, k_e_max, k, keys=keys, suspects=suspects, ki=ki_max
        )
    )


register_controller(
    "VSAAC",
    _vsaac,
    ADMITTANCE_SETTINGS + ADAPTATION_SETTINGS + VSAAC_SETTINGS,
    _stability,
    "variable-sigma AAC: the adaptation rate small at large errors, large near the setpoint",
)
