"""Smith-predicted admittance (SPAC): a delay-aware, gain-scheduled force controller.

At 8 ms the servo's delay and lag and the sensor's delay and filter put 2-4 control periods
between a correction and the force reading that shows it, and an admittance fast enough to
reject disturbances rings or diverges on them. A Smith predictor removes them from the loop:
a model of the chain (:class:`~.delay.ServoSensorModel`, the scenario's ``servo.*`` and
``sensor.*`` settings; on a real arm, its measured latencies) runs on the controller's own
commands, and the admittance acts on the force PREDICTED for the correction commanded,

    F_hat = F - k (e_prev - m),    m = the position the present reading reflects (the model),

``k`` the estimated axial stiffness. With the model and the stiffness right, ``F_hat`` answers
a correction at once, as if there were no delay; a wrong stiffness leaves only the difference
in the delayed loop.

Once a contact has taught the stiffness, the part of the reading the model does not explain
is low-passed before the prediction: ``u = F - k (s_r - m)``, ``s_r`` the surface's estimated
motion (``x_e'`` integrated) as the reading sees it, and ``F_hat = LP(u) + k (s - e_prev)``,
with the time constant of the loop's own closed-loop poles (``dt / (2 g)``, see below). The
motion the model explains (the corrections commanded, a surface moving as estimated) passes
unfiltered, so the prediction stays as exact as before; the sensor noise above what the loop
can follow anyway is cut (on a soft contact that noise is most of the steady error). Only a
wrong stiffness estimate (which the check below includes) or a wrong surface rate sees the
filter's lag; the first touch-down's transient (a first guess may be several times off) is
met unfiltered. The admittance is scheduled on ``k`` and has surface-motion feed-forward:

    m_s (e'' - x_e'') + b_s (e' - x_e') = F_hat - F_d,
    b_s = k dt / g,   m_s = k dt^2 / (4 z^2 g^2)

so the loop's gain per tick ``g`` and damping ratio ``z`` are the same at any stiffness
(critically damped, ``z = 1``, the admittance and the spring have a double pole at
``-2 g / dt``). Out of contact there is nothing to predict: the admittance acts on the
reading.

Stability (:func:`spac_stability`): the exact sampled loop, controller (its predictor's
filter included), model and plant, with the model equal to the plant and the stiffness
estimate anywhere within :data:`ESTIMATE_RATIO` of the true one.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._checks import finite, in_range
from ..config import setting
from ..errors import InvalidParameter, UnstableSettings
from ..settings import range_check
from .delay import DelayChain, ServoSensorModel, chain_from, loop_radius
from .registry import register_controller
from .scheduling import soften

if TYPE_CHECKING:
    from ..estimation import ContactEstimate

__all__ = [
    "DEFAULT_DAMPING_RATIO",
    "DEFAULT_LOOP_GAIN",
    "ESTIMATE_RATIO",
    "SPAC_SETTINGS",
    "SmithPredictedAdmittance",
    "predictor_filter_gain",
    "spac_loop_radius",
    "spac_stability",
]

#: Loop gain per tick [-]: the delay-free loop closes a force error with a time constant of
#: about 1/g ticks (5 ticks: 40 ms at 8 ms, well above the FR5's noise band).
DEFAULT_LOOP_GAIN = 0.2
#: Damping ratio of the scheduled admittance on the predicted force [-] (critical: no ring).
DEFAULT_DAMPING_RATIO = 1.0
#: The check holds the stiffness estimate within this factor of the true one [-].
ESTIMATE_RATIO = 1.5
_RATIO_SAMPLES = 9


def predictor_filter_gain(loop_gain: float) -> float:
    """The predictor's low-pass gain per tick: time constant ``dt / (2 g)`` [-]."""
    return 1.0 - math.exp(-2.0 * loop_gain)


def _gains(k: float, dt: float, g: float, zeta: float) -> tuple[float, float]:
    """The scheduled damping [N s/m] and mass [kg] for an axial stiffness ``k`` [N/m]."""
    b = k * dt / g
    return b, b * b / (4.0 * zeta * zeta * k)


