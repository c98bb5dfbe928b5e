"""The paper's 1-D force loop (Section V.A): a tool pressing on a moving, springy surface.

``x`` runs along the surface normal, pointing out of the workpiece. The surface sits at
``x_e(t)`` (plane 0, slope ``v t``, sine ``A sin(2 pi t / P)``); the robot's nominal path is the
flat plane ``x_d = 0`` (offset outward by an optional initial gap), and the tool sits at
``x = x_d + e`` where ``e`` is the controller's correction. Contact is a unilateral spring,
``F = k_e(t) * max(0, x_e - x)``, pressing positive, with ``k_e(t) = k0 + k_amp sin(2 pi t/T_k)``.

Each tick: measure ``F``, call ``controller.step(F_d, F)``, and move the tool to the commanded
position, either at once (an ideal inner position loop, as in the paper) or through a transport
delay and a first-order servo lag.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from .._checks import finite, non_negative, one_of, positive
from ..control import StabilityReport, check_stability, make_controller
from ..control.controller import ForceController
from ..control.stability import explain_instability
from ..errors import InvalidParameter, UnstableSettings

__all__ = [
    "CONTROLLERS",
    "SETTING_KEYS",
    "SURFACES",
    "Paper1DResult",
    "Servo",
    "Stiffness",
    "Surface",
    "check_settings",
    "prepare",
    "run",
    "simulate",
]

#: Surfaces of the paper's Figs. 7-9.
SURFACES = ("plane", "slope", "sine")
#: Controllers compared in the paper.
CONTROLLERS = ("AC", "AAC", "TD+AAC")

#: Mean workpiece stiffness [N/m] (paper Section V.A: k_e = 6000 + 200 sin(pi t / 4)).
DEFAULT_STIFFNESS = 6000.0
#: Amplitude of the stiffness variation [N/m] (same source).
DEFAULT_STIFFNESS_AMPLITUDE = 200.0
#: Period of the stiffness variation [s]: sin(pi t / 4) has period 8 s (same source).
DEFAULT_STIFFNESS_PERIOD = 8.0
#: Slope surface rise rate [m/s]; not in the paper's text, pinned by its AC error b*v ~ 1.2 N.
DEFAULT_SLOPE_RATE = 0.01
#: Sine surface amplitude [m]; pinned by the AC error b*A*omega ~ 4 N with the period below.
DEFAULT_SINE_AMPLITUDE = 0.01
#: Sine surface period [s] (see DEFAULT_SINE_AMPLITUDE).
DEFAULT_SINE_PERIOD = 2.0
#: The settings of ``fr5-admittance paper`` that feed each stability parameter.
SETTING_KEYS = {
    "m": "controller.m",
    "b": "controller.b",
    "dt": "sim.dt",
    "k_e": "env.stiffness",
    "sigma": "controller.sigma",
}
#: A run stops as diverged once the tool is this far beyond the surface's and the nominal
#: path's range [m]: more than the FR5's 922 mm reach, so no real loop gets there.
DIVERGENCE_DISTANCE = 1.0


@dataclass(frozen=True)
class Surface:
    """Where the workpiece surface is along the normal, ``x_e(t)`` [m].

    Attributes:
        kind: ``"plane"`` (0), ``"slope"`` (``slope_rate * t``) or ``"sine"``
            (``sine_amplitude * sin(2 pi t / sine_period)``).
        slope_rate: rise rate of the slope [m/s].
        sine_amplitude: amplitude of the sine [m].
        sine_period: period of the sine [s], > 0.
    """

    kind: str = "plane"
    slope_rate: float = DEFAULT_SLOPE_RATE
    sine_amplitude: float = DEFAULT_SINE_AMPLITUDE
    sine_period: float = DEFAULT_SINE_PERIOD

    def __post_init__(self) -> None:
        one_of("surface", self.kind, SURFACES)
        finite("env.slope_rate", self.slope_rate, "m/s")
        finite("env.sine_amplitude", self.sine_amplitude, "m")
        positive("env.sine_period", self.sine_period, "s")

    def position(self, t: np.ndarray) -> np.ndarray:
        """Return ``x_e`` [m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.kind == "slope":
            return self.slope_rate * t
        if self.kind == "sine":
            return self.sine_amplitude * np.sin(2.0 * math.pi * t / self.sine_period)
        return np.zeros_like(t)


@dataclass(frozen=True)
class Stiffness:
    """Time-varying contact stiffness ``k_e(t) = mean + amplitude sin(2 pi t / period)``.

    Attributes:
        mean: mean stiffness [N/m], > 0.
        amplitude: amplitude of the variation [N/m], >= 0 and below ``mean``.
        period: period of the variation [s], > 0.
    """

    mean: float = DEFAULT_STIFFNESS
    amplitude: float = DEFAULT_STIFFNESS_AMPLITUDE
    period: float = DEFAULT_STIFFNESS_PERIOD

    def __post_init__(self) -> None:
        positive("env.stiffness", self.mean, "N/m")
        amplitude = non_negative("env.stiffness_amplitude", self.amplitude, "N/m")
        if amplitude >= self.mean:
            # the spring must stay a spring: k_e > 0 at all times
            raise InvalidParameter(
                "env.stiffness_amplitude", self.amplitude, f"< env.stiffness = {self.mean:g} [N/m]"
            )
        positive("env.stiffness_period", self.period, "s")

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """Return ``k_e`` [N/m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return self.mean + self.amplitude * np.sin(2.0 * math.pi * t / self.period)

    @property
    def bounds(self) -> tuple[float, float]:
        """Smallest and largest stiffness over time [N/m]."""
        return self.mean - self.amplitude, self.mean + self.amplitude


@dataclass(frozen=True)
class Servo:
    """The inner position loop between the commanded and the actual tool position.

    Attributes:
        tau: time constant of a first-order lag [s]; 0 is the paper's ideal loop.
        delay_ticks: transport delay of the command, in control ticks (>= 0).
    """

    tau: float = 0.0
    delay_ticks: int = 0

    def __post_init__(self) -> None:
        non_negative("sim.servo_tau", self.tau, "s")
        if isinstance(self.delay_ticks, bool) or not isinstance(self.delay_ticks, int):
            raise InvalidParameter("sim.delay_ticks", self.delay_ticks, "an integer >= 0")
        if self.delay_ticks < 0:
            raise InvalidParameter("sim.delay_ticks", self.delay_ticks, "an integer >= 0")


@dataclass(frozen=True)
class Paper1DResult:
    """Time histories of one 1-D run, one entry per control tick.

    Attributes:
        t: tick times [s].
        force: measured contact force at the tick [N].
        setpoint: setpoint the controller used at the tick (TD-shaped for TD+AAC) [N].
        desired: the raw desired force [N].
        e: correction the controller commanded at the tick [m] (reaches the tool from the
            next tick on, later with a servo delay or lag).
        x: tool position at the tick [m].
        x_e: surface position at the tick [m].
        k_e: contact stiffness at the tick [N/m].
        controller: the controller's name.
        dt: control period [s].
        stability: the stability report checked before running, if any.
        diverged_at: time the run stopped as diverged [s] (the arrays end there), else None.
    """

    t: np.ndarray
    force: np.ndarray
    setpoint: np.ndarray
    desired: np.ndarray
    e: np.ndarray
    x: np.ndarray
    x_e: np.ndarray
    k_e: np.ndarray
    controller: str
    dt: float
    stability: StabilityReport | None = field(default=None, compare=False)
    diverged_at: float | None = None


def simulate(
    controller: ForceController,
    *,
    f_desired: float,
    duration: float,
    surface: Surface | None = None,
    stiffness: Stiffness | None = None,
    initial_gap: float = 0.0,
    servo: Servo | None = None,
) -> Paper1DResult:
    """Run the 1-D loop with an existing controller (reset first), starting at rest.

    Args:
        controller: any force controller; its ``dt`` is the tick [s].
        f_desired: desired force, a step applied at t = 0 [N], > 0.
        duration: simulated time [s], > 0 (``round(duration/dt)`` ticks).
        surface: the surface; the plane by default.
        stiffness: the contact stiffness; the paper's by default.
        initial_gap: distance between tool and surface at t = 0 [m], >= 0 (0 = touching).
        servo: inner position loop; ideal by default.

    Returns:
        The time histories; if the tool runs away (an unstable loop, see
        ``DIVERGENCE_DISTANCE``) they end at that tick and ``diverged_at`` says when.
    """
    surface = surface or Surface()
    stiffness = stiffness or Stiffness()
    servo = servo or Servo()
    dt = positive("sim.dt", controller.dt, "s")
    f_d = positive("setpoint.force", f_desired, "N")
    duration = positive("sim.duration", duration, "s")
    gap = non_negative("sim.initial_gap", initial_gap, "m")
    ticks = int(round(duration / dt))
    if ticks < 2:
        raise InvalidParameter("sim.duration", duration, f">= 2 ticks of sim.dt = {dt:g} [s]")

    t = np.arange(ticks) * dt
    x_e = surface.position(t)
    k_e = stiffness(t)
    controller.reset()
    e_limit = DIVERGENCE_DISTANCE + gap + float(np.max(np.abs(x_e)))
    force, setpoint, e_out, x_out = _loop(
        controller, f_d, x_e.tolist(), k_e.tolist(), gap, servo, e_limit
    )
    done = len(force)
    return Paper1DResult(
        t=t[:done],
        force=np.asarray(force),
        setpoint=np.asarray(setpoint),
        desired=np.full(done, f_d),
        e=np.asarray(e_out),
        x=np.asarray(x_out),
        x_e=x_e[:done],
        k_e=k_e[:done],
        controller=controller.name,
        dt=dt,
        diverged_at=float(t[done - 1]) if done < ticks else None,
    )


def _loop(
    controller: ForceController,
    f_d: float,
    x_e: list[float],
    k_e: list[float],
    x_d: float,
    servo: Servo,
    e_limit: float,
) -> tuple[list[float], list[float], list[float], list[float]]:
    """The per-tick loop, kept to plain floats and lists: it runs ~10^5-10^6 times per run.

    Stops after the first tick whose correction exceeds ``e_limit`` [m] (or is not finite); the
    lists then end with that tick.
    """
    ticks = len(x_e)
    force = [0.0] * ticks
    setpoint = [0.0] * ticks
    e_out = [0.0] * ticks
    x_out = [0.0] * ticks
    step = controller.step
    # Exact discretisation of x' = (x_c - x)/tau over one tick (zero-order hold on x_c).
    lag = 1.0 - math.exp(-controller.dt / servo.tau) if servo.tau > 0.0 else 1.0
    queue = deque([x_d] * servo.delay_ticks)
    x = x_d
    for i in range(ticks):
        depth = x_e[i] - x
        f = k_e[i] * depth if depth > 0.0 else 0.0
        e = step(f_d, f)
        force[i] = f
        setpoint[i] = controller.setpoint
        e_out[i] = e
        x_out[i] = x
        if not abs(e) <= e_limit:  # also catches NaN
            del force[i + 1 :], setpoint[i + 1 :], e_out[i + 1 :], x_out[i + 1 :]
            break
        x_cmd = x_d + e
        if queue:
            queue.append(x_cmd)
            x_cmd = queue.popleft()
        x += lag * (x_cmd - x)
    return force, setpoint, e_out, x_out


def check_settings(
    kind: str,
    *,
    m: float,
    b: float,
    dt: float,
    sigma: float,
    stiffness: Stiffness,
    k: float = 0.0,
    allow_unstable: bool = False,
    keys: dict[str, str] | None = None,
    suspects: tuple[str, ...] = (),
) -> StabilityReport:
    """Check the sampled loop's stability over the stiffness range before running.

    The check covers the ideal inner loop; a servo lag or delay only makes margins smaller.

    Args:
        kind: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``; AC is checked without its integrator.
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: per-tick adaptation gain [-] (ignored for AC).
        stiffness: the contact stiffness model; its bounds are checked.
        k: virtual stiffness [N/m].
        allow_unstable: return the report instead of raising when unstable.
        keys: setting names of ``m``, ``b``, ``dt``, ``k_e``, ``sigma`` for the message (see
            :data:`SETTING_KEYS`), e.g. ``{"dt": "variants.dt"}`` for the rate variants.
        suspects: which of them the user changed (named first).

    Returns:
        The stability report.

    Raises:
        UnstableSettings: the loop is unstable for some stiffness and ``allow_unstable`` is off;
            the message names the setting at fault and its nearest stable value.
    """
    one_of("controller", kind, CONTROLLERS)
    k_min, k_max = stiffness.bounds
    sigma = 0.0 if kind == "AC" else sigma
    report = _stability(m, b, dt, sigma, k_min, k_max, k)
    if not report.stable and not allow_unstable:
        names = {**SETTING_KEYS, **(keys or {})}
        message = explain_instability(
            m, b, dt, sigma, k_min, k_max, k, keys=names, suspects=tuple(suspects)
        )
        raise UnstableSettings(
            f"{kind}: {message} (pass allow_unstable / --allow-unstable to run it anyway)"
        )
    return report


@functools.lru_cache(maxsize=64)
def _stability(
    m: float, b: float, dt: float, sigma: float, k_e_min: float, k_e_max: float, k: float
) -> StabilityReport:
    """check_stability, memoised: AAC and TD+AAC share a loop, and a check costs ~0.1 s."""
    return check_stability(m=m, b=b, dt=dt, sigma=sigma, k_e_min=k_e_min, k_e_max=k_e_max, k=k)


def prepare(
    kind: str,
    *,
    m: float,
    b: float,
    dt: float,
    k: float = 0.0,
    sigma: float | None = None,
    r0: float | None = None,
    h0: float | None = None,
    stiffness: Stiffness | None = None,
    allow_unstable: bool = False,
    keys: dict[str, str] | None = None,
    suspects: tuple[str, ...] = (),
) -> tuple[ForceController, StabilityReport]:
    """Build a controller and check its loop's stability, without running anything.

    Args:
        kind: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``.
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        k: virtual stiffness [N/m].
        sigma: per-tick adaptation gain (AAC, TD+AAC) [-].
        r0: TD speed factor [N/s^2] (TD+AAC).
        h0: TD filter factor [s]; the control period by default.
        stiffness: the contact stiffness; the paper's by default.
        allow_unstable: return an unstable setup instead of raising.
        keys: setting names for the message (see :func:`check_settings`).
        suspects: the settings the user changed (see :func:`check_settings`).

    Returns:
        The fresh controller and its stability report.

    Raises:
        InvalidParameter: a setting the controller refuses.
        UnstableSettings: the loop is unstable and ``allow_unstable`` is off.
    """
    one_of("controller", kind, CONTROLLERS)
    stiffness = stiffness or Stiffness()
    options: dict[str, float | None] = {"k": k}
    if kind != "AC":
        options["sigma"] = sigma
    if kind == "TD+AAC":
        options.update(r0=r0, h0=h0)
    controller = make_controller(kind, m=m, b=b, dt=dt, **options)
    report = check_settings(
        kind,
        m=m,
        b=b,
        dt=dt,
        sigma=0.0 if sigma is None else sigma,
        stiffness=stiffness,
        k=k,
        allow_unstable=allow_unstable,
        keys=keys,
        suspects=suspects,
    )
    return controller, report


def run(
    kind: str,
    *,
    m: float,
    b: float,
    dt: float,
    f_desired: float,
    duration: float,
    k: float = 0.0,
    sigma: float | None = None,
    r0: float | None = None,
    h0: float | None = None,
    surface: Surface | None = None,
    stiffness: Stiffness | None = None,
    initial_gap: float = 0.0,
    servo: Servo | None = None,
    allow_unstable: bool = False,
) -> Paper1DResult:
    """Check stability, build the controller and run the 1-D loop.

    Arguments as for :func:`prepare` and :func:`simulate`.

    Returns:
        The time histories, with the stability report attached.
    """
    stiffness = stiffness or Stiffness()
    controller, report = prepare(
        kind,
        m=m,
        b=b,
        dt=dt,
        k=k,
        sigma=sigma,
        r0=r0,
        h0=h0,
        stiffness=stiffness,
        allow_unstable=allow_unstable,
    )
    result = simulate(
        controller,
        f_desired=f_desired,
        duration=duration,
        surface=surface,
        stiffness=stiffness,
        initial_gap=initial_gap,
        servo=servo,
    )
    return replace(result, stability=report)
