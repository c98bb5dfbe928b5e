"""The paper's 1-D loop for sweeps: one run as a row, and many runs at once on NumPy arrays.

:func:`paper_case` turns the settings of one 1-D run (the keys of
:data:`~fr5_admittance.paper.PAPER_SCHEMA`, plus its controller and surface) into a checked
:class:`PaperCase`, refusing what ``fr5-admittance paper`` refuses; :func:`scalar_run` runs it
with :func:`fr5_admittance.paper.loop.simulate` (the reference, built as the paper's
reproduction builds its runs); :func:`batch_run` runs many cases together: the same per-tick
loop written on arrays over the runs, in the same floating-point order, so each run equals its
scalar run (tests hold them to 1e-9 relative; they agree to the last bit in practice).

How the batch works: runs are grouped by control period and tick count (a group shares its
time axis). Everything that does not depend on the force (the surface ``x_e(t)``, the
stiffness ``k_e(t)`` and the TD-shaped setpoint) is computed once per distinct parameter set
for a block of ticks, with the very functions the scalar loop uses, then the closed loop
(contact with its damping, AC/AAC, the servo's delay and lag) steps all runs of the group
together, a NumPy operation per line of the scalar loop. A run whose correction runs away is
found at the end of its block (the first tick with ``|e|`` beyond the limit, as the scalar loop
stops) and dropped from the group; its later ticks are never counted. The metrics
(:func:`~fr5_admittance.analysis.metrics.force_metrics`) are accumulated per block, so no
run's history is kept unless asked for.

The arrays know the admittance family (AC, AAC, and either behind the tracking
differentiator: TD+AC, TD+AAC) with exact force readings. A run with a sensor model
(``sensor.*``: noise, bias, delay or filter) or another registered controller runs on the
scalar loop, one by one: the same results, without the speed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import one_of
from ..analysis.metrics import RISE_HIGH, RISE_LOW, SETTLING_BAND, force_metrics
from ..control.adaptive import AdaptiveAdmittanceController
from ..control.admittance import AdmittanceController
from ..control.controller import ForceController
from ..control.registry import TD_PREFIX, build_controller, check_controller
from ..control.shaped import SetpointShapedController
from ..control.stability import batched_loop_matrices
from ..control.td import TrackingDifferentiator
from ..errors import InvalidParameter, UnstableSettings
from ..paper.loop import DIVERGENCE_DISTANCE, SURFACES, paper_surface, simulate, surface_position
from ..paper.runs import check_sampling, check_settings, paper_sensor
from ..sim.sensor import ForceTorqueSensor
from ..sim.servo import JointServo
from ..world import PaperStiffness
from ..world.surface import Surface
from .spec import PAPER_PLANT

__all__ = [
    "SCALAR_BELOW",
    "BatchResult",
    "PaperCase",
    "batch_rows",
    "batch_run",
    "loop_is_stable",
    "paper_case",
    "scalar_row",
    "scalar_run",
]

#: Stiffness samples of the stability check (as ``control.stability``).
_STIFFNESS_SAMPLES = 201
#: Ticks per block of the batch loop: the force-independent signals and the metrics are
#: computed a block at a time; a block holds about this many run-ticks.
_BLOCK_ELEMENTS = 1 << 18
#: Groups (one period and length) of fewer runs than this run on the scalar loop: a tick on
#: arrays costs ~30 us whatever their size, a scalar tick 2-6 us.
SCALAR_BELOW = 12
#: Distinct TD parameter sets stepped one by one in plain floats (the exact scalar TD);
#: beyond this many they are stepped on arrays.
_SCALAR_TDS = 16
_SURFACE_CODES = {"plane": 0, "slope": 1, "sine": 2}
#: The stability names of the admittance loop's settings, for the fast verdict.
_ADMITTANCE_KINDS = {"AC": False, "AAC": True}


def loop_is_stable(
    m: float, b: float, dt: float, sigma: float, k_e_min: float, k_e_max: float, k: float = 0.0
) -> bool:
    """Return True iff the sampled AAC loop (AC for ``sigma = 0``) is stable over the range.

    The loop of :func:`fr5_admittance.control.stability.discrete_loop_matrices` at
    201 stiffness values, as :func:`~fr5_admittance.control.check_stability` checks it, but
    judged by the Schur-Cohn test on each characteristic polynomial instead of its
    eigenvalues: the same answer (but for radii within rounding of 1) at a fraction of the
    cost.
    """
    A = batched_loop_matrices(m, b, dt, sigma, np.linspace(k_e_min, k_e_max, _STIFFNESS_SAMPLES), k)
    n, size = A.shape[0], A.shape[1]
    # Faddeev-LeVerrier: the characteristic polynomial z^n + c[n-1] z^(n-1) + ... + c[0]
    coeffs = np.empty((n, size + 1))
    coeffs[:, 0] = 1.0
    M = np.broadcast_to(np.eye(size), A.shape)
    for step in range(1, size + 1):
        AM = A @ M
        c = -np.trace(AM, axis1=1, axis2=2) / step
        coeffs[:, step] = c
        M = AM + c[:, None, None] * np.eye(size)
    # Schur-Cohn: every root strictly inside the unit circle iff every reflection |k| < 1
    a = coeffs
    for degree in range(size, 0, -1):
        reflection = a[:, degree] / a[:, 0]
        if np.any(~(np.abs(reflection) < 1.0)):
            return False
        flipped = a[:, degree::-1][:, :degree]
        a = (a[:, :degree] - reflection[:, None] * flipped) / (1.0 - reflection**2)[:, None]
    return True


def _array_form(controller: ForceController) -> tuple[bool, bool] | None:
    """Return ``(adaptive, shaped)`` if the arrays run this controller, else None."""
    shaped = isinstance(controller, SetpointShapedController)
    inner = controller.controller if shaped else controller
    if shaped and type(controller.shaper) is not TrackingDifferentiator:
        return None
    if type(inner) is AdaptiveAdmittanceController:
        return True, shaped
    if type(inner) is AdmittanceController:
        return False, shaped
    return None


@dataclass(frozen=True)
class PaperCase:
    """One checked 1-D run: its settings, and the numbers the batch engine steps.

    Attributes:
        kind: the controller kind (``"AC"``, ``"TD+AAC"``, ... any registered one).
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        settings: every setting of the run (the paper schema's keys).
        dt: control period [s].
        duration: run length [s].
        ticks: ticks of the run.
        f_d: desired force [N].
        window: steady window [s].
        window_start: first tick of the steady window.
        gap: initial tool-surface gap [m].
        arrays: the batch engine can run it (no sensor model, a controller it knows).
        adaptive: the controller integrates the force error (AAC).
        shaped: the tracking differentiator shapes the setpoint (``TD+``).
        m, b, k, sigma: the controller (sigma 0 without adaptation) [kg, N s/m, N/m, -].
        r, h0: the TD's acceleration bound [N/s^2] and filter factor [s] (0 without TD).
        ideal: the servo is ideal (the tool is at the delayed command at once).
        lag: the lag servo's per-tick factor ``1 - exp(-dt/tau)`` (1 for an ideal servo).
        delay: the servo's transport delay [ticks].
        k_mean, k_amp, k_period: stiffness ``k_mean + k_amp sin(2 pi t / k_period)``.
        slope_rate, sine_amplitude, sine_period: the surface's parameters.
        damping: contact damping [N s/m].
    """

    kind: str
    surface: str
    settings: Mapping[str, Any] = field(repr=False, compare=False)
    dt: float
    duration: float
    ticks: int
    f_d: float
    window: float
    window_start: int
    gap: float
    arrays: bool
    adaptive: bool
    shaped: bool
    m: float
    b: float
    k: float
    sigma: float
    r: float
    h0: float
    ideal: bool
    lag: float
    delay: int
    k_mean: float
    k_amp: float
    k_period: float
    slope_rate: float
    sine_amplitude: float
    sine_period: float
    damping: float

    def controller(self) -> ForceController:
        """Return a fresh controller of this case (as the paper's reproduction builds it)."""
        return build_controller(self.kind, _controller_values(self.settings), self.dt)

    def objects(self) -> tuple[Surface, PaperStiffness, JointServo, ForceTorqueSensor | None]:
        """Return the surface, stiffness, servo and sensor of :func:`simulate` for this case."""
        s = self.settings
        return (
            paper_surface(self.surface, self.slope_rate, self.sine_amplitude, self.sine_period),
            PaperStiffness(self.k_mean, self.k_amp, self.k_period),
            JointServo(self.dt, self.gap, s["servo.kind"], s["servo.tau"] or None, self.delay),
            paper_sensor(s, self.dt),
        )


def _controller_values(settings: Mapping[str, Any]) -> dict[str, Any]:
    """The settings a 1-D controller is built from: sigma from K_I where that is given."""
    dt = settings["sim.dt"]
    ki = settings["controller.ki"]
    sigma = ki * dt if ki else settings["controller.sigma"]
    return {**settings, "controller.sigma": sigma, "controller.ki": 0.0}


def paper_case(
    settings: Mapping[str, Any],
    controller: str,
    surface: str,
    *,
    allow_unstable: bool = False,
    changed: Iterable[str] = (),
) -> PaperCase:
    """Return the checked case of one 1-D run, refusing what ``fr5-admittance paper`` refuses.

    The checks come in the reproduction's order: settings that contradict each other, the
    loop's stability, the controller's own limits, a sine the period cannot sample; then what
    a run and its metrics need (two ticks, a steady window holding two ticks).

    Args:
        settings: the run's settings (every key of the paper schema).
        controller: any registered controller kind.
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        allow_unstable: skip the stability check.
        changed: the settings the sweep sets (a stability message names those first).

    Raises:
        InvalidParameter: a setting the loop refuses (named by its key).
        UnstableSettings: the sampled loop is unstable over the stiffness range.
        ConfigError: an unknown controller kind.
    """
    s = settings
    one_of("surface", surface, SURFACES)
    check_settings(s)
    dt, duration, window = s["sim.dt"], s["sim.duration"], s["sim.steady_window"]
    values = _controller_values(s)
    k_mean, k_amp = s["env.stiffness"], s["env.stiffness_amplitude"]
    bounds = (k_mean - k_amp, k_mean + k_amp)
    built: ForceController | None = None
    refused: InvalidParameter | None = None
    try:
        built = build_controller(controller, values, dt)
    except InvalidParameter as error:  # reported after the stability, as the paper does
        refused = error
    form = None if built is None else _array_form(built)
    if not allow_unstable:
        _check_stability(controller, values, dt, bounds, tuple(changed), built, form)
    if refused is not None:
        raise refused
    assert built is not None
    if surface == "sine":
        check_sampling(s, ("sim.dt",))
    ticks = int(round(duration / dt))
    if ticks < 2:
        raise InvalidParameter("sim.duration", duration, f">= 2 ticks of sim.dt = {dt:g} [s]")
    t_last = float(ticks - 1) * dt
    if window > t_last:
        raise InvalidParameter(
            "sim.steady_window",
            window,
            f"<= {t_last:g} [s], the time of the run's last tick ({ticks} ticks of {dt:g} s)",
        )
    threshold = t_last - window  # force_metrics' window: ticks with t >= t_last - window
    start = max(0, int(math.floor(threshold / dt)) - 2)
    while float(start) * dt < threshold:
        start += 1
    while start > 0 and float(start - 1) * dt >= threshold:
        start -= 1
    if ticks - start < 2:
        raise InvalidParameter("sim.steady_window", window, "a window holding >= 2 ticks")
    adaptive, shaped = form if form is not None else (False, False)
    inner = getattr(built, "controller", built)
    td = getattr(built, "shaper", None)
    lag_servo = s["servo.kind"] == "lag"
    tau = float(s["servo.tau"])
    return PaperCase(
        kind=controller,
        surface=surface,
        settings=dict(s),
        dt=float(dt),
        duration=float(duration),
        ticks=ticks,
        f_d=float(s["setpoint.force"]),
        window=float(window),
        window_start=start,
        gap=float(s["sim.initial_gap"]),
        arrays=form is not None and paper_sensor(s, dt) is None,
        adaptive=adaptive,
        shaped=shaped,
        m=float(getattr(inner, "m", 0.0)),
        b=float(getattr(inner, "b", 0.0)),
        k=float(getattr(inner, "k", 0.0)),
        sigma=float(inner.sigma) if adaptive else 0.0,
        r=float(td.r) if shaped else 0.0,
        h0=float(td.h0) if shaped else 0.0,
        ideal=not lag_servo,
        # as JointServo discretises the lag: exact for a command held over the tick
        lag=1.0 - math.exp(-float(dt) / tau) if lag_servo else 1.0,
        delay=int(s["servo.delay_ticks"]),
        k_mean=float(k_mean),
        k_amp=float(k_amp),
        k_period=float(s["env.stiffness_period"]),
        slope_rate=float(s["surface.slope_rate"]),
        sine_amplitude=float(s["surface.sine_amplitude"]),
        sine_period=float(s["surface.sine_period"]),
        damping=float(s["env.damping"]),
    )


def _check_stability(
    kind: str,
    values: Mapping[str, Any],
    dt: float,
    bounds: tuple[float, float],
    changed: tuple[str, ...],
    built: ForceController | None,
    form: tuple[bool, bool] | None,
) -> None:
    """The registry's stability check of ``kind``, with a fast verdict for the admittance loop.

    A check costs ~0.1 s and a sweep may hold thousands of distinct loops: a controller of
    the admittance family is first judged by :func:`loop_is_stable`; only a loop found
    unstable goes to the registry's check, whose message names the setting at fault.
    """
    name = kind.removeprefix(TD_PREFIX)
    if form is not None and name in _ADMITTANCE_KINDS:
        sigma = float(built.controller.sigma if form[1] else built.sigma) if form[0] else 0.0
        m, b, k = values["controller.m"], values["controller.b"], values["controller.k"]
        if loop_is_stable(m, b, dt, sigma, bounds[0], bounds[1], k):
            return
    try:
        check_controller(kind, values, dt, bounds, changed, "sim.dt")
    except UnstableSettings as error:
        raise UnstableSettings(
            f"{kind}: {error} (allow_unstable = true in the spec runs it anyway)"
        ) from None


@dataclass
class BatchResult:
    """What one 1-D run gave, from either engine.

    The force metrics are those of the force the controller was given (the measured one) and,
    ``*_true``, of the true contact force; without a sensor model the two are the same force.

    Attributes:
        ticks: ticks run (fewer than planned if it diverged).
        diverged_at: time of the last tick of a diverged run [s], else None.
        e_limit: the correction beyond which the run counts as diverged [m].
        peak, overshoot, band, rms, settling, rise: the force metrics (None where
            :func:`force_metrics` has none, and all but the peak for a diverged run).
        peak_true, overshoot_true, band_true, rms_true: those of the true force.
        force, measured, setpoint, e, x: the histories, if they were recorded.
    """

    ticks: int
    diverged_at: float | None
    e_limit: float
    peak: float
    overshoot: float | None = None
    band: float | None = None
    rms: float | None = None
    settling: float | None = None
    rise: float | None = None
    peak_true: float | None = None
    overshoot_true: float | None = None
    band_true: float | None = None
    rms_true: float | None = None
    force: np.ndarray | None = None
    measured: np.ndarray | None = None
    setpoint: np.ndarray | None = None
    e: np.ndarray | None = None
    x: np.ndarray | None = None

    def same_truth(self) -> None:
        """Set the true-force metrics to the measured ones (exact readings)."""
        self.peak_true, self.overshoot_true = self.peak, self.overshoot
        self.band_true, self.rms_true = self.band, self.rms


def scalar_run(case: PaperCase, keep: bool = True) -> BatchResult:
    """Run one case with :func:`simulate` and :func:`force_metrics` (the reference).

    ``keep`` keeps the histories in the result.
    """
    surface, stiffness, servo, sensor = case.objects()
    result = simulate(
        case.controller(),
        f_desired=case.f_d,
        duration=case.duration,
        surface=surface,
        stiffness=stiffness,
        initial_gap=case.gap,
        servo=servo,
        sensor=sensor,
        damping=case.damping,
    )
    x_e = surface_position(surface, np.arange(case.ticks) * case.dt)
    out = BatchResult(
        ticks=len(result.t),
        diverged_at=result.diverged_at,
        e_limit=DIVERGENCE_DISTANCE + case.gap + float(np.max(np.abs(x_e))),
        peak=float(np.max(result.measured)),
        peak_true=float(np.max(result.force)),
    )
    if keep:
        out.force, out.measured = result.force, result.measured
        out.setpoint, out.e, out.x = result.setpoint, result.e, result.x
    if result.diverged_at is None:
        m = force_metrics(result.t, result.measured, case.f_d, case.window)
        out.overshoot, out.band, out.rms = m.overshoot, m.steady_state_band, m.rms
        out.settling, out.rise = m.settling_time, m.rise_time
        true = force_metrics(result.t, result.force, case.f_d, case.window)
        out.overshoot_true, out.band_true, out.rms_true = (
            true.overshoot,
            true.steady_state_band,
            true.rms,
        )
    return out


# --- the batch engine -----------------------------------------------------------------------


def _unique(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(distinct rows, index of each row's distinct row)``."""
    distinct, inverse = np.unique(rows, axis=0, return_inverse=True)
    return distinct, inverse.reshape(-1)


def _surface_of(row: np.ndarray) -> Surface:
    """The real surface of a distinct ``(code, slope, amplitude, period)`` row."""
    code, slope, amp, period = row.tolist()
    kind = SURFACES[int(code)]
    if kind == "plane":
        return paper_surface("plane")
    if kind == "slope":
        return paper_surface("slope", slope_rate=slope)
    return paper_surface("sine", sine_amplitude=amp, sine_period=period)


def _max_abs_surface(surface: Surface, ticks: int, dt: float) -> float:
    """``max |x_e(t)|`` over the run's ticks, as :func:`simulate` computes it."""
    best = 0.0
    step = 1 << 16
    for i0 in range(0, ticks, step):
        t = np.arange(i0, min(ticks, i0 + step)) * dt
        best = max(best, float(np.max(np.abs(surface_position(surface, t)))))
    return best


class _Signals:
    """The force-independent signals of a group, a block of ticks at a time.

    Each comes as a 2-D array: ``(B, 1)`` when every run shares it, ``(1, N)`` when it is
    constant in time, ``(B, N)`` otherwise; the stiffness also as ``mean + amp * s(t)`` with
    one shared ``s(t)`` (:class:`_Scaled`), the common case of a swept mean stiffness. The
    surface is :func:`surface_position` of each distinct surface, the stiffness the
    arithmetic of :class:`PaperStiffness` (``math.sin`` per tick), the TD its own steps.
    """

    def __init__(self, cases: Sequence[PaperCase], dt: float) -> None:
        self.dt = dt
        n = len(cases)
        surf = np.array(
            [
                (_SURFACE_CODES[c.surface], c.slope_rate, c.sine_amplitude, c.sine_period)
                for c in cases
            ]
        )
        surf[surf[:, 0] == 0, 1:] = 0.0  # every plane is the same plane
        surf[surf[:, 0] == 1, 2:] = 0.0  # a slope has no sine
        surf[surf[:, 0] == 2, 1] = 0.0  # a sine has no slope
        distinct, self.surface_of = _unique(surf)
        self.surfaces = [_surface_of(row) for row in distinct]
        self.stiff = np.array([(c.k_mean, c.k_amp, c.k_period) for c in cases])
        self._distinct()
        self.f_d = np.array([c.f_d for c in cases])
        self.has_td = np.array([c.shaped for c in cases])
        td = np.array([(c.f_d, c.r, c.h0) for c in cases], dtype=float)
        self.tds, td_of = (
            _unique(td[self.has_td]) if self.has_td.any() else (np.empty((0, 3)), None)
        )
        self.td_of = np.zeros(n, dtype=int)
        if td_of is not None:
            self.td_of[self.has_td] = td_of
        self._td_state = np.zeros((len(self.tds), 2))  # v1, v2 of each distinct TD
        self._td_objects = None
        if 0 < len(self.tds) <= _SCALAR_TDS:
            self._td_objects = [TrackingDifferentiator(r, dt, h0=h) for _, r, h in self.tds]

    def keep(self, alive: np.ndarray) -> None:
        """Drop the runs not in ``alive`` (a boolean mask over the present runs)."""
        self.surface_of = self.surface_of[alive]
        self.stiff = self.stiff[alive]
        self.f_d = self.f_d[alive]
        self.has_td = self.has_td[alive]
        self.td_of = self.td_of[alive]
        self._distinct()

    def _distinct(self) -> None:
        """Find what the present runs share (once, not every block)."""
        present = bool(self.stiff.size)
        self._used = np.unique(self.surface_of)
        self._one_stiffness = present and len(_unique(self.stiff)[0]) == 1
        self._periods, period_of = np.unique(self.stiff[:, 2], return_inverse=True)
        self._period_of = period_of.reshape(-1)

    def block(self, i0: int, i1: int):
        """Return ``(x_e, k_e, setpoint)`` for ticks ``i0 .. i1 - 1`` (see the class doc)."""
        t = np.arange(i0, i1) * self.dt  # as simulate's np.arange(ticks) * dt
        return self._surface(t), self._stiffness(t), self._setpoint(t.size)

    def _surface(self, t: np.ndarray) -> np.ndarray:
        """``x_e(t)`` of every present run."""
        used = self._used
        if used.size == 1:
            return surface_position(self.surfaces[int(used[0])], t)[:, None]
        columns = np.empty((t.size, len(self.surfaces)))
        for u in used.tolist():
            columns[:, u] = surface_position(self.surfaces[u], t)
        return columns[:, self.surface_of]

    def _stiffness(self, t: np.ndarray):
        """``k_e(t)`` as :meth:`PaperStiffness.__call__` computes it, tick by tick."""
        mean, amp, period = self.stiff.T
        if not np.any(amp != 0.0):
            return mean[None, :].copy()  # k0 + 0.0 * sin(...) = k0
        times = t.tolist()
        periods, period_of = self._periods, self._period_of
        basis = np.empty((t.size, periods.size))
        for p, value in enumerate(periods.tolist()):
            omega = 2.0 * math.pi / value  # PaperStiffness._omega
            basis[:, p] = [math.sin(omega * ti) for ti in times]
        if self._one_stiffness:
            return mean[0] + amp[0] * basis[:, :1]
        if periods.size == 1:
            return _Scaled(mean, amp, basis[:, 0])
        return mean[None, :] + amp[None, :] * basis[:, period_of]

    def _setpoint(self, size: int) -> np.ndarray:
        """The setpoint the inner controller sees: the desired force, or the TD's output."""
        if not self.has_td.any():
            if np.all(self.f_d == self.f_d[0]):
                return np.full((1, 1), self.f_d[0])
            return self.f_d[None, :]
        tds = self._td_block(size)
        if self.has_td.all() and tds.shape[1] == 1:
            return tds
        return np.where(self.has_td[None, :], tds[:, self.td_of], self.f_d[None, :])

    def _td_block(self, size: int) -> np.ndarray:
        """Step every distinct TD ``size`` ticks; return their outputs (size, distinct)."""
        out = np.empty((size, len(self.tds)))
        if self._td_objects is not None:
            for u, td in enumerate(self._td_objects):
                target = float(self.tds[u, 0])
                step = td.step
                out[:, u] = [step(target) for _ in range(size)]
            return out
        target, r, h = self.tds[:, 0], self.tds[:, 1], self.tds[:, 2]
        v1, v2 = self._td_state[:, 0].copy(), self._td_state[:, 1].copy()
        d = r * h
        d0 = h * d
        dd, r8, minus_r = d * d, 8.0 * r, -r
        dt = self.dt
        for j in range(size):  # fhan and eq. 9, as control.td computes them
            x1 = v1 - target
            y = x1 + h * v2
            ay = np.abs(y)
            a_far = v2 + 0.5 * (np.sqrt(dd + r8 * ay) - d) * np.sign(y)
            a = np.where(ay > d0, a_far, v2 + y / h)
            accel = np.where(np.abs(a) > d, minus_r * np.sign(a), minus_r * a / d)
            v1 = v1 + dt * v2
            v2 = v2 + dt * accel
            out[j] = v1
        self._td_state[:, 0], self._td_state[:, 1] = v1, v2
        return out


def _per_tick(signal: np.ndarray) -> tuple[Any, bool]:
    """Return ``(values, per tick?)``: one value for every tick, or one for each tick.

    Values shared by every run come as scalars (a float list for each tick), the others as
    arrays over the runs.
    """
    ticks, runs = signal.shape
    if runs == 1:
        return (signal[:, 0].copy(), True) if ticks > 1 else (signal[0, 0], False)
    return (signal, True) if ticks > 1 else (signal[0], False)


@dataclass(frozen=True)
class _Scaled:
    """A stiffness ``mean + amp * s(t)`` with one ``s(t)`` shared by the runs."""

    mean: np.ndarray
    amp: np.ndarray
    s: np.ndarray


def batch_run(
    cases: Sequence[PaperCase],
    record: bool = False,
    block_ticks: int | None = None,
    scalar_below: int = SCALAR_BELOW,
) -> list[BatchResult]:
    """Run every case; return one :class:`BatchResult` per case, in order.

    Cases the arrays run (:attr:`PaperCase.arrays`) go on arrays, a group per period and
    length; the others, and groups of fewer than ``scalar_below`` runs, on the scalar loop.

    Args:
        cases: checked cases (:func:`paper_case`); any mix of periods, controllers, surfaces.
        record: keep each run's histories (force, setpoint, e, x), as the scalar loop does.
        block_ticks: ticks per block (default: about ``2^18`` run-ticks a block).
        scalar_below: groups of fewer runs go to the scalar loop (the same results, sooner);
            recording always uses the arrays.
    """
    results: list[BatchResult | None] = [None] * len(cases)
    groups: dict[tuple, list[int]] = {}
    for i, case in enumerate(cases):
        if case.arrays:
            groups.setdefault((case.dt, case.ticks), []).append(i)
        else:
            results[i] = scalar_run(case, keep=record)
    with np.errstate(all="ignore"):  # runs that diverge overflow before they are dropped
        for (dt, ticks), members in groups.items():
            if len(members) < scalar_below and not record:
                for i in members:  # a few runs: the scalar loop is faster than the arrays
                    results[i] = scalar_run(cases[i], keep=False)
                continue
            chunk = [cases[i] for i in members]
            for i, result in zip(
                members, _run_group(chunk, dt, ticks, record, block_ticks), strict=True
            ):
                results[i] = result
    return results  # type: ignore[return-value]


def _run_group(
    cases: Sequence[PaperCase],
    dt: float,
    ticks: int,
    record: bool,
    block_ticks: int | None,
) -> list[BatchResult]:
    n = len(cases)
    signals = _Signals(cases, dt)
    col = lambda name: np.array([getattr(c, name) for c in cases], dtype=float)  # noqa: E731
    m, b, k, sigma, f_d = col("m"), col("b"), col("k"), col("sigma"), col("f_d")
    gap, lag, damping = col("gap"), col("lag"), col("damping")
    ideal = np.array([c.ideal for c in cases], dtype=bool)
    delay = np.array([c.delay for c in cases], dtype=int)
    window_start = np.array([c.window_start for c in cases], dtype=int)
    # max |x_e| over the run, once per distinct surface (a sine costs a pass over the ticks)
    reach = [_max_abs_surface(surface, ticks, dt) for surface in signals.surfaces]
    limits = np.array(
        [
            DIVERGENCE_DISTANCE + c.gap + reach[u]
            for c, u in zip(cases, signals.surface_of.tolist(), strict=True)
        ]
    )
    case_limits = limits.copy()
    # AC is AAC with sigma = 0 to the last bit (phi stays 0): one group for both
    adaptive = any(case.adaptive for case in cases)
    any_k = bool(np.any(k != 0.0))
    unit_m = bool(np.all(m == 1.0))
    any_gap = bool(np.any(gap != 0.0))
    damped = bool(np.any(damping != 0.0))
    step = np.float64(dt)  # a NumPy scalar is a faster ufunc operand than a float here
    inv_dt = np.float64(1.0 / dt)  # the loop's 1 / controller.dt
    ring_size = int(delay.max()) + 1
    delayed = ring_size > 1

    # the loop's state, one entry per present run
    ids = np.arange(n)  # case index of each present run
    x = gap.copy()
    x_prev = gap.copy()
    xe_prev: Any = None  # the surface at the tick before (contact damping)
    e = np.zeros(n)
    e_dot = np.zeros(n)
    phi = np.zeros(n)
    err = np.zeros(n)
    ring = np.repeat(gap[None, :], ring_size, axis=0) if delayed else None
    # metrics of every case
    peak = np.full(n, -np.inf)
    band = np.zeros(n)
    sumsq = np.zeros(n)
    last_out = np.full(n, -1)
    first_low = np.full(n, -1)
    first_high = np.full(n, -1)
    done = np.full(n, ticks)
    diverged = np.zeros(n, dtype=bool)
    histories = [[] for _ in range(n)] if record else None

    per_block = block_ticks or max(16, min(4096, _BLOCK_ELEMENTS // max(1, n)))
    tmp = np.empty(n)
    u = np.empty(n)
    depth = np.empty(n)
    cmd = np.empty(n)
    # the ufuncs, with the output as a positional argument: NumPy parses ``out=`` slowly, and
    # these calls are most of the loop's cost
    add, subtract, multiply, divide = np.add, np.subtract, np.multiply, np.divide
    # block buffers, reused: forces, corrections, scratch (first touch of fresh pages is slow)
    f_buffer = np.empty((per_block, n))
    e_buffer = np.empty((per_block, n))
    scratch = np.empty((per_block, n))
    for i0 in range(0, ticks, per_block):
        i1 = min(ticks, i0 + per_block)
        nb = i1 - i0
        present = ids.size
        if present == 0:
            break
        all_ideal, no_ideal = bool(ideal.all()), not bool(ideal.any())
        x_e, k_e, setpoint = signals.block(i0, i1)
        scaled = isinstance(k_e, _Scaled)
        if scaled:
            ke = np.empty(present)
            k_mean, k_amp, k_s = k_e.mean, k_e.amp, k_e.s
        # a signal shared by every run is taken as a scalar, one per tick
        x_rows, x_each = _per_tick(x_e)
        s_rows, s_each = _per_tick(setpoint)
        if not scaled:
            k_rows, k_each = _per_tick(k_e)
        if damped and xe_prev is None:  # tick 0: the surface has not moved (x_e - x_e = 0)
            xe_prev = x_rows[0] if x_each else x_rows
        zeros = np.zeros(present)
        F = f_buffer[:nb, :present]
        E = e_buffer[:nb, :present]
        X = np.empty((nb, present)) if record else None
        for j in range(nb):
            i = i0 + j
            xe_j = x_rows[j] if x_each else x_rows
            if scaled:  # k_e = mean + amp * sin(...)
                multiply(k_amp, k_s[j], ke)
                add(k_mean, ke, ke)
                ke_j = ke
            else:
                ke_j = k_rows[j] if k_each else k_rows
            sp_j = s_rows[j] if s_each else s_rows
            if record:
                X[j] = x
            # contact: f = k_e * depth if depth > 0 else 0
            subtract(xe_j, x, depth)
            np.maximum(depth, zeros, out=depth)
            f = F[j]
            multiply(ke_j, depth, f)
            if damped:  # f = max(0, f - c * outward / dt) while f > 0, outward = x' - x_e'
                outward = (x - x_prev) - (xe_j - xe_prev)
                less = f - damping * outward * inv_dt
                pressed = (f > 0.0) & (damping != 0.0)
                f[pressed] = np.where(less > 0.0, less, 0.0)[pressed]
                xe_prev = xe_j
            # AAC: phi += sigma * err_prev / b, then err_prev = F_d - F
            if adaptive:
                multiply(sigma, err, tmp)
                divide(tmp, b, tmp)
                add(phi, tmp, phi)
            subtract(sp_j, f, err)
            # drive = F - F_d - b*phi and e_dd = (drive - b*e_dot - k*e)/m, computed negated:
            # w = ((F_d - F) + b*phi) + b*e_dot (+ k*e) (/ m) = -e_dd to the last bit, since
            # a - b = -(b - a) and (-a) - b = -(a + b) in floating point
            if adaptive:  # (x + y = y + x and x * y = y * x exactly: in place where it can)
                multiply(phi, b, u)
                add(u, err, u)
                multiply(b, e_dot, tmp)
                add(u, tmp, u)
            else:
                multiply(e_dot, b, u)
                add(u, err, u)
            if any_k:
                multiply(k, e, tmp)
                add(u, tmp, u)
            if not unit_m:
                divide(u, m, u)
            # semi-implicit Euler: e_dot += dt*e_dd (= e_dot - dt*w), e += dt*e_dot
            multiply(u, step, u)
            subtract(e_dot, u, e_dot)
            multiply(e_dot, step, tmp)
            add(e, tmp, E[j])
            e = E[j]
            # servo: x_cmd = x_d + e, through the delay; ideal: x = x_cmd, lag: x += g (x_cmd - x)
            if damped:
                x_prev[:] = x
            if any_gap:
                add(gap, e, cmd)
                command = cmd
            else:
                command = e
            if delayed:
                ring[i % ring_size] = command
                command = ring[(i - delay) % ring_size, np.arange(present)]
            if all_ideal:
                x[:] = command
            else:
                subtract(command, x, tmp)
                multiply(lag, tmp, tmp)
                if no_ideal:
                    add(x, tmp, x)
                else:
                    x[:] = np.where(ideal, command, x + tmp)
        e = E[nb - 1].copy()

        # runs whose correction ran away stop after that tick, as the scalar loop does
        # |e| <= limit for every tick iff max(e) <= limit and -min(e) <= limit (NaN fails)
        dying = ~((E.max(axis=0) <= limits) & (-E.min(axis=0) <= limits))
        stops = np.full(present, nb)
        for c in np.flatnonzero(dying):
            stop = int(np.argmax(~(np.abs(E[:, c]) <= limits[c])))
            stops[c] = stop + 1
            case_id = ids[c]
            peak[case_id] = max(peak[case_id], float(np.max(F[: stop + 1, c])))
            done[case_id] = i0 + stop + 1
            diverged[case_id] = True
        if record:
            sp_full = np.broadcast_to(setpoint, (nb, present))
            for c in range(present):
                stop = stops[c]
                histories[ids[c]].append(
                    (
                        F[:stop, c].copy(),
                        sp_full[:stop, c].copy(),
                        E[:stop, c].copy(),
                        X[:stop, c].copy(),
                    )
                )
        survivors = ~dying
        if dying.any():
            F, ids_alive = F[:, survivors], ids[survivors]
        else:
            ids_alive = ids
        if ids_alive.size:
            _block_metrics(
                F,
                scratch[:nb, : ids_alive.size],
                i0,
                ids_alive,
                f_d,
                window_start,
                peak,
                band,
                sumsq,
                last_out,
                first_low,
                first_high,
            )
        if damped and xe_prev is not None and np.ndim(xe_prev):
            xe_prev = np.array(xe_prev)  # a copy: the block's arrays are rebuilt
        if dying.any():
            ids = ids_alive
            x, x_prev, e, e_dot, phi, err = (
                x[survivors],
                x_prev[survivors],
                e[survivors],
                e_dot[survivors],
                phi[survivors],
                err[survivors],
            )
            m, b, k, sigma, gap, lag, damping, ideal = (
                m[survivors],
                b[survivors],
                k[survivors],
                sigma[survivors],
                gap[survivors],
                lag[survivors],
                damping[survivors],
                ideal[survivors],
            )
            delay, limits = delay[survivors], limits[survivors]
            if damped and np.ndim(xe_prev):
                xe_prev = xe_prev[survivors]
            if delayed:
                ring = ring[:, survivors]
            signals.keep(survivors)
            tmp, u, depth, cmd = (np.empty(ids.size) for _ in range(4))

    results = []
    for c, case in enumerate(cases):
        t_of = lambda tick: float(tick) * dt  # noqa: E731  (t = arange(ticks) * dt)
        result = BatchResult(
            ticks=int(done[c]),
            diverged_at=t_of(done[c] - 1) if diverged[c] else None,
            e_limit=float(case_limits[c]),
            peak=float(peak[c]),
        )
        if not diverged[c]:
            result.overshoot = max(0.0, float(peak[c]) - case.f_d)
            result.band = float(band[c])
            result.rms = math.sqrt(float(sumsq[c]) / (ticks - case.window_start))
            if last_out[c] < 0:
                result.settling = 0.0
            elif last_out[c] == ticks - 1:
                result.settling = None
            else:
                result.settling = t_of(last_out[c] + 1) - 0.0
            result.rise = None if first_high[c] < 0 else t_of(first_high[c]) - t_of(first_low[c])
        result.same_truth()  # exact readings: the controller was given the true force
        if record:
            parts = histories[c]
            result.force, result.setpoint, result.e, result.x = (
                np.concatenate([p[q] for p in parts]) for q in range(4)
            )
            result.measured = result.force
        results.append(result)
    return results


def _block_metrics(
    F: np.ndarray,
    scratch: np.ndarray,
    i0: int,
    ids: np.ndarray,
    f_d: np.ndarray,
    window_start: np.ndarray,
    peak: np.ndarray,
    band: np.ndarray,
    sumsq: np.ndarray,
    last_out: np.ndarray,
    first_low: np.ndarray,
    first_high: np.ndarray,
) -> None:
    """Fold one block of forces (ticks ``i0 ..``, runs ``ids``) into the running metrics.

    As :func:`~fr5_admittance.analysis.metrics.force_metrics` computes them on the whole run.
    """
    nb = F.shape[0]
    target = f_d[ids]
    top, bottom = F.max(axis=0), F.min(axis=0)
    peak[ids] = np.maximum(peak[ids], top)
    # F - F_d rounds monotonically in F: its extremes are those of F, less F_d
    above, below = top - target, bottom - target
    # settling: the last tick with |F - F_d| beyond the 2 % band
    limit = SETTLING_BAND * target
    any_out = (above > limit) | (-below > limit)
    if any_out.any():
        columns = np.flatnonzero(any_out)
        # runs still outside at the block's last tick (never settling ones): no search
        at_end = np.abs(F[nb - 1, columns] - target[columns]) > limit[columns]
        last_out[ids[columns[at_end]]] = i0 + nb - 1
        columns = columns[~at_end]
        if columns.size:
            outside = np.abs(F[:, columns] - target[columns][None, :]) > limit[columns][None, :]
            last_out[ids[columns]] = i0 + nb - 1 - np.argmax(outside[::-1], axis=0)
    # steady window: ticks >= window_start (band and RMS)
    starts = window_start[ids]
    if i0 >= starts.max():  # the whole block is in every run's window
        band[ids] = np.maximum(band[ids], np.maximum(above, -below))
        error = np.subtract(F, target[None, :], out=scratch)
        sumsq[ids] += np.einsum("ij,ij->j", error, error)
    elif i0 + nb > starts.min():
        error = F - target[None, :]
        inside = np.arange(i0, i0 + nb)[:, None] >= starts[None, :]
        band[ids] = np.maximum(band[ids], np.max(np.where(inside, np.abs(error), 0.0), axis=0))
        sumsq[ids] += np.sum(np.where(inside, error * error, 0.0), axis=0)
    # rise: the first ticks at 10 % and at 90 % of the target
    for first, fraction in ((first_low, RISE_LOW), (first_high, RISE_HIGH)):
        missing = first[ids] < 0
        if missing.any():
            level = fraction * target[missing]
            hit = top[missing] >= level
            if hit.any():
                reached = F[:, missing][:, hit] >= level[hit][None, :]
                first[ids[missing][hit]] = i0 + np.argmax(reached, axis=0)


# --- rows -----------------------------------------------------------------------------------


def _row(case: PaperCase, result: BatchResult, name: str, seconds: float) -> dict[str, Any]:
    from ..runs import SUMMARY_KEYS

    row: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
    status = "completed" if result.diverged_at is None else "diverged"
    row.update(
        scenario=name,
        plant=PAPER_PLANT,
        controller=case.kind,
        status=status,
        ticks=result.ticks,
        ticks_planned=case.ticks,
        force_N=case.f_d,
        steady_window_s=case.window,
        peak_N=result.peak,
        overshoot_N=result.overshoot,
        steady_state_band_N=result.band,
        rms_N=result.rms,
        settling_time_s=result.settling,
        rise_time_s=result.rise,
        peak_true_N=result.peak_true,
        overshoot_true_N=result.overshoot_true,
        steady_state_band_true_N=result.band_true,
        rms_true_N=result.rms_true,
        ticks_per_s=result.ticks / seconds if seconds > 0 else None,
    )
    if result.diverged_at is not None:
        row.update(
            status_tick=result.ticks - 1,
            status_time_s=result.diverged_at,
            reason=(
                f"the correction passed {result.e_limit:.4g} m (the surface's range plus "
                f"{DIVERGENCE_DISTANCE:g} m) at t = {result.diverged_at:.4g} s"
            ),
        )
    return row


def scalar_row(case: PaperCase, name: str = "paper") -> dict[str, Any]:
    """Run one case with the scalar loop; return its row (the keys of ``polish --json``)."""
    start = time.perf_counter()
    result = scalar_run(case, keep=False)
    return _row(case, result, name, time.perf_counter() - start)


def batch_rows(cases: Sequence[PaperCase], name: str = "paper") -> list[dict[str, Any]]:
    """Run the cases with the batch engine; return one row each (wall time shared evenly)."""
    start = time.perf_counter()
    results = batch_run(cases)
    share = (time.perf_counter() - start) / max(1, len(cases))
    return [_row(c, r, name, share) for c, r in zip(cases, results, strict=True)]
