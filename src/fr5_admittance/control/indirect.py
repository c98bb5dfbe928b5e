"""Indirect adaptive force control (IAC; Seraji and Colbaugh, IJRR 1997), gain-scheduled.

The online estimate says where the real surface is (``x_e``), how fast it moves (``x_e'``) and
how stiff the contact is along the tool axis (``k``). IAC commands the position that presses
with the set force there,

    x_r = x_e - (F_r + I) / k,        I += g (F_r - F)   (a force integral [N]),

with ``F_r`` the set force through a first-order filter of time constant ``tau``
(``F_r += g_r (F_d - F_r)``, ``g_r = 1 - exp(-dt / tau)``): a change of the set force is
followed in a first-order way (no overshoot), and the integral, which removes what the
estimate gets wrong, does not wind up against that deliberate lag. The correction is the
reference, ``e = x_r``, and so follows a moving surface with the estimate, without lag.
The integral gain is per tick and relative to the estimated stiffness, so the loop is
scheduled on ``k``: the same ``g`` gives the same loop at 1e3 and 1e5 N/m. The stiffness it
schedules on follows the estimate down at a bounded rate (:mod:`.scheduling`).

Why it tolerates delay: when the estimated stiffness is right, the estimate of the surface
does not move when the tool does (the force and the position change together as the model
says), so the command does not feed back through the servo and sensor delays at all; only the
integral and the estimate's own error do, and those are slow. Out of contact (no estimate of a
surface) the correction searches toward the part at :data:`SEARCH_SPEED`, slowing as the
force nears the set one.

Stability (checked before a run, :func:`iac_stability`): the linear loop with the estimate
held at a stiffness within :data:`ESTIMATE_RATIO` of the true one, the estimator's surface
update as its steady-state gain ``1 - lambda`` (``lambda = exp(-dt / estimation.memory)``),
closed through the scenario's servo and sensor chain (:mod:`.delay`). The
start-up from the estimator's first guess is the estimator's own transient, which has no
linear theory; a stiff first guess makes the first contact press too little, not too much.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._checks import finite, in_range, non_negative
from ..config import setting
from ..errors import InvalidParameter, UnstableSettings
from ..settings import range_check
from .delay import DelayChain, chain_from, loop_radius
from .registry import register_controller
from .scheduling import soften

if TYPE_CHECKING:
    from ..estimation import ContactEstimate

__all__ = [
    "DEFAULT_INTEGRAL_GAIN",
    "DEFAULT_TIME_CONSTANT",
    "ESTIMATE_RATIO",
    "IAC_SETTINGS",
    "SEARCH_SPEED",
    "IndirectAdaptiveController",
    "iac_loop_radius",
    "iac_stability",
    "reference_gain",
]

#: Integral gain per tick [-]: the force integral adds this fraction of the error each tick.
#: 0.02 is stable with 4 ticks of servo delay at 8 ms plus the FR5's lag and filter (the
#: check's bound there is ~0.2), and passes little of the sensor's noise to the tool.
DEFAULT_INTEGRAL_GAIN = 0.02
#: Time constant [s] with which the correction follows a change of its reference: 40 ms, a
#: 10-90 % force rise in 88 ms, without overshoot (and five ticks at the FR5's 8 ms, so the
#: force limit's look-ahead is not tripped by the step of a set force).
DEFAULT_TIME_CONSTANT = 0.04
#: The check holds the estimate at any stiffness within this factor of the true one [-].
ESTIMATE_RATIO = 1.5
#: Speed [m/s] of the search toward the part out of contact: the supervisor's re-approach
#: speed (a soft landing whatever the stiffness).
SEARCH_SPEED = 0.01
#: Stiffness ratios checked in that band (log-spaced, ends included).
_RATIO_SAMPLES = 9


class IndirectAdaptiveController:
    """Indirect adaptive force control on the online estimate (see the module doc).

    Args:
        dt: control period [s].
        integral_gain: ``g``, the integral's gain per tick [-], in (0, 1].
        time_constant: ``tau``, of the correction following its reference [s], >= 0 (0: at
            once).
        stiffness_initial: the stiffness [N/m] used before an estimate arrives, > 0.

    Attributes:
        name: ``"IAC"``.
        e: correction along the outward normal [m]; e_dot its rate [m/s].
        setpoint: force setpoint used at the last tick [N].
        integral: the force integral ``I`` [N].
        stiffness: the axial stiffness used at the last tick [N/m].
    """

    name = "IAC"

    def __init__(
        self,
        dt: float,
        integral_gain: float = DEFAULT_INTEGRAL_GAIN,
        time_constant: float = DEFAULT_TIME_CONSTANT,
        stiffness_initial: float = 1e5,
    ) -> None:
        self.dt = in_range("dt", dt, 0.0, 1.0, "s", low_open=True)
        self.integral_gain = in_range("integral_gain", integral_gain, 0.0, 1.0, low_open=True)
        self.time_constant = non_negative("time_constant", time_constant, "s")
        self.reference_gain = reference_gain(self.dt, self.time_constant)
        self.stiffness_initial = in_range(
            "stiffness_initial", stiffness_initial, 0.0, 1e12, "N/m", low_open=True
        )
        self.reset()

    def reset(self) -> None:
        """Return to rest: zero correction, no integral, no estimate."""
        self.e = 0.0
        self.e_dot = 0.0
        self.setpoint = 0.0
        self.integral = 0.0
        self.stiffness = self.stiffness_initial
        self._surface = 0.0
        self._rate = 0.0
        self._reference = 0.0  # the filtered set force F_r [N]
        self._in_contact = False
        self._error_prev = 0.0
        self._hold = False

    def observe(self, estimate: ContactEstimate) -> None:
        """Take the surface position and the axial stiffness from the estimate."""
        self._in_contact = estimate.in_contact
        self._surface = estimate.surface
        self._rate = estimate.surface_rate if estimate.in_contact else 0.0
        if estimate.axial_stiffness > 0.0:
            self.stiffness = soften(self.stiffness, estimate.axial_stiffness)

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick; return the correction ``e`` [m] along the outward normal."""
        k, e_prev = self.stiffness, self.e
        self._reference += self.reference_gain * (f_desired - self._reference)
        error = self._reference - f_measured
        if self._in_contact:
            if not self._hold:
                self.integral += self.integral_gain * error
            e = self._surface - (self._reference + self.integral) / k
        else:  # no surface known: search toward the part, slowing as the force comes
            scale = max(abs(self._reference), 1e-9)
            step = SEARCH_SPEED * self.dt * min(max(error / scale, -1.0), 1.0)
            e = e_prev - (0.0 if self._hold else step)
        self._hold = False
        self._error_prev = error
        self.setpoint = f_desired
        self.e_dot = (e - e_prev) / self.dt
        self.e = e
        return e

    def realised(self, e_realised: float) -> None:
        """Anti-windup: take the realised correction; hold the integral pushing into a block.

        The integral pushes ``e`` against the error's sign; if that is the direction the arm
        was held back in, the next tick's integral step is skipped.
        """
        e_realised = finite("e_realised", e_realised, "m")
        shortfall = self.e - e_realised
        blocked = float(int(shortfall > 0.0) - int(shortfall < 0.0))
        if blocked * -self._error_prev > 0.0:
            self._hold = True
        if blocked * self.e_dot > 0.0:
            self.e_dot = 0.0
        self.e = e_realised

    def restart(self, f_measured: float) -> None:
        """Touch-down: the search's integral is dropped, the set force filtered from the felt."""
        self.integral = 0.0
        self._reference = f_measured


