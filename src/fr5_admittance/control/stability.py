"""Stability of the sampled AAC loop against a spring environment (paper section IV.B).

Three answers, from rough to exact:

- :func:`paper_sigma_bound`: eq. 22, ``sigma < dt*b/(m + dt*b)``, from a first-order Taylor
  expansion of the delay; slightly conservative.
- :func:`routh_ki_bound`: the continuous loop ``m s^3 + b s^2 + k_e s + k_e K_I`` is stable iff
  ``K_I < b/m``, for every stiffness.
- :func:`discrete_spectral_radius` / :func:`max_stable_sigma`: the exact answer for the
  controller as implemented (semi-implicit Euler, integral fed by the previous tick's error),
  closed by contact ``F = k_e*(x_e - e)`` with the tool in contact and ``x_e`` constant.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .._checks import non_negative, positive
from ..errors import InvalidParameter, UnstableSettings

__all__ = [
    "DEFAULT_STIFFNESS_SAMPLES",
    "SETTING_PARAMETERS",
    "admittance_stability",
    "StabilityReport",
    "check_stability",
    "discrete_loop_matrices",
    "discrete_spectral_radius",
    "explain_instability",
    "max_stable_sigma",
    "paper_sigma_bound",
    "routh_ki_bound",
    "stable_bound",
]

#: Stiffness values sampled (ends included) when scanning a range [k_e_min, k_e_max].
DEFAULT_STIFFNESS_SAMPLES = 201
#: Relative width of the sigma interval at which the bisection stops.
_BISECTION_RTOL = 1e-9


def paper_sigma_bound(m: float, b: float, dt: float) -> float:
    """Return eq. 22's bound ``dt*b/(m + dt*b)`` on sigma [-].

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
    """
    m, b, dt = positive("m", m, "kg"), positive("b", b, "N s/m"), positive("dt", dt, "s")
    return dt * b / (m + dt * b)


def routh_ki_bound(m: float, b: float) -> float:
    """Return the continuous-time bound ``b/m`` on K_I [1/s] (Routh, any stiffness).

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
    """
    return positive("b", b, "N s/m") / positive("m", m, "kg")


def discrete_loop_matrices(
    m: float, b: float, dt: float, sigma: float, k_e: float, k: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(A, B)`` of the sampled AAC loop closed by the spring ``F = k_e*(x_e - e)``.

    The state at the start of a tick is ``s = [e, e_dot, phi, err_prev]`` (``err_prev`` is the
    previous tick's ``F_d - F`` [N]) and the input is ``u = [F_d, x_e]``; one tick of
    :class:`~.adaptive.AdaptiveAdmittanceController` is exactly ``s' = A s + B u``.
    With ``sigma = 0`` this is the AC loop (``phi`` then stays constant).

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: adaptation rate per tick [-], >= 0.
        k_e: environment stiffness [N/m], >= 0.
        k: virtual stiffness [N/m], >= 0.
    """
    m, b, dt = positive("m", m, "kg"), positive("b", b, "N s/m"), positive("dt", dt, "s")
    sigma = non_negative("sigma", sigma)
    k_e, k = non_negative("k_e", k_e, "N/m"), non_negative("k", k, "N/m")
    # phi' = phi + sigma/b*err_prev, then m*e_dd = k_e*(x_e - e) - F_d - b*(e_dot + phi') - k*e.
    accel_state = np.array([-(k_e + k), -b, -b, -sigma]) / m
    accel_input = np.array([-1.0, k_e]) / m
    rate_state = np.array([0.0, 1.0, 0.0, 0.0]) + dt * accel_state
    rate_input = dt * accel_input
    A = np.array(
        [
            np.array([1.0, 0.0, 0.0, 0.0]) + dt * rate_state,
            rate_state,
            [0.0, 0.0, 1.0, sigma / b],
            [k_e, 0.0, 0.0, 0.0],  # err = F_d - k_e*(x_e - e)
        ]
    )
    B = np.array([dt * rate_input, rate_input, [0.0, 0.0], [1.0, -k_e]])
    return A, B


