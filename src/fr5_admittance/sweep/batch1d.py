"""The paper's 1-D loop for sweeps: one run as a row, and many runs at once on NumPy arrays.

:func:`paper_case` turns the ``paper`` settings of one run (plus its controller and surface)
into a checked :class:`PaperCase`, refusing what the paper loop refuses; :func:`scalar_row`
runs it with :func:`fr5_admittance.sim.paper1d.simulate` (the reference), :func:`batch_rows`
runs many cases together: the same per-tick loop (``paper1d._loop``) written on arrays over
the runs, in the same floating-point order, so each run equals its scalar run (tests hold
them to 1e-9 relative; they agree to the last bit in practice).

How the batch works: runs are grouped by control period and tick count (a group shares its
time axis). Everything that does not depend on the force (the surface ``x_e(t)``, the
stiffness ``k_e(t)`` and the TD-shaped setpoint) is computed once per distinct parameter set
for a block of ticks, then the closed loop (contact, AC/AAC, delay, servo lag) steps all runs
of the group together, a NumPy operation per line of the scalar loop. A run whose correction
runs away is found at the end of its block (the first tick with ``|e|`` beyond the limit, as
the scalar loop stops) and dropped from the group; its later ticks are never counted. The
metrics (:func:`~fr5_admittance.analysis.metrics.force_metrics`) are accumulated per block, so
no run's history is kept unless asked for.

The settings keys are taken from the paper schema (:func:`paper_keys`), not written here: a
renamed key (``sim.servo_tau`` -> ``servo.tau``) is found by its role.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import one_of
from ..analysis.metrics import RISE_HIGH, RISE_LOW, SETTLING_BAND, force_metrics
from ..config import Schema
from ..control import make_controller
from ..errors import ConfigError, InvalidParameter, UnstableSettings
from ..sim import paper1d
from ..sim.paper1d import CONTROLLERS, DIVERGENCE_DISTANCE, SETTING_KEYS, Servo, Stiffness, Surface

__all__ = [
    "PAPER_ROLES",
    "SCALAR_BELOW",
    "BatchResult",
    "PaperCase",
    "batch_rows",
    "batch_run",
    "loop_is_stable",
    "paper_case",
    "paper_keys",
    "scalar_row",
    "scalar_run",
]

#: What a 1-D run needs from the paper settings: role -> (stability name in
#: :data:`~fr5_admittance.sim.paper1d.SETTING_KEYS`, or None; the last parts of the key
#: names it may have). A role resolves to the stability name's key if the schema has it, else
#: to the one schema key whose last dotted part is one of the names.
PAPER_ROLES: dict[str, tuple[str | None, tuple[str, ...]]] = {
    "dt": ("dt", ()),
    "m": ("m", ()),
    "b": ("b", ()),
    "sigma": ("sigma", ()),
    "stiffness": ("k_e", ("stiffness",)),
    "k": (None, ("k",)),
    "duration": (None, ("duration",)),
    "steady_window": (None, ("steady_window",)),
    "initial_gap": (None, ("initial_gap",)),
    "servo_tau": (None, ("servo_tau", "tau")),
    "delay_ticks": (None, ("delay_ticks",)),
    "r0": (None, ("r0",)),
    "h0": (None, ("h0",)),
    "force": (None, ("force",)),
    "stiffness_amplitude": (None, ("stiffness_amplitude",)),
    "stiffness_period": (None, ("stiffness_period",)),
    "slope_rate": (None, ("slope_rate",)),
    "sine_amplitude": (None, ("sine_amplitude",)),
    "sine_period": (None, ("sine_period",)),
}

#: Stiffness samples of the stability check (as ``control.stability``).
_STIFFNESS_SAMPLES = 201
#: Ticks per block of the batch loop: the force-independent signals and the metrics are
#: computed a block at a time; a block holds about this many run-ticks.
_BLOCK_ELEMENTS = 1 << 18
#: Groups (one period and length) of fewer runs than this run on the scalar loop: a tick on
#: arrays costs ~30 us whatever their size, a scalar tick 1.5-3 us.
SCALAR_BELOW = 12
#: Distinct TD parameter sets stepped one by one in plain floats (the exact scalar TD);
#: beyond this many they are stepped on arrays.
_SCALAR_TDS = 16
_SURFACE_CODES = {"plane": 0, "slope": 1, "sine": 2}


def paper_keys(schema: Schema) -> dict[str, str]:
    """Return ``{role: settings key}`` for every role of :data:`PAPER_ROLES` in ``schema``.

    Raises:
        ConfigError: a role has no key, or more than one, in the schema.
    """
    keys: dict[str, str] = {}
    names = list(schema.settings)
    for role, (stability, parts) in PAPER_ROLES.items():
        if stability is not None and SETTING_KEYS.get(stability) in schema.settings:
            keys[role] = SETTING_KEYS[stability]
            continue
        found = [k for k in names if k.rsplit(".", 1)[-1] in parts]
        if len(found) != 1:
            looked = ", ".join(found) or "looked for *." + " or *.".join(parts)
            raise ConfigError(
                f"the paper settings have {len(found) or 'no'} key{'s' if found else ''} for "
                f"the 1-D run's {role!r} ({looked})"
            )
        keys[role] = found[0]
    return keys


def loop_is_stable(
    m: float, b: float, dt: float, sigma: float, k_e_min: float, k_e_max: float, k: float = 0.0
) -> bool:
    """Return True iff the sampled AAC loop (AC for ``sigma = 0``) is stable over the range.

    The loop of :func:`fr5_admittance.control.stability.discrete_loop_matrices` at
    :data:`~fr5_admittance.control.stability.DEFAULT_STIFFNESS_SAMPLES` stiffness values, as
    :func:`~fr5_admittance.control.check_stability` checks it, but judged by the
    Schur-Cohn test on each characteristic polynomial instead of its eigenvalues: the same
    answer (but for radii within rounding of 1) at a fraction of the cost.
    """
    k_e = np.linspace(k_e_min, k_e_max, _STIFFNESS_SAMPLES)
    n = k_e.size
    accel = np.empty((n, 4))
    accel[:, 0] = -(k_e + k)
    accel[:, 1:] = (-b, -b, -sigma)
    accel /= m
    rate = np.array([0.0, 1.0, 0.0, 0.0]) + dt * accel
    A = np.zeros((n, 4, 4))
    A[:, 0] = np.array([1.0, 0.0, 0.0, 0.0]) + dt * rate
    A[:, 1] = rate
    A[:, 2] = (0.0, 0.0, 1.0, sigma / b)
    A[:, 3, 0] = k_e
    if sigma == 0.0:
        A = A[:, :2, :2]
    size = A.shape[1]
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


@dataclass(frozen=True)
class PaperCase:
    """One checked 1-D run: everything :func:`paper1d.simulate` is given, as numbers.

    Attributes:
        kind: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``.
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        m, b, k, sigma: the controller (sigma 0 for AC) [kg, N s/m, N/m, -].
        dt: control period [s].
        r, h0: the TD's acceleration bound [N/s^2] and filter factor [s] (TD+AAC; else 0).
        f_d: desired force [N].
        ticks: ticks of the run.
        window: steady window [s].
        gap: initial tool-surface gap [m].
        tau, delay: servo lag [s] and transport delay [ticks].
        lag: the servo's per-tick factor ``1 - exp(-dt/tau)`` (1 for an ideal servo).
        k_mean, k_amp, k_period: stiffness ``k_mean + k_amp sin(2 pi t / k_period)``.
        slope_rate, sine_amplitude, sine_period: the surface's parameters.
        window_start: first tick of the steady window.
    """

    kind: str
    surface: str
    m: float
    b: float
    k: float
    sigma: float
    dt: float
    r: float
    h0: float
    f_d: float
    ticks: int
    window: float
    gap: float
    tau: float
    delay: int
    lag: float
    k_mean: float
    k_amp: float
    k_period: float
    slope_rate: float
    sine_amplitude: float
    sine_period: float
    window_start: int
    duration: float = 0.0
    settings: Mapping[str, Any] = field(repr=False, compare=False, default_factory=dict)
    sigma_setting: float = 0.0
    r0: float = 0.0
    h0_setting: float = 0.0

    def controller(self):
        """Return a fresh controller of this case (as :func:`paper1d.prepare` builds it)."""
        options: dict[str, Any] = {"k": self.k}
        if self.kind != "AC":
            options["sigma"] = self.sigma_setting
        if self.kind == "TD+AAC":
            options.update(r0=self.r0, h0=self.h0_setting or None)
        return make_controller(self.kind, m=self.m, b=self.b, dt=self.dt, **options)

    def objects(self) -> tuple[Surface, Stiffness, Servo]:
        """Return the surface, stiffness and servo of :mod:`paper1d` for this case."""
        return (
            Surface(self.surface, self.slope_rate, self.sine_amplitude, self.sine_period),
            Stiffness(self.k_mean, self.k_amp, self.k_period),
            Servo(self.tau, self.delay),
        )


def paper_case(
    settings: Mapping[str, Any],
    controller: str,
    surface: str,
    *,
    allow_unstable: bool = False,
    keys: Mapping[str, str] | None = None,
) -> PaperCase:
    """Return the checked case of one 1-D run, as ``fr5-admittance paper`` checks its runs.

    Args:
        settings: the run's ``paper`` settings (every key of the schema).
        controller: ``"AC"``, ``"AAC"`` or ``"TD+AAC"``.
        surface: ``"plane"``, ``"slope"`` or ``"sine"``.
        allow_unstable: skip the stability check.
        keys: :func:`paper_keys` of the schema (found from the shipped schema if None).

    Raises:
        InvalidParameter: a setting the loop refuses (named by its key).
        UnstableSettings: the sampled loop is unstable over the stiffness range.
    """
    if keys is None:
        from ..commands.paper import settings_schema

        keys = paper_keys(settings_schema())
    s = {role: settings[key] for role, key in keys.items()}
    kind = one_of("controller", controller, CONTROLLERS)
    dt, duration, window = s["dt"], s["duration"], s["steady_window"]
    if window > duration:
        raise InvalidParameter(
            keys["steady_window"], window, f"<= {keys['duration']} = {duration:g} [s]"
        )
    surf = Surface(surface, s["slope_rate"], s["sine_amplitude"], s["sine_period"])
    stiffness = Stiffness(s["stiffness"], s["stiffness_amplitude"], s["stiffness_period"])
    servo = Servo(s["servo_tau"], s["delay_ticks"])
    options: dict[str, Any] = {"k": s["k"]}
    if kind != "AC":
        options["sigma"] = s["sigma"]
    if kind == "TD+AAC":
        options.update(r0=s["r0"], h0=s["h0"] or None)
    built = make_controller(kind, m=s["m"], b=s["b"], dt=dt, **options)
    if s["force"] <= 0.0:
        raise InvalidParameter(keys["force"], s["force"], "> 0 [N]")
    if s["initial_gap"] < 0.0:
        raise InvalidParameter(keys["initial_gap"], s["initial_gap"], ">= 0 [m]")
    ticks = int(round(duration / dt))
    if ticks < 2:
        raise InvalidParameter(
            keys["duration"], duration, f">= 2 ticks of {keys['dt']} = {dt:g} [s]"
        )
    t_last = float(ticks - 1) * dt
    if window > t_last:
        raise InvalidParameter(
            keys["steady_window"],
            window,
            f"<= {t_last:g} [s], the time of the run's last tick ({ticks} ticks of {dt:g} s)",
        )
    threshold = t_last - window
    start = max(0, int(math.floor(threshold / dt)) - 2)
    while float(start) * dt < threshold:
        start += 1
    while start > 0 and float(start - 1) * dt >= threshold:
        start -= 1
    if ticks - start < 2:
        raise InvalidParameter(keys["steady_window"], window, "a window holding >= 2 ticks")
    sigma = 0.0 if kind == "AC" else built_sigma(built)
    if not allow_unstable:
        k_min, k_max = stiffness.bounds
        if not loop_is_stable(s["m"], s["b"], dt, sigma, k_min, k_max, s["k"]):
            what = "the admittance loop" if kind == "AC" else f"sigma = {sigma:g} with"
            raise UnstableSettings(
                f"{kind}: the sampled force loop is unstable for k_e in [{k_min:g}, {k_max:g}] "
                f"N/m ({what} {keys['m']} = {s['m']:g} kg, {keys['b']} = {s['b']:g} N s/m, "
                f"{keys['dt']} = {dt:g} s); allow_unstable = true runs it anyway"
            )
    td = getattr(built, "shaper", None)
    return PaperCase(
        kind=kind,
        surface=surface,
        m=float(s["m"]),
        b=float(s["b"]),
        k=float(s["k"]),
        sigma=sigma,
        dt=float(dt),
        r=0.0 if td is None else float(td.r),
        h0=0.0 if td is None else float(td.h0),
        f_d=float(s["force"]),
        ticks=ticks,
        window=float(window),
        gap=float(s["initial_gap"]),
        tau=float(servo.tau),
        delay=int(servo.delay_ticks),
        lag=1.0 - math.exp(-dt / servo.tau) if servo.tau > 0.0 else 1.0,
        k_mean=float(stiffness.mean),
        k_amp=float(stiffness.amplitude),
        k_period=float(stiffness.period),
        slope_rate=float(surf.slope_rate),
        sine_amplitude=float(surf.sine_amplitude),
        sine_period=float(surf.sine_period),
        window_start=start,
        duration=float(duration),
        settings=dict(settings),
        sigma_setting=float(s["sigma"]),
        r0=float(s["r0"]),
        h0_setting=float(s["h0"]),
    )


def built_sigma(controller: Any) -> float:
    """Return the per-tick adaptation rate of a built AAC / TD+AAC controller."""
    inner = getattr(controller, "controller", controller)
    return float(inner.sigma)


@dataclass
class BatchResult:
    """What one 1-D run gave, from either engine.

    Attributes:
        ticks: ticks run (fewer than planned if it diverged).
        diverged_at: time of the last tick of a diverged run [s], else None.
        e_limit: the correction beyond which the run counts as diverged [m].
        peak, overshoot, band, rms, settling, rise: the force metrics (None where
            :func:`force_metrics` has none, and all but the peak for a diverged run).
        force, setpoint, e, x: the histories, if they were recorded.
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
    force: np.ndarray | None = None
    setpoint: np.ndarray | None = None
    e: np.ndarray | None = None
    x: np.ndarray | None = None