def reference_gain(dt: float, time_constant: float) -> float:
    """Return ``g_r = 1 - exp(-dt / tau)`` (1 for ``tau = 0``) [-]."""
    return 1.0 - math.exp(-dt / time_constant) if time_constant > 0.0 else 1.0


def iac_loop_radius(
    integral_gain: float,
    reference_gain: float,
    surface_gain: float,
    ratio: float,
    chain: DelayChain,
) -> float:
    """Return the spectral radius of IAC's loop with the estimate held (see the module doc).

    Args:
        integral_gain: ``g`` [-].
        reference_gain: ``g_r`` [-].
        surface_gain: the estimator's steady gain on the surface, ``1 - lambda`` [-].
        ratio: true over estimated axial stiffness [-].
        chain: the servo and sensor chain.
    """
    g, g_r, kg, r = integral_gain, reference_gain, surface_gain, ratio

    del g_r  # the set force's filter is outside the loop (the setpoint is held here)

    def step(c: np.ndarray, y: float) -> tuple[np.ndarray, float]:
        integral, surface = c
        # estimated stiffness 1, true r: the surface estimate moves by the reading's misfit
        surface = surface + kg * y * (1.0 - 1.0 / r)
        integral = integral - g * y
        e = surface - integral
        return np.array([integral, surface]), e

    # the integral and the surface estimate correct the same offset: their weighted sum
    # g * surface + (1 - lambda) (1 - 1/r) * integral never changes
    return loop_radius(step, 2, chain, r, conserved=1)


