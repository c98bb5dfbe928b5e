"""The surface normal from the F/T reading: the contact force with its friction part removed.

A contact pushes the tool along the surface's outward normal ``n`` and drags it against its
sliding direction ``u`` (tangent to the real surface): ``f = F_n n - mu F_n u``. One reading
cannot tell friction from a surface tilted along the sliding direction (both turn the force
the same way), so the two are told apart over time:

- the friction coefficient ``mu`` is learnt while the contact is steady (the force not
  changing, so the tool slides along the surface and its velocity ``v`` is tangent to it):
  then the force's component along ``v`` is friction alone, ``mu = -f.v / |f - (f.v) v|``
  (``v`` a unit vector), low-pass filtered;
- the normal is the reading with that much friction added back along the sliding direction,
  ``n ~ f + mu |f_n| u``, where ``u`` is the tool's velocity tangential to the planned surface,
  lifted onto the real surface the present estimate describes (the tool rises with the
  surface as it slides). Low-pass filtered (first order, ``time_constant``), renormalised.

Below ``slip_speed`` there is no sliding, and no friction to remove or learn. Out of contact
the normal falls back to the one given (the planned surface's).

The friction may be given (a known pad on a known part, or a frictionless simulation: held
as given) or unknown (NaN: taken as 0 until learnt). :attr:`NormalEstimator.confidence` says
how far the normal can be trusted along the sliding direction: 1 with a given friction or
while not sliding, otherwise growing from 0 as the friction is learnt
(``1 - exp(-T / tau_mu)`` after a steady sliding time ``T``). :attr:`NormalEstimator.reading`
is each reading's normal before the low-pass (friction removed).
"""

from __future__ import annotations

import math

from .._checks import non_negative, positive

__all__ = [
    "DEFAULT_FRICTION_TIME_CONSTANT",
    "DEFAULT_NORMAL_TIME_CONSTANT",
    "DEFAULT_SLIP_SPEED",
    "NormalEstimator",
]

#: Time constant of the normal's low-pass [s]: a few control periods at 125 Hz, fast next to
#: the tilt changes of a polishing pass (a 0.3 m cylinder at 50 mm/s turns at 0.17 rad/s).
DEFAULT_NORMAL_TIME_CONSTANT = 0.02
#: Time constant of the friction coefficient's low-pass [s], counted in steady sliding: long
#: enough to average out the tool's small motion along the normal, which tilts single readings.
DEFAULT_FRICTION_TIME_CONSTANT = 0.2
#: Sliding speed [m/s] below which the force is not corrected for friction.
DEFAULT_SLIP_SPEED = 1e-3
#: Largest friction coefficient the estimate takes (beyond it a pad would not slide).
MAX_FRICTION = 2.0


