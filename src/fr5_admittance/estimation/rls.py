"""Contact stiffness and surface position along the tool axis, by recursive least squares.

Model, along the planned surface's outward normal (``x`` the tool tip's position there, ``x_e``
the real surface's): while in contact the pressing force is ``F = c * k * (x_e - x)``, with
``k`` the contact stiffness along the surface normal and ``c`` a known geometric factor (the
cosines between the planned normal, the real normal and the tool axis, from the normal
estimate; 1 on a surface met square). The surface may move: at a known rate (given each tick:
the real surface's slope under the sliding tool, from the normal estimate) plus a rate of its
own, taken as constant within the estimator's memory. The known rate matters: the force alone
cannot tell a stiffer spring from a surface that accelerates with the tool (both explain the
same force), while a surface's slope under the tool is seen directly by the F/T reading.

Parameters ``theta = [k, g, q]`` with ``g = k (x_e - x_ref)`` (the force the spring would press
with at a reference position, kept at the latest measured ``x``: the parameters stay of the
order of the force and are well conditioned whatever the tool's travel) and ``q = k v_e``.
Each tick, in order:

1. time update: the surface moves, ``g += q dt``; the reference moves to the new position
   ``x``, ``g -= k (x - x_ref)``; the covariance follows the same linear map;
2. forgetting, ``P /= lambda`` with ``lambda = exp(-dt / memory)`` (a memory in seconds, so
   the estimator behaves alike at 0.1 ms and at 8 ms): in full while the force is moving
   (it stands at least the excitation force off its mean over the memory: a touch-down, a
   hard spot), which tells the stiffness from the surface's position (the excitation
   guard), otherwise only in the surface's part (``g``, ``q``), so a steady contact does not
   wind the stiffness's covariance up and a noisy reading cannot pull the stiffness anywhere.
   The guard looks at the force now, not at its spread over the memory: a spread still holds
   a transient several memories after it ended, and a stiffness forgotten in full all that
   while drifts with whatever the model gets wrong of a force held steady (a drifting
   stiffness, the small errors of the surface's modelled motion);
3. the measurement ``F = c g`` (a Kalman / RLS update with the force noise variance);
4. guards: the stiffness is clamped to a physical range; its covariance is bounded by a
   fraction of its value (so one noisy tick cannot move it by more than about that; a larger
   one until the first contact has taught it, the first guess being only a rating), the
   surface's own rate's by its touch-down uncertainty.

Updates happen only in contact (the force above a threshold); out of contact the estimate
holds, and the next contact starts the surface afresh at the tool (keeping the stiffness).
The per-tick path is plain float arithmetic (a 3x3 covariance as six numbers).
"""

from __future__ import annotations

import math

from .._checks import in_range, non_negative, positive
from ..errors import InvalidParameter

__all__ = [
    "DEFAULT_EXCITATION_FORCE",
    "DEFAULT_MEMORY",
    "DEFAULT_STIFFNESS_INITIAL",
    "DEFAULT_STIFFNESS_MAX",
    "DEFAULT_STIFFNESS_MIN",
    "FIRST_GUESS_UNCERTAINTY",
    "ContactRLS",
]

#: Memory of the forgetting [s]: ``lambda = exp(-dt / memory)``, 0.96 a sample at the FR5's
#: 8 ms, 0.995 at 1 ms (the usual 0.95-0.995).
DEFAULT_MEMORY = 0.2
#: First guess of the contact stiffness [N/m]: stiff (steel-backed pad) on purpose, so that a
#: controller that trusts the estimate presses too little, not too much, before it converges.
DEFAULT_STIFFNESS_INITIAL = 1e5
#: Physical range of the contact stiffness [N/m]: a soft foam pad to a hard pad on steel.
DEFAULT_STIFFNESS_MIN = 1e2
DEFAULT_STIFFNESS_MAX = 1e7
#: How far the force must stand off its mean over the memory [N] for the stiffness to be
#: updated: ten times a 6-axis sensor's noise, so only a real transient (a touch-down, a hard
#: spot) teaches the stiffness, not the noise nor the small errors of the surface's modelled
#: motion.
DEFAULT_EXCITATION_FORCE = 1.0
#: Force noise standard deviation assumed by the update [N] (a 6-axis sensor's ~0.1 N).
DEFAULT_FORCE_NOISE = 0.1
#: Largest standard deviation of the stiffness the covariance may hold, relative to it [-].
STIFFNESS_UNCERTAINTY = 0.5
#: ... and until a contact has taught it (the first touch-down's transient is over): the
#: first guess is a rating (a pad's data sheet, a part never touched), which may be off by
#: several times (wear, backing, temperature; the robustness map's parts are 1/6 to 17 times
#: their rating). Held at the learnt bound, a first contact on a part much stiffer than its
#: rating takes tens of ticks to learn it, while a controller scheduled on it presses as if
#: the part were soft.
FIRST_GUESS_UNCERTAINTY = 3.0
#: Initial standard deviation of the surface position [m] and of its own rate [m/s] (beyond
#: the known one) at a touch-down.
SURFACE_UNCERTAINTY = 0.01
RATE_UNCERTAINTY = 0.001
#: ... and its rate's, when nothing is known of it (a surface whose slope is not seen yet).
UNKNOWN_RATE_UNCERTAINTY = 0.02