def scalar_run(case: PaperCase, keep: bool = True) -> BatchResult:
    """Run one case with :func:`paper1d.simulate` and :func:`force_metrics` (the reference).

    ``keep`` keeps the histories in the result.
    """
    surface, stiffness, servo = case.objects()
    result = paper1d.simulate(
        case.controller(),
        f_desired=case.f_d,
        duration=case.duration,
        surface=surface,
        stiffness=stiffness,
        initial_gap=case.gap,
        servo=servo,
    )
    x_e = surface.position(np.arange(case.ticks) * case.dt)
    e_limit = DIVERGENCE_DISTANCE + case.gap + float(np.max(np.abs(x_e)))
    out = BatchResult(
        ticks=len(result.t),
        diverged_at=result.diverged_at,
        e_limit=e_limit,
        peak=float(np.max(result.force)),
    )
    if keep:
        out.force, out.setpoint, out.e, out.x = result.force, result.setpoint, result.e, result.x
    if result.diverged_at is None:
        m = force_metrics(result.t, result.force, case.f_d, case.window)
        out.overshoot, out.band, out.rms = m.overshoot, m.steady_state_band, m.rms
        out.settling, out.rise = m.settling_time, m.rise_time
    return out


# --- the batch engine -----------------------------------------------------------------------