class NormalEstimator:
    """Filtered outward surface normal from the contact force (see the module doc).

    Args:
        dt: sampling period [s].
        time_constant: time constant of the normal's low-pass [s], > 0.
        contact_force: force magnitude [N] below which there is no contact to read.
        slip_speed: sliding speed [m/s] below which friction is not removed nor learnt.
        friction_time_constant: time constant of the friction coefficient's low-pass [s].
        friction: the friction coefficient known at the start [-], or NaN if unknown.

    Attributes:
        normal: the estimate, a unit vector as three floats (world axes).
        reading: the last reading's normal, friction removed, before the low-pass.
        friction: the friction coefficient used (given, or learnt) [-].
        confidence: the trust in the normal along the sliding direction [-], in [0, 1].
        in_contact: the last reading was a contact.
    """

    def __init__(
        self,
        dt: float,
        time_constant: float = DEFAULT_NORMAL_TIME_CONSTANT,
        contact_force: float = 0.5,
        slip_speed: float = DEFAULT_SLIP_SPEED,
        friction_time_constant: float = DEFAULT_FRICTION_TIME_CONSTANT,
        friction: float = math.nan,
    ) -> None:
        self.dt = positive("dt", dt, "s")
        self.time_constant = positive("time_constant", time_constant, "s")
        self.contact_force = positive("contact_force", contact_force, "N")
        self.slip_speed = non_negative("slip_speed", slip_speed, "m/s")
        tau_mu = positive("friction_time_constant", friction_time_constant, "s")
        self._alpha = 1.0 - math.exp(-self.dt / self.time_constant)
        self._alpha_mu = 1.0 - math.exp(-self.dt / tau_mu)
        self.friction_given = (
            math.nan
            if math.isnan(friction)
            else min(non_negative("friction", friction), MAX_FRICTION)
        )
        self.reset((0.0, 0.0, 1.0))

    def reset(self, normal: tuple[float, float, float]) -> None:
        """Start from ``normal`` (a unit vector), out of contact, the friction as given."""
        self.normal = self.reading = tuple(normal)
        known = not math.isnan(self.friction_given)
        self.friction = self.friction_given if known else 0.0
        self._friction = self.friction  # the filter's own, signed value
        self._learnt = 1.0 if known else 0.0  # how far the friction is known [0, 1]
        self._learning = not known  # a given friction is held, an unknown one learnt
        self.confidence = 1.0
        self.in_contact = False

    def update(
        self,
        force: tuple[float, float, float],
        velocity: tuple[float, float, float],
        n_planned: tuple[float, float, float],
        steady: bool = False,
    ) -> tuple[float, float, float]:
        """Take one reading; return the normal estimate.

        Args:
            force: force the contact exerts on the tool [N], world axes.
            velocity: the tool tip's velocity [m/s], world axes.
            n_planned: the planned surface's outward normal (unit, world axes): the
                fallback out of contact, and the surface the sliding is measured on.
            steady: the contact force is steady (the friction may be learnt).
        """
        fx, fy, fz = force
        size2 = fx * fx + fy * fy + fz * fz
        if size2 < self.contact_force * self.contact_force:
            self.normal, self.in_contact = tuple(n_planned), False
            self.reading = self.normal
            self.confidence = 1.0
            return self.normal
        nx, ny, nz = self.normal if self.in_contact else n_planned
        px, py, pz = n_planned
        vx, vy, vz = velocity
        # the velocity tangential to the plan (pressing in or backing out is not sliding)
        along = vx * px + vy * py + vz * pz
        tx, ty, tz = vx - along * px, vy - along * py, vz - along * pz
        sliding = math.sqrt(tx * tx + ty * ty + tz * tz) > self.slip_speed
        gx, gy, gz = fx, fy, fz
        if sliding:
            if steady and self._learning:  # sliding along the surface: the force along v is
                # friction alone
                speed = math.sqrt(vx * vx + vy * vy + vz * vz)
                along = (fx * vx + fy * vy + fz * vz) / speed
                ox, oy, oz = (
                    fx - along * vx / speed,
                    fy - along * vy / speed,
                    fz - along * vz / speed,
                )
                # signed: a tool pressing in or backing out a little tilts single readings
                # either way, and the filter averages that out (a clipped one would not)
                mu = -along / math.sqrt(ox * ox + oy * oy + oz * oz)
                self._friction += self._alpha_mu * (mu - self._friction)
                self.friction = min(max(self._friction, 0.0), MAX_FRICTION)
                self._learnt += self._alpha_mu * (1.0 - self._learnt)
            # the sliding direction: the velocity tangential to the plan, lifted onto the
            # surface of the present estimate
            rise = -(tx * nx + ty * ny + tz * nz) / max(nx * px + ny * py + nz * pz, 1e-3)
            ux, uy, uz = tx + rise * px, ty + rise * py, tz + rise * pz
            slide = math.sqrt(ux * ux + uy * uy + uz * uz)
            if self.friction > 0.0:
                normal_part = fx * nx + fy * ny + fz * nz
                drag = self.friction * max(normal_part, 0.0) / slide
                gx, gy, gz = fx + drag * ux, fy + drag * uy, fz + drag * uz
        self.confidence = self._learnt if sliding else 1.0
        size = math.sqrt(gx * gx + gy * gy + gz * gz)
        gx, gy, gz = gx / size, gy / size, gz / size
        self.reading = (gx, gy, gz)
        a = self._alpha
        mx, my, mz = nx + a * (gx - nx), ny + a * (gy - ny), nz + a * (gz - nz)
        norm = math.sqrt(mx * mx + my * my + mz * mz)
        self.normal = (mx / norm, my / norm, mz / norm)
        self.in_contact = True
        return self.normal