def _ratios(stiffness: tuple[float, float]) -> np.ndarray:
    del stiffness  # the loop depends on the ratio of true to estimated stiffness only
    return np.geomspace(1.0 / ESTIMATE_RATIO, ESTIMATE_RATIO, _RATIO_SAMPLES)


def _max_gain(reference_gain, surface_gain, chain, ratios) -> float:
    """The largest stable integral gain in (0, 1] (bisection), 0 if none."""

    def stable(g: float) -> bool:
        return all(iac_loop_radius(g, reference_gain, surface_gain, r, chain) < 1.0 for r in ratios)

    low, high = 0.0, 1.0
    if stable(high):
        return high
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if stable(mid) else (low, mid)
    return low


def iac_stability(settings, dt, stiffness, changed=(), dt_key="sim.dt") -> None:
    """IAC's check (see the module doc); raise :class:`UnstableSettings` naming the gain."""
    g = settings["iac.integral_gain"]
    g_r = reference_gain(dt, settings["iac.time_constant"])
    surface_gain = 1.0 - math.exp(-dt / settings["estimation.memory"])
    chain = chain_from(settings, dt)
    ratios = _ratios(stiffness)
    radii = [iac_loop_radius(g, g_r, surface_gain, r, chain) for r in ratios]
    worst = int(np.argmax(radii))
    if radii[worst] < 1.0:
        return
    bound = _max_gain(g_r, surface_gain, chain, ratios)
    raise UnstableSettings(
        f"the force loop is unstable (spectral radius {radii[worst]:.4g} >= 1 with the "
        f"stiffness estimated {1.0 / ratios[worst]:.3g}x the true one, servo delay "
        f"{chain.servo_delay} ticks, servo.tau = {chain.servo_tau:g} s, sensor delay "
        f"{chain.sensor_delay} ticks, sensor.cutoff_hz = {chain.sensor_cutoff_hz:g} Hz): "
        f"iac.integral_gain = {g:g} is too large: stable from iac.integral_gain <= {bound:.4g} "
        "(the other settings as they are)"
    )


#: IAC's settings.
IAC_SETTINGS = (
    setting(
        "iac.integral_gain",
        DEFAULT_INTEGRAL_GAIN,
        "",
        "IAC force integral gain per tick (relative to the estimated stiffness)",
        range_check(0.0, 1.0, low_open=True),
    ),
    setting(
        "iac.time_constant",
        DEFAULT_TIME_CONSTANT,
        "s",
        "IAC time constant of the correction following its reference; 0 = at once",
        range_check(0.0, 10.0),
    ),
)


def _iac(settings, dt: float) -> IndirectAdaptiveController:
    try:
        return IndirectAdaptiveController(
            dt,
            settings["iac.integral_gain"],
            settings["iac.time_constant"],
            settings["estimation.stiffness_initial"],
        )
    except InvalidParameter as error:
        names = {"integral_gain": "iac.integral_gain", "time_constant": "iac.time_constant"}
        raise InvalidParameter(
            names.get(error.name, error.name), error.value, error.allowed, error.hint
        ) from None


register_controller(
    "IAC",
    _iac,
    IAC_SETTINGS,
    iac_stability,
    "indirect adaptive (Seraji-Colbaugh): reference from the estimated surface and stiffness",
)