def discrete_spectral_radius(
    m: float, b: float, dt: float, sigma: float, k_e: float, k: float = 0.0
) -> float:
    """Return the spectral radius of the sampled AAC loop with stiffness ``k_e`` [-].

    The loop is asymptotically stable iff the result is < 1. For ``sigma = 0`` (pure AC) the
    constant ``phi`` and ``err_prev`` states are left out, since they do not feed back.

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: adaptation rate per tick [-], >= 0.
        k_e: environment stiffness [N/m], >= 0.
        k: virtual stiffness [N/m], >= 0.
    """
    A, _ = discrete_loop_matrices(m, b, dt, sigma, k_e, k)
    if sigma == 0.0:
        A = A[:2, :2]
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def batched_loop_matrices(
    m: float, b: float, dt: float, sigma: float, stiffnesses: np.ndarray, k: float
) -> np.ndarray:
    """The loop matrices of :func:`discrete_loop_matrices` for every stiffness at once.

    Shape ``(n, 4, 4)``, or ``(n, 2, 2)`` for ``sigma = 0`` (AC: no adaptation state).
    """
    k_e = np.asarray(stiffnesses, dtype=float)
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
    return A[:, :2, :2] if sigma == 0.0 else A


def _radii(
    m: float, b: float, dt: float, sigma: float, stiffnesses: np.ndarray, k: float
) -> np.ndarray:
    """Spectral radii of the loops of :func:`discrete_loop_matrices`, one per stiffness.

    The same matrices, built for every stiffness at once (one batched eigenvalue call
    instead of one call per stiffness).
    """
    A = batched_loop_matrices(m, b, dt, sigma, stiffnesses, k)
    return np.max(np.abs(np.linalg.eigvals(A)), axis=1)


def _worst_radius(
    m: float, b: float, dt: float, sigma: float, stiffnesses: np.ndarray, k: float
) -> tuple[float, float]:
    """Return (largest spectral radius, stiffness where it occurs) over ``stiffnesses``."""
    radii = _radii(m, b, dt, sigma, stiffnesses, k)
    worst = int(np.argmax(radii))
    return float(radii[worst]), float(stiffnesses[worst])


def _stiffness_grid(k_e_min: float, k_e_max: float, samples: int) -> np.ndarray:
    k_e_min = non_negative("k_e_min", k_e_min, "N/m")
    k_e_max = non_negative("k_e_max", k_e_max, "N/m")
    if k_e_max < k_e_min:
        raise InvalidParameter("k_e_max", k_e_max, f">= k_e_min = {k_e_min:g} [N/m]")
    if not isinstance(samples, int) or samples < 2:
        raise InvalidParameter("samples", samples, "an integer >= 2")
    return np.linspace(k_e_min, k_e_max, samples)


def max_stable_sigma(
    m: float,
    b: float,
    dt: float,
    k_e_min: float,
    k_e_max: float,
    k: float = 0.0,
    samples: int = DEFAULT_STIFFNESS_SAMPLES,
) -> float:
    """Return the largest sigma [-] keeping the sampled loop stable over a stiffness range.

    Bisection on the worst spectral radius over ``samples`` stiffness values spread evenly over
    ``[k_e_min, k_e_max]`` (ends included). The search starts from the bracket
    ``(0, dt*b/m)``, since sigma beyond the Routh bound is rejected anyway. (For the
    controller as implemented the sampled bound has come out equal to ``dt*b/m`` whenever the
    admittance loop itself is stable.)

    Raises:
        UnstableSettings: the loop is unstable even without adaptation (pure AC).
    """
    stiffnesses = _stiffness_grid(k_e_min, k_e_max, samples)
    ac_radius, ac_k_e = _worst_radius(m, b, dt, 0.0, stiffnesses, k)
    if ac_radius >= 1.0:
        raise UnstableSettings(
            f"the admittance loop m = {m:g} kg, b = {b:g} N s/m, dt = {dt:g} s is unstable "
            f"without adaptation at k_e = {ac_k_e:g} N/m (spectral radius {ac_radius:.6f})"
        )
    low, high = 0.0, routh_ki_bound(m, b) * dt
    if _worst_radius(m, b, dt, high, stiffnesses, k)[0] < 1.0:
        return high
    while high - low > _BISECTION_RTOL * high:
        mid = 0.5 * (low + high)
        if _worst_radius(m, b, dt, mid, stiffnesses, k)[0] < 1.0:
            low = mid
        else:
            high = mid
    return low