class SmithPredictedAdmittance:
    """Admittance on the Smith-predicted force, scheduled on the estimate (see the module doc).

    Args:
        chain: the servo and sensor chain the predictor models.
        loop_gain: ``g``, the loop gain per tick [-], in (0, 2).
        damping_ratio: ``z`` [-], > 0.
        stiffness_initial: the stiffness [N/m] used before an estimate arrives, > 0.

    Attributes:
        name: ``"SPAC"``.
        dt: control period [s].
        e: correction along the outward normal [m]; e_dot its rate [m/s].
        setpoint: force setpoint used at the last tick [N].
        predicted: the predicted force of the last tick [N].
        stiffness: the axial stiffness used at the last tick [N/m].
    """

    name = "SPAC"

    def __init__(
        self,
        chain: DelayChain,
        loop_gain: float = DEFAULT_LOOP_GAIN,
        damping_ratio: float = DEFAULT_DAMPING_RATIO,
        stiffness_initial: float = 1e5,
    ) -> None:
        self.chain = chain
        self.dt = chain.dt
        self.loop_gain = in_range("loop_gain", loop_gain, 0.0, 2.0, low_open=True, high_open=True)
        self.damping_ratio = in_range("damping_ratio", damping_ratio, 0.0, 100.0, low_open=True)
        self.stiffness_initial = in_range(
            "stiffness_initial", stiffness_initial, 0.0, 1e12, "N/m", low_open=True
        )
        self.model = ServoSensorModel(chain)
        # the surface's estimated motion as the reading sees it: the sensor's part of the chain
        self.surface_model = ServoSensorModel(
            DelayChain(chain.dt, 0, 0.0, chain.sensor_delay, chain.sensor_cutoff_hz)
        )
        self.filter_gain = predictor_filter_gain(self.loop_gain)
        self.reset()

    def reset(self) -> None:
        """Return to rest: zero correction, the model at rest, no estimate."""
        self.e = 0.0
        self.e_dot = 0.0
        self.setpoint = 0.0
        self.predicted = 0.0
        self.stiffness = self.stiffness_initial
        self.model.reset(0.0)
        self._unexplained = 0.0
        self._surface = 0.0
        self.surface_model.reset(0.0)
        self._in_contact = self._filtering = False
        self._rate = self._accel = 0.0

    def observe(self, estimate: ContactEstimate) -> None:
        """Take the axial stiffness and the surface's motion from the estimate."""
        self._in_contact = estimate.in_contact
        self._filtering = estimate.stiffness_learnt
        if estimate.axial_stiffness > 0.0:
            self.stiffness = soften(self.stiffness, estimate.axial_stiffness)
        if estimate.in_contact:
            self._rate, self._accel = estimate.surface_rate, estimate.surface_accel
        else:
            self._rate = self._accel = 0.0

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick; return the correction ``e`` [m] along the outward normal."""
        k, e = self.stiffness, self.e
        seen = self.model.seen
        predicted = f_measured
        if self._in_contact and self._filtering:
            # what the model does not explain (the commanded motion, the surface's estimated
            # motion, as the reading sees them), low-passed; the rest passes unfiltered
            self._surface += self.dt * self._rate
            self.surface_model.step(self._surface)
            unexplained = f_measured - k * (self.surface_model.seen - seen)
            self._unexplained += self.filter_gain * (unexplained - self._unexplained)
            predicted = self._unexplained + k * (self._surface - e)
        else:  # the filter starts from the reading of its first tick
            self._surface = 0.0
            self.surface_model.reset(0.0)
            self._unexplained = f_measured + k * seen
            if self._in_contact:
                predicted = f_measured - k * (e - seen)
        b, m = _gains(k, self.dt, self.loop_gain, self.damping_ratio)
        e_dd = self._accel + (predicted - f_desired - b * (self.e_dot - self._rate)) / m
        self.e_dot += self.dt * e_dd
        self.e = e + self.dt * self.e_dot
        self.model.step(self.e)
        self.predicted = predicted
        self.setpoint = f_desired
        return self.e

    def realised(self, e_realised: float) -> None:
        """Anti-windup: take the realised correction; a rate pushing into the block is zeroed.

        The model is corrected too: the command it ran on was not the one realised.
        """
        e_realised = finite("e_realised", e_realised, "m")
        shortfall = self.e - e_realised
        blocked = float(int(shortfall > 0.0) - int(shortfall < 0.0))
        if blocked * self.e_dot > 0.0:
            self.e_dot = 0.0
        self.model.replace_last(e_realised)
        self.e = e_realised

    def restart(self, f_measured: float) -> None:
        """Touch-down: nothing to restart (the predictor starts with the contact)."""


def spac_loop_radius(
    loop_gain: float, damping_ratio: float, ratio: float, chain: DelayChain
) -> float:
    """Return the spectral radius of SPAC's sampled loop (model = plant, see the module doc).

    Args:
        loop_gain: ``g`` [-].
        damping_ratio: ``z`` [-].
        ratio: true over estimated axial stiffness [-].
        chain: the servo and sensor chain (of the plant and of the model).
    """
    dt = chain.dt
    b, m = _gains(1.0, dt, loop_gain, damping_ratio)  # estimated stiffness 1, true ratio
    dv, ds = chain.servo_delay, chain.sensor_delay
    a, alpha = chain.servo_gain, chain.sensor_gain
    gain = predictor_filter_gain(loop_gain)
    states = 2 + dv + 1 + ds + 1 + 2  # e, e_dot, the model's chain, the predictor's filter

    def step(c: np.ndarray, y: float) -> tuple[np.ndarray, float]:
        e, rate = c[0], c[1]
        servo = c[2 : 2 + dv]
        x = c[2 + dv]
        sensor = c[3 + dv : 3 + dv + ds]
        seen = c[3 + dv + ds]
        y_filtered, seen_filtered = c[-2], c[-1]
        y_filtered = y_filtered + gain * (y - y_filtered)
        seen_filtered = seen_filtered + gain * (seen - seen_filtered)
        predicted = y_filtered - (e - seen_filtered)
        rate = rate + dt * (predicted - b * rate) / m
        e = e + dt * rate
        # the model: the servo on the command, then the sensor on the model's position
        used = servo[-1] if dv else e
        x = x + a * (used - x)
        delayed = sensor[-1] if ds else x
        seen = seen + alpha * (delayed - seen)
        parts = [[e, rate]]
        if dv:
            parts.append(np.concatenate(([e], servo[:-1])))
        parts.append([x])
        if ds:
            parts.append(np.concatenate(([x], sensor[:-1])))
        parts.append([seen, y_filtered, seen_filtered])
        return np.concatenate(parts), e

    return loop_radius(step, states, chain, ratio)


def _ratios() -> np.ndarray:
    return np.geomspace(1.0 / ESTIMATE_RATIO, ESTIMATE_RATIO, _RATIO_SAMPLES)


def spac_stability(settings, dt, stiffness, changed=(), dt_key="sim.dt") -> None:
    """SPAC's check (see the module doc); raise :class:`UnstableSettings` naming the gain."""
    g, zeta = settings["spac.loop_gain"], settings["spac.damping_ratio"]
    chain = chain_from(settings, dt)
    radii = [spac_loop_radius(g, zeta, r, chain) for r in _ratios()]
    worst = int(np.argmax(radii))
    if radii[worst] < 1.0:
        return

    def stable(gain: float) -> bool:
        return all(spac_loop_radius(gain, zeta, r, chain) < 1.0 for r in _ratios())

    low, high = 0.0, g
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if stable(mid) else (low, mid)
    raise UnstableSettings(
        f"the force loop is unstable (spectral radius {radii[worst]:.4g} >= 1 with the "
        f"stiffness estimated {1.0 / _ratios()[worst]:.3g}x the true one, servo delay "
        f"{chain.servo_delay} ticks, sensor delay {chain.sensor_delay} ticks): "
        f"spac.loop_gain = {g:g} is too large: stable from spac.loop_gain <= {low:.4g} "
        "(the other settings as they are)"
    )


#: SPAC's settings.
SPAC_SETTINGS = (
    setting(
        "spac.loop_gain",
        DEFAULT_LOOP_GAIN,
        "",
        "SPAC loop gain per tick of the admittance on the predicted force",
        range_check(0.0, 2.0, low_open=True, high_open=True),
    ),
    setting(
        "spac.damping_ratio",
        DEFAULT_DAMPING_RATIO,
        "",
        "SPAC damping ratio of the scheduled admittance",
        range_check(0.0, 100.0, low_open=True),
    ),
)


def _spac(settings, dt: float) -> SmithPredictedAdmittance:
    try:
        return SmithPredictedAdmittance(
            chain_from(settings, dt),
            settings["spac.loop_gain"],
            settings["spac.damping_ratio"],
            settings["estimation.stiffness_initial"],
        )
    except InvalidParameter as error:
        names = {"loop_gain": "spac.loop_gain", "damping_ratio": "spac.damping_ratio"}
        raise InvalidParameter(
            names.get(error.name, error.name), error.value, error.allowed, error.hint
        ) from None


register_controller(
    "SPAC",
    _spac,
    SPAC_SETTINGS,
    spac_stability,
    "Smith-predicted admittance: delay-aware (servo/sensor model), scheduled on the stiffness",
)
