"""A unilateral spring contact at the tool tip, with optional damping and Coulomb friction."""

from __future__ import annotations

import math
from functools import partial
from typing import NamedTuple

import numpy as np

from .._checks import non_negative, positive
from .stiffness import Stiffness, as_stiffness
from .surface import Surface

__all__ = ["DEFAULT_SLIP_SPEED", "ContactState", "SpringContact", "wrench_about"]

# Friction is smoothed as mu * Fn * v_t / sqrt(|v_t|^2 + v_s^2): below v_s it fades to zero
# instead of flipping sign every tick. 1 mm/s is well under polishing feeds (10-50 mm/s).
DEFAULT_SLIP_SPEED = 1e-3  # [m/s]
#: The force of a contact that does not press [N].
NO_FORCE = (0.0, 0.0, 0.0)


class ContactState(NamedTuple):
    """The contact at one instant.

    Attributes:
        force_world: force [N] the surface exerts on the tool, in the world frame: three
            floats (a tuple: an array per tick would cost more than the force itself).
        normal_force: its normal part [N], >= 0 (pressing positive).
        depth: penetration [m], > 0 in contact (the negative signed distance).
        normal_world: unit outward surface normal at the contact, three floats.
        in_contact: whether the tip penetrates the surface.
        stiffness: the stiffness [N/m] used (0 out of contact).
    """

    force_world: tuple[float, float, float]
    normal_force: float
    depth: float
    normal_world: tuple[float, float, float]
    in_contact: bool
    stiffness: float


#: ``new_state((...))``: a :class:`ContactState` from every field by position (the C-level
#: ``tuple.__new__``; the NamedTuple's own constructor is a Python call costing more than the
#: contact arithmetic it carries).
new_state = partial(tuple.__new__, ContactState)


def wrench_about(
    force_world: object, p_application_world: object, p_ref_world: object
) -> tuple[float, ...]:
    """Return the wrench ``(fx, fy, fz, mx, my, mz)`` [N, N m] of a point force about a point.

    Each argument is a (3,) array or three floats. Scalar arithmetic: it runs every control
    tick, and ``np.cross`` on 3-vectors costs ~10x more than these six products.
    """
    # an array as floats, inline: a helper's call would cost a fifth of this function
    f, a, b = force_world, p_application_world, p_ref_world
    fx, fy, fz = f.tolist() if isinstance(f, np.ndarray) else f
    ax, ay, az = a.tolist() if isinstance(a, np.ndarray) else a
    bx, by, bz = b.tolist() if isinstance(b, np.ndarray) else b
    rx, ry, rz = ax - bx, ay - by, az - bz
    return fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx


class SpringContact:
    """A unilateral spring along the surface normal at the tool tip.

    Normal force ``Fn = max(0, k(t, p) * depth - damping * v_n)`` where ``v_n`` is the tip's
    velocity along the outward normal: the damper only acts while pressing and the contact
    never pulls. Friction ``-mu * Fn * v_t / sqrt(|v_t|^2 + v_s^2)`` opposes the tangential tip
    velocity ``v_t``. The force on the tool is ``Fn * n_out + friction`` (it pushes the tool
    out of the surface).

    Args:
        surface: the real surface the tool touches.
        stiffness: ``k(t [s], p_world) -> [N/m]`` or a constant [N/m].
        damping: contact damping along the normal [N s/m].
        friction: Coulomb friction coefficient mu [-].
        slip_speed: tangential speed [m/s] below which friction is smoothed to zero.
    """

    def __init__(
        self,
        surface: Surface,
        stiffness: Stiffness | float,
        damping: float = 0.0,
        friction: float = 0.0,
        slip_speed: float = DEFAULT_SLIP_SPEED,
    ) -> None:
        self.surface = surface
        self.stiffness = as_stiffness(stiffness)
        self.damping = non_negative("damping", damping, "N s/m")
        self.friction = non_negative("friction", friction)
        self.slip_speed = positive("slip_speed", slip_speed, "m/s")
        self._slip_speed_sq = self.slip_speed * self.slip_speed

    def wrench(self, t: float, p_tip_world: np.ndarray, v_tip_world: object) -> ContactState:
        """Return the contact for the tip at ``p_tip_world`` [m] moving at ``v_tip_world`` [m/s].

        Both vectors are in the world frame: ``p_tip_world`` a (3,) array, ``v_tip_world`` a
        (3,) array or three floats; ``t`` [s] feeds the stiffness law.
        """
        # scalar float arithmetic: cheaper than numpy on 3-vectors in the per-tick path
        distance, nx, ny, nz = self.surface.distance_normal_xyz(*p_tip_world.tolist())
        if distance >= 0.0:
            return new_state((NO_FORCE, 0.0, 0.0, (nx, ny, nz), False, 0.0))
        depth = -distance
        k = self.stiffness(t, p_tip_world)
        v = v_tip_world
        vx, vy, vz = v.tolist() if isinstance(v, np.ndarray) else v
        v_normal = nx * vx + ny * vy + nz * vz
        normal_force = k * depth - self.damping * v_normal
        if normal_force <= 0.0:
            return new_state((NO_FORCE, 0.0, depth, (nx, ny, nz), True, k))
        fx, fy, fz = normal_force * nx, normal_force * ny, normal_force * nz
        if self.friction > 0.0:
            tx, ty, tz = vx - v_normal * nx, vy - v_normal * ny, vz - v_normal * nz
            speed_sq = tx * tx + ty * ty + tz * tz
            scale = self.friction * normal_force / math.sqrt(speed_sq + self._slip_speed_sq)
            fx, fy, fz = fx - scale * tx, fy - scale * ty, fz - scale * tz
        return new_state(((fx, fy, fz), normal_force, depth, (nx, ny, nz), True, k))