@dataclass(frozen=True)
class StabilityReport:
    """Result of :func:`check_stability`.

    Attributes:
        stable: True iff the worst spectral radius is < 1.
        spectral_radius: worst spectral radius over the stiffness range [-].
        worst_k_e: stiffness at which it occurs [N/m].
        sigma: adaptation rate checked [-].
        ki: the same as an integral gain ``sigma/dt`` [1/s].
        paper_bound: eq. 22's bound on sigma [-].
        routh_sigma_bound: continuous Routh bound ``dt*b/m`` on sigma [-].
        exact_sigma_bound: largest stable sigma of the sampled loop over the range [-]; 0 when
            even the pure admittance loop is unstable there.
        message: one line naming the values.
    """

    stable: bool
    spectral_radius: float
    worst_k_e: float
    sigma: float
    ki: float
    paper_bound: float
    routh_sigma_bound: float
    exact_sigma_bound: float
    message: str

    def raise_if_unstable(self) -> None:
        """Raise :class:`UnstableSettings` with :attr:`message` unless the loop is stable."""
        if not self.stable:
            raise UnstableSettings(self.message)


def check_stability(
    m: float,
    b: float,
    dt: float,
    sigma: float,
    k_e_min: float,
    k_e_max: float,
    k: float = 0.0,
    samples: int = DEFAULT_STIFFNESS_SAMPLES,
) -> StabilityReport:
    """Check the sampled AAC loop for every stiffness in ``[k_e_min, k_e_max]`` [N/m].

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: adaptation rate per tick [-], >= 0.
        k_e_min: smallest environment stiffness [N/m].
        k_e_max: largest environment stiffness [N/m].
        k: virtual stiffness [N/m].
        samples: stiffness values checked, ends included.
    """
    sigma = non_negative("sigma", sigma)
    stiffnesses = _stiffness_grid(k_e_min, k_e_max, samples)
    radius, worst_k_e = _worst_radius(m, b, dt, sigma, stiffnesses, k)
    try:
        exact = max_stable_sigma(m, b, dt, k_e_min, k_e_max, k, samples)
    except UnstableSettings:
        exact = 0.0
    stable = radius < 1.0
    paper = paper_sigma_bound(m, b, dt)
    routh = routh_ki_bound(m, b) * dt
    message = (
        f"sigma = {sigma:g} (K_I = {sigma / dt:g} 1/s) is {'stable' if stable else 'UNSTABLE'}"
        f" for k_e in [{k_e_min:g}, {k_e_max:g}] N/m: worst spectral radius {radius:.6f} at"
        f" k_e = {worst_k_e:g} N/m; sigma bounds: exact {exact:.6g}, Routh {routh:.6g},"
        f" paper eq. 22 {paper:.6g} (m = {m:g} kg, b = {b:g} N s/m, dt = {dt:g} s)"
    )
    return StabilityReport(
        stable=stable,
        spectral_radius=radius,
        worst_k_e=worst_k_e,
        sigma=sigma,
        ki=sigma / dt,
        paper_bound=paper,
        routh_sigma_bound=routh,
        exact_sigma_bound=exact,
        message=message,
    )


#: Factors of a setting's value scanned for the nearest stable one (10^-12 .. 10^12, four
#: a decade), on this many stiffness samples; the bound found is then refined by bisection
#: on the full :data:`DEFAULT_STIFFNESS_SAMPLES`.
_SCAN_FACTORS = np.logspace(-12.0, 12.0, 97)
_SCAN_SAMPLES = 21
_REFINE_STEPS = 30


def _stable(
    m: float,
    b: float,
    dt: float,
    sigma: float,
    k_lo: float,
    k_hi: float,
    k: float,
    samples: int = DEFAULT_STIFFNESS_SAMPLES,
) -> bool:
    grid = np.linspace(k_lo, k_hi, samples)
    return bool(np.max(_radii(m, b, dt, sigma, grid, k)) < 1.0)