def _unique(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(distinct rows, index of each row's distinct row)``."""
    distinct, inverse = np.unique(rows, axis=0, return_inverse=True)
    return distinct, inverse.reshape(-1)


def _max_abs_surface(kind: int, slope: float, amp: float, period: float, ticks: int, dt: float):
    """``max |x_e(t)|`` over the run's ticks, as :func:`paper1d.simulate` computes it."""
    if kind == 0:
        return 0.0
    if kind == 1:
        return abs(slope * (float(ticks - 1) * dt))
    best = 0.0
    step = 1 << 16
    for i0 in range(0, ticks, step):
        t = np.arange(i0, min(ticks, i0 + step)) * dt
        best = max(best, float(np.max(np.abs(amp * np.sin(2.0 * math.pi * t / period)))))
    return best


class _Signals:
    """The force-independent signals of a group, a block of ticks at a time.

    Each comes as a 2-D array: ``(B, 1)`` when every run shares it, ``(1, N)`` when it is
    constant in time, ``(B, N)`` otherwise; the stiffness also as ``mean + amp * s(t)`` with
    one shared ``s(t)`` (:class:`_Scaled`), the common case of a swept mean stiffness.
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
        self.surf = surf
        self.n_surfaces = len(_unique(surf)[0])
        stiff = np.array([(c.k_mean, c.k_amp, c.k_period) for c in cases])
        self.stiff = stiff
        self.n_stiffness = len(_unique(stiff)[0])
        self.f_d = np.array([c.f_d for c in cases])
        self.has_td = np.array([c.kind == "TD+AAC" for c in cases])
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
            from ..control import TrackingDifferentiator

            self._td_objects = [TrackingDifferentiator(r, dt, h0=h) for _, r, h in self.tds]

    def keep(self, alive: np.ndarray) -> None:
        """Drop the runs not in ``alive`` (a boolean mask over the present runs)."""
        self.surf = self.surf[alive]
        self.n_surfaces = len(_unique(self.surf)[0]) if self.surf.size else 0
        self.stiff = self.stiff[alive]
        self.n_stiffness = len(_unique(self.stiff)[0]) if self.stiff.size else 0
        self.f_d = self.f_d[alive]
        self.has_td = self.has_td[alive]
        self.td_of = self.td_of[alive]

    def block(self, i0: int, i1: int):
        """Return ``(x_e, k_e, setpoint)`` for ticks ``i0 .. i1 - 1`` (see the class doc)."""
        t = np.arange(i0, i1) * self.dt  # as simulate's np.arange(ticks) * dt
        return self._surface(t), self._stiffness(t), self._setpoint(t.size)

    def _surface(self, t: np.ndarray) -> np.ndarray:
        """``x_e(t)`` as :meth:`Surface.position` computes it."""
        rows = self.surf[:1] if self.n_surfaces == 1 else self.surf
        kind, slope, amp, period = rows.T
        out = np.zeros((t.size, len(rows)))
        ramp, wave = kind == 1, kind == 2
        if ramp.any():
            out[:, ramp] = slope[ramp][None, :] * t[:, None]
        if wave.any():
            periods, period_of = np.unique(period[wave], return_inverse=True)
            basis = np.sin(2.0 * math.pi * t[:, None] / periods[None, :])
            out[:, wave] = amp[wave][None, :] * basis[:, period_of.reshape(-1)]
        return out

    def _stiffness(self, t: np.ndarray):
        """``k_e(t)`` as :meth:`Stiffness.__call__` computes it."""
        mean, amp, period = self.stiff.T
        if not np.any(amp != 0.0):
            return (mean + 0.0 * amp)[None, :]  # k_e = mean + 0 * sin(...) = mean
        if self.n_stiffness == 1:
            return mean[0] + amp[0] * np.sin(2.0 * math.pi * t[:, None] / period[0])
        periods, period_of = np.unique(period, return_inverse=True)
        basis = np.sin(2.0 * math.pi * t[:, None] / periods[None, :])
        if len(periods) == 1:
            return _Scaled(mean, amp, basis[:, 0])
        return mean[None, :] + amp[None, :] * basis[:, period_of.reshape(-1)]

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
    """Run every case on arrays; return one :class:`BatchResult` per case, in order.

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
        groups.setdefault((case.dt, case.ticks), []).append(i)
    with np.errstate(all="ignore"):  # runs that diverge overflow before they are dropped
        for (dt, ticks), members in groups.items():
            if len(members) < scalar_below and not record:
                for i in members:  # a few runs: the scalar loop is faster than the arrays
                    results[i] = scalar_run(cases[i], keep=False)
                continue
            chunk = [cases[i] for i in members]
            # AC is AAC with sigma = 0 to the last bit (phi stays 0): one group for both
            adaptive = any(case.kind != "AC" for case in chunk)
            for i, result in zip(
                members, _run_group(chunk, dt, ticks, adaptive, record, block_ticks), strict=True
            ):
                results[i] = result
    return results  # type: ignore[return-value]


def _run_group(
    cases: Sequence[PaperCase],
    dt: float,
    ticks: int,
    adaptive: bool,
    record: bool,
    block_ticks: int | None,
) -> list[BatchResult]:
    n = len(cases)
    signals = _Signals(cases, dt)
    col = lambda name: np.array([getattr(c, name) for c in cases], dtype=float)  # noqa: E731
    m, b, k, sigma, f_d = col("m"), col("b"), col("k"), col("sigma"), col("f_d")
    gap, lag = col("gap"), col("lag")
    delay = np.array([c.delay for c in cases], dtype=int)
    window_start = np.array([c.window_start for c in cases], dtype=int)
    max_abs = {}
    limits = np.empty(n)
    for i, c in enumerate(cases):
        key = (c.surface, c.slope_rate, c.sine_amplitude, c.sine_period)
        if key not in max_abs:
            max_abs[key] = _max_abs_surface(
                _SURFACE_CODES[c.surface], c.slope_rate, c.sine_amplitude, c.sine_period, ticks, dt
            )
        limits[i] = DIVERGENCE_DISTANCE + c.gap + max_abs[key]
    case_limits = limits.copy()
    any_k = bool(np.any(k != 0.0))
    unit_m = bool(np.all(m == 1.0))
    any_gap = bool(np.any(gap != 0.0))
    ideal = bool(np.all(lag == 1.0))
    step = np.float64(dt)  # a NumPy scalar is a faster ufunc operand than a float here
    ring_size = int(delay.max()) + 1
    delayed = ring_size > 1

    # the loop's state, one entry per present run
    ids = np.arange(n)  # case index of each present run
    x = gap.copy()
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
        x_e, k_e, setpoint = signals.block(i0, i1)
        scaled = isinstance(k_e, _Scaled)
        if scaled:
            ke = np.empty(present)
            k_mean, k_amp, k_s = k_e.mean, k_e.amp, k_e.s  # NumPy scalars: faster operands
        # a signal shared by every run is taken as a scalar, one per tick
        x_rows, x_each = _per_tick(x_e)
        s_rows, s_each = _per_tick(setpoint)
        if not scaled:
            k_rows, k_each = _per_tick(k_e)
        zeros = np.zeros(present)
        cols = np.arange(present)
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
            # servo: x_cmd = x_d + e, through the delay, then the lag
            if any_gap:
                add(gap, e, cmd)
                command = cmd
            else:
                command = e
            if delayed:
                ring[i % ring_size] = command
                command = ring[(i - delay) % ring_size, cols]
            subtract(command, x, tmp)
            if not ideal:
                multiply(lag, tmp, tmp)
            add(x, tmp, x)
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
        if dying.any():
            ids = ids_alive
            x, e, e_dot, phi, err = (
                x[survivors],
                e[survivors],
                e_dot[survivors],
                phi[survivors],
                err[survivors],
            )
            m, b, k, sigma, gap, lag = (
                m[survivors],
                b[survivors],
                k[survivors],
                sigma[survivors],
                gap[survivors],
                lag[survivors],
            )
            delay, limits = delay[survivors], limits[survivors]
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
        if record:
            parts = histories[c]
            result.force, result.setpoint, result.e, result.x = (
                np.concatenate([p[q] for p in parts]) for q in range(4)
            )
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
        plant="1-D",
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
    result = scalar_run(case)
    return _row(case, result, name, time.perf_counter() - start)


def batch_rows(cases: Sequence[PaperCase], name: str = "paper") -> list[dict[str, Any]]:
    """Run the cases with the batch engine; return one row each (wall time shared evenly)."""
    start = time.perf_counter()
    results = batch_run(cases)
    share = (time.perf_counter() - start) / max(1, len(cases))
    return [_row(c, r, name, share) for c, r in zip(cases, results, strict=True)]