class ContactRLS:
    """Recursive least squares on ``F = c k (x_e(t) - x)`` (see the module doc).

    Args:
        dt: sampling period [s].
        memory: the forgetting's memory [s], > 0 (``lambda = exp(-dt / memory)``).
        stiffness_initial: first guess of ``k`` [N/m].
        stiffness_min: smallest ``k`` [N/m] the estimate may take.
        stiffness_max: largest ``k`` [N/m] the estimate may take.
        contact_force: force [N] at and above which the tool is in contact.
        excitation_force: how far the force must stand off its mean over the memory [N] for
            ``k`` to be updated.
        force_noise: force noise standard deviation assumed [N], > 0.

    Attributes:
        stiffness: ``k`` [N/m].
        surface: ``x_e`` [m] along the outward normal, at the last update.
        surface_rate: ``v_e`` [m/s].
        in_contact: whether the last force was a contact.
        excited: whether the last update changed the stiffness.
        learnt: whether a contact's transient has taught the stiffness (until then its
            uncertainty is that of a first guess, :data:`FIRST_GUESS_UNCERTAINTY`).
    """

    def __init__(
        self,
        dt: float,
        memory: float = DEFAULT_MEMORY,
        stiffness_initial: float = DEFAULT_STIFFNESS_INITIAL,
        stiffness_min: float = DEFAULT_STIFFNESS_MIN,
        stiffness_max: float = DEFAULT_STIFFNESS_MAX,
        contact_force: float = 0.5,
        excitation_force: float = DEFAULT_EXCITATION_FORCE,
        force_noise: float = DEFAULT_FORCE_NOISE,
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.memory = positive("memory", memory, "s")
        #: the forgetting factor per sample [-]
        self.forgetting = math.exp(-self.dt / self.memory)
        self.stiffness_min = positive("stiffness_min", stiffness_min, "N/m")
        self.stiffness_max = positive("stiffness_max", stiffness_max, "N/m")
        if self.stiffness_max <= self.stiffness_min:
            raise InvalidParameter(
                "stiffness_max", stiffness_max, f"> stiffness_min = {stiffness_min:g} [N/m]"
            )
        self.stiffness_initial = in_range(
            "stiffness_initial", stiffness_initial, self.stiffness_min, self.stiffness_max, "N/m"
        )
        self.contact_force = positive("contact_force", contact_force, "N")
        self.excitation_force = non_negative("excitation_force", excitation_force, "N")
        self._r = positive("force_noise", force_noise, "N") ** 2
        self.reset()

    def reset(self) -> None:
        """Forget everything: the first guess of the stiffness, no contact, no surface."""
        self.stiffness = self.stiffness_initial
        self._g = 0.0  # k (x_e - x_ref) [N]
        self._q = 0.0  # k v_e [N/s]
        self._x_ref = 0.0
        self._P = (0.0,) * 6
        self.in_contact = False
        self._touched = False
        self.learnt = False
        self._was_excited = False
        self.excited = False
        self._mean_f = 0.0
        self.surface = 0.0
        self.surface_rate = 0.0
        self._known_rate = 0.0

    def _start_surface(self, x: float, force: float, c: float) -> None:
        """A touch-down: the surface is where the force says, at rest, uncertain."""
        k = self.stiffness
        self._x_ref = x
        self._g = force / c
        self._q = 0.0
        sigma_k = self._uncertainty_bound * k
        self._P = (
            sigma_k * sigma_k,
            0.0,
            0.0,
            (k * SURFACE_UNCERTAINTY) ** 2,
            0.0,
            (k * RATE_UNCERTAINTY) ** 2,
        )
        # a touch-down is an excitation: the force came from nothing
        self._mean_f = 0.0
        self._touched = True

    def update(
        self,
        x: float,
        force: float,
        c: float = 1.0,
        valid: bool = True,
        rate: float = 0.0,
        learn_stiffness: bool = True,
        rate_uncertainty: float = RATE_UNCERTAINTY,
    ) -> bool:
        """Take one tick's position ``x`` [m] and force ``force`` [N]; return ``in_contact``.

        Args:
            x: tool position along the outward normal [m] (as the force reading sees it:
                delayed and filtered like the reading).
            force: pressing force along the tool axis [N].
            c: the geometric factor of the model (0 < c <= 1).
            valid: False for a reading the safety supervisor held (no update).
            rate: the surface's rate [m/s] known from elsewhere (its slope under the sliding
                tool); the estimate's own rate is what remains.
            learn_stiffness: False holds the stiffness whatever the excitation (the model's
                known rate or factor is not to be trusted this tick).
            rate_uncertainty: how far the surface's own rate may be from what is known [m/s]
                (the bound of its covariance): small when its slope is known, larger when not.
        """
        if not valid:
            return self.in_contact
        if force < self.contact_force or not c > 0.0:
            self.in_contact = False
            return False
        if not self.in_contact:
            self.in_contact = True
            self._start_surface(x, force, c)
            self._publish(x)
            return True
        lam, dt = self.forgetting, self.dt
        self._known_rate = rate
        k, g, q = self.stiffness, self._g, self._q
        a, b, cc, d, e, f = self._P  # P_kk, P_kg, P_kq, P_gg, P_gq, P_qq
        # 1. the surface moves for dt (by the known rate and the estimated one), the reference
        # moves to x: [k, g, q] -> A [k, g, q], delta the tool's motion relative to the surface
        delta = x - self._x_ref - rate * dt
        self._x_ref = x
        g = g + q * dt - k * delta
        b2 = -delta * a + b + dt * cc
        d2 = delta * delta * a - 2.0 * delta * (b + dt * cc) + d + 2.0 * dt * e + dt * dt * f
        e2 = -delta * cc + e + dt * f
        b, d, e = b2, d2, e2
        # 2. forgetting: all of it while the force varies (the stiffness is observable),
        # else only the surface's part
        deviation = force - self._mean_f
        self._mean_f += (1.0 - lam) * deviation
        self.excited = learn_stiffness and abs(deviation) >= self.excitation_force
        if self.excited:
            a, b, cc, d, e, f = a / lam, b / lam, cc / lam, d / lam, e / lam, f / lam
        else:
            root = math.sqrt(lam)
            b, cc, d, e, f = b / root, cc / root, d / lam, e / lam, f / lam
        # 3. the measurement F = c g: gain K = P h / s with h = [0, c, 0]; the covariance
        # P - w u u^T, u = P h / c (its g column). Held, the stiffness keeps its variance
        # (the Joseph form with a zero gain on it: every other entry is the usual one).
        s = self._r + c * c * d
        w = c * c / s
        innovation = force - c * g
        if self.excited:
            k += c * b / s * innovation
            a -= w * b * b
        g += c * d / s * innovation
        q += c * e / s * innovation
        b, cc, d, e, f = b - w * b * d, cc - w * b * e, d - w * d * d, e - w * d * e, f - w * e * e
        # 4. guards: the stiffness in its physical range, its covariance bounded
        if k < self.stiffness_min or k > self.stiffness_max:
            k = min(max(k, self.stiffness_min), self.stiffness_max)
        if self._was_excited and not self.excited:
            self.learnt = True  # the first transient is over: the stiffness is a measurement
        self._was_excited = self.excited
        bound = (self._uncertainty_bound * k) ** 2
        if a > bound:
            scale = math.sqrt(bound / a)
            a, b, cc = bound, b * scale, cc * scale
        # ... and the surface's own rate no more uncertain than at a touch-down (forgetting
        # would otherwise let it wander on a steady contact)
        bound = (k * rate_uncertainty) ** 2
        if f > bound:
            scale = math.sqrt(bound / f)
            f, cc, e = bound, cc * scale, e * scale
        self.stiffness, self._g, self._q = k, g, q
        self._P = (a, b, cc, d, e, f)
        self._publish(x)
        return True

    @property
    def _uncertainty_bound(self) -> float:
        return STIFFNESS_UNCERTAINTY if self.learnt else FIRST_GUESS_UNCERTAINTY

    @property
    def stiffness_uncertainty(self) -> float:
        """Standard deviation of the stiffness estimate relative to it [-]."""
        return math.sqrt(max(self._P[0], 0.0)) / self.stiffness

    def _publish(self, x: float) -> None:
        k = self.stiffness
        self.surface = x + self._g / k
        self.surface_rate = self._q / k + self._known_rate