def stable_bound(
    name: str,
    m: float,
    b: float,
    dt: float,
    sigma: float,
    k_e_min: float,
    k_e_max: float,
    k: float = 0.0,
    ki: float | None = None,
) -> tuple[str, float] | None:
    """Return the nearest value of one setting that makes the loop stable, the others kept.

    Args:
        name: the setting varied: ``"m"``, ``"b"``, ``"dt"``, ``"k_e"`` (the stiffness range,
            scaled as a whole) or ``"sigma"``.
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: adaptation rate per tick [-].
        k_e_min: smallest environment stiffness [N/m].
        k_e_max: largest environment stiffness [N/m].
        k: virtual stiffness [N/m].
        ki: the integral gain [1/s] when it, not sigma, is the setting given: varying ``dt``
            then keeps K_I (``sigma = ki * dt``).

    Returns:
        ``(">=" or "<=", bound)``: stable for the setting at or beyond the bound (its value
        scanned from 1e-12 to 1e12 times the present one, then refined), or ``None`` if no
        value in that range is stable.
    """
    base = {"m": m, "b": b, "dt": dt, "k_e": 1.0, "sigma": sigma}[name]

    def stable_at(value: float, samples: int = DEFAULT_STIFFNESS_SAMPLES) -> bool:
        args = {"m": m, "b": b, "dt": dt, "sigma": sigma}
        scale = 1.0
        if name == "k_e":
            scale = value
        else:
            args[name] = value
        if name == "dt" and ki is not None:
            args["sigma"] = ki * value
        lo, hi = k_e_min * scale, k_e_max * scale
        return _stable(args["m"], args["b"], args["dt"], args["sigma"], lo, hi, k, samples)

    if base == 0.0:
        return None
    flags = [stable_at(base * f, _SCAN_SAMPLES) for f in _SCAN_FACTORS]
    stable_idx = [i for i, ok in enumerate(flags) if ok]
    if not stable_idx:
        return None
    here = int(np.argmin(np.abs(_SCAN_FACTORS - 1.0)))
    nearest = min(stable_idx, key=lambda i: abs(i - here))
    step = -1 if nearest > here else 1  # walk back towards the present value
    inside, outside = base * _SCAN_FACTORS[nearest], base * _SCAN_FACTORS[nearest + step]
    if not 0 <= nearest + step < len(flags) or flags[nearest + step]:
        outside = base  # the scan's neighbour is stable too: refine against the present value
    for _ in range(_REFINE_STEPS):
        middle = math.sqrt(inside * outside)
        if stable_at(middle):
            inside = middle
        else:
            outside = middle
    return (">=" if nearest > here else "<="), inside


def explain_instability(
    m: float,
    b: float,
    dt: float,
    sigma: float,
    k_e_min: float,
    k_e_max: float,
    k: float = 0.0,
    *,
    keys: dict[str, str],
    units: dict[str, str] | None = None,
    suspects: tuple[str, ...] = (),
    ki: float | None = None,
) -> str:
    """Return one line saying which setting makes the sampled loop unstable, and its bound.

    If the loop is stable without adaptation (sigma = 0), the adaptation rate is at fault;
    otherwise the admittance loop itself is, and each of mass, damping, period and stiffness
    is given the nearest stable value with the others kept (the settings in ``suspects``,
    those the user changed, first; the others only if none of those has a bound).

    Args:
        m: virtual mass [kg].
        b: virtual damping [N s/m].
        dt: control period [s].
        sigma: adaptation rate per tick [-].
        k_e_min: smallest environment stiffness [N/m].
        k_e_max: largest environment stiffness [N/m].
        k: virtual stiffness [N/m].
        keys: setting names for ``"m"``, ``"b"``, ``"dt"``, ``"k_e"``, ``"sigma"``.
        units: their units (defaults: kg, N s/m, s, N/m, none).
        suspects: names (as in ``keys``' keys) of the settings changed from the defaults.
        ki: the integral gain [1/s] if it, not sigma, was given (see :func:`stable_bound`).
    """
    units = {"m": "kg", "b": "N s/m", "dt": "s", "k_e": "N/m", "sigma": "", **(units or {})}
    values = {"m": m, "b": b, "dt": dt, "k_e": k_e_max, "sigma": sigma}
    grid = np.linspace(k_e_min, k_e_max, DEFAULT_STIFFNESS_SAMPLES)
    radii = _radii(m, b, dt, sigma, grid, k)
    worst = int(np.argmax(radii))
    head = (
        f"the force loop is unstable (spectral radius {radii[worst]:.4g} >= 1 at "
        f"k_e = {grid[worst]:g} N/m, with {keys['m']} = {m:g} kg, {keys['b']} = {b:g} N s/m, "
        f"{keys['dt']} = {dt:g} s"
    )
    head += f", {keys['sigma']} = {ki:g} 1/s)" if ki is not None else f", sigma = {sigma:g})"

    def unit(name: str) -> str:
        return f" {units[name]}" if units[name] else ""

    if sigma > 0.0 and _stable(m, b, dt, 0.0, k_e_min, k_e_max, k):
        exact = max_stable_sigma(m, b, dt, k_e_min, k_e_max, k)
        if ki is not None:
            return (
                f"{head}: {keys['sigma']} = {ki:g} 1/s is above the largest stable integral "
                f"gain {exact / dt:.4g} 1/s (sigma {exact:.4g} per tick; paper eq. 22: "
                f"{paper_sigma_bound(m, b, dt):.4g})"
            )
        return (
            f"{head}: {keys['sigma']} = {sigma:g} is above the largest stable value "
            f"{exact:.4g} (paper eq. 22: {paper_sigma_bound(m, b, dt):.4g}; Routh "
            f"{routh_ki_bound(m, b) * dt:.4g})"
        )
    names = ("m", "b", "dt", "k_e")
    ordered = [n for n in suspects if n in names] or list(names)
    found = []
    for name in ordered:
        bound = stable_bound(name, m, b, dt, sigma, k_e_min, k_e_max, k, ki)
        if bound is None:
            continue
        side, value = bound
        what = "too small" if side == ">=" else "too large"
        if name == "k_e":
            found.append(
                f"the contact stiffness up to {k_e_max:g} N/m ({keys['k_e']}) is {what}: "
                f"stable up to {value * k_e_max:.4g} N/m"
                if side == "<="
                else f"the contact stiffness from {k_e_min:g} N/m ({keys['k_e']}) is {what}: "
                f"stable from {value * k_e_min:.4g} N/m"
            )
            continue
        found.append(
            f"{keys[name]} = {values[name]:g}{unit(name)} is {what}: stable from "
            f"{keys[name]} {side} {value:.4g}{unit(name)}"
        )
    if not found:
        return f"{head}: no single setting of {', '.join(keys[n] for n in names)} makes it stable"
    return f"{head}: " + "; or ".join(found) + " (the other settings as they are)"


#: Which stability parameter a setting feeds (to name first the ones a user changed).
SETTING_PARAMETERS = {
    "controller.m": "m",
    "controller.b": "b",
    "env.stiffness": "k_e",
    "env.stiffness_amplitude": "k_e",
    "env.hard_spot_factor": "k_e",
    "controller.sigma": "sigma",
    "controller.ki": "sigma",
}


@functools.lru_cache(maxsize=256)
def _cached_check(
    m: float, b: float, dt: float, sigma: float, k_e_min: float, k_e_max: float, k: float
) -> StabilityReport:
    """:func:`check_stability`, memoised: AAC and TD+AAC share a loop, a check takes ~0.1 s."""
    return check_stability(m, b, dt, sigma, k_e_min, k_e_max, k)


def admittance_stability(adaptive: bool):
    """Return the stability check of the admittance loop, with adaptation if ``adaptive``.

    The check (see :data:`~fr5_admittance.control.registry.StabilityCheck`) takes the
    settings ``controller.m``, ``controller.b``, ``controller.k`` and, when adaptive,
    ``controller.ki`` (if > 0) or ``controller.sigma``; it raises :class:`UnstableSettings`
    with :func:`explain_instability`'s message.
    """

    def check(settings, dt, stiffness, changed=(), dt_key="sim.dt") -> None:
        ki = settings["controller.ki"] if adaptive and settings["controller.ki"] else None
        sigma = (ki * dt if ki else settings["controller.sigma"]) if adaptive else 0.0
        m, b, k = settings["controller.m"], settings["controller.b"], settings["controller.k"]
        k_e_min, k_e_max = stiffness
        if _cached_check(m, b, dt, sigma, k_e_min, k_e_max, k).stable:
            return
        names = {**SETTING_PARAMETERS, dt_key: "dt"}
        suspects = tuple(dict.fromkeys(names[key] for key in changed if key in names))
        keys = {
            "m": "controller.m",
            "b": "controller.b",
            "dt": dt_key,
            "k_e": "env.stiffness",
            "sigma": "controller.ki" if ki else "controller.sigma",
        }
        raise UnstableSettings(
            explain_instability(
                m, b, dt, sigma, k_e_min, k_e_max, k, keys=keys, suspects=suspects, ki=ki
            )
        )

    return check
