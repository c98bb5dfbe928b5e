"""The tool's weight on the F/T sensor: identified from static poses, then compensated.

A real six-axis sensor under a polishing tool reads the tool's weight, and how much of it falls
on each axis changes with the tool's orientation: along the tool axis it is
``m g cos(angle)``. The stack takes it off every reading. In the sensor frame, at rest,

    F = m R^T g + b_F,        M = c x (m R^T g) + b_M,

with ``R`` the sensor's orientation in the world (from the measured joints), ``g`` gravity in
the world, ``m`` the tool's mass, ``c`` its centre of mass in the sensor frame and ``b`` the
sensor's offsets. :func:`identify_payload` fits ``m``, ``b_F`` (linear in them) and then ``c``,
``b_M`` (linear once ``m`` is known) by least squares over readings at three or more
orientations; :class:`Payload` gives the weight's wrench at any orientation, which the stack
subtracts. :func:`calibration_poses` plans the orientations: the wrist tilted both ways about
two axes and turned, from a pose lifted off the part.

In motion the sensor also reads the tool's inertia: the flange pushes the tool's mass along,
so the reading is ``contact + weight - m a`` with ``a`` the acceleration of the tool's centre
of mass (in sensor axes; its moment ``c x (-m a)`` about the sensor). :class:`ToolInertia`
gives ``m a`` from the measured joints' kinematics (the centre of mass's second difference
over the control period), delayed and low-passed as the sensor's reading is, for the stack to
add back. Left out: the tool's rotational inertia (``I alpha + omega x I omega`` in the
moments; the identification does not find ``I``), which the pressing force does not contain.
What it buys (MuJoCo plant, measured): on ``paper-sine`` with a stiff servo the force loop
regulates the tool's ``m a`` (0.12 N along the 10 mm, 2 s sine) as if it were contact; taken
off, the true steady band is 0.706 N instead of 0.849 N. Its limit: the second difference
is the mean acceleration of the two periods before, while a sensor averaging over a long
period reads that period's; at 8 ms, where the acceleration changes within a few periods
(the landing of a stepped setpoint), the compensated force leads the true one, and the force
limit's look-ahead reads the lead as a rising force (AC on ``fr5-experiment`` aborts at
17 N with it, completes at a true 17.9 N peak without it). So the stack's setting for it
(``payload.inertia``) is off by default.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter

__all__ = [
    "GRAVITY_WORLD",
    "Calibration",
    "MIN_SINGULAR_RATIO",
    "Payload",
    "ToolInertia",
    "calibration_poses",
    "check_poses",
    "force_design",
    "identify_payload",
    "moment_design",
]

#: Gravity in the world frame [m/s^2] (z up).
GRAVITY_WORLD = (0.0, 0.0, -9.81)
#: Below this mass [kg] the tool's centre of mass is not sought (its moments are too small
#: to tell it); the moment offsets are then the mean moment.
MIN_MASS = 0.01
#: The fit is refused when its design matrix's smallest singular value is below this share
#: of its largest (orientations too alike to tell the centre of mass or the offsets apart).
MIN_SINGULAR_RATIO = 0.01


@dataclass(frozen=True)
class Payload:
    """A tool on the sensor: what :func:`identify_payload` finds (or a stored calibration).

    Attributes:
        mass: the tool's mass below the sensor [kg].
        com: its centre of mass in the sensor frame (3,) [m].
        force_bias: the sensor's force offsets (3,) [N].
        torque_bias: the sensor's moment offsets (3,) [N m].
        residual: RMS of the force fit's residuals [N] (``None`` for a stored calibration).
        poses: the orientations it was identified from (0: stored).
    """

    mass: float
    com: tuple[float, float, float]
    force_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    residual: float | None = None
    poses: int = 0

    def wrench(self, R_world_sensor: np.ndarray) -> tuple[float, ...]:
        """The reading the tool alone gives at orientation ``R_world_sensor``: ``(F, M)``."""
        gx, gy, gz = GRAVITY_WORLD
        m = self.mass
        (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = R_world_sensor.tolist()
        # the weight m g in sensor axes: R^T (m g)
        fx = m * (xx * gx + yx * gy + zx * gz)
        fy = m * (xy * gx + yy * gy + zy * gz)
        fz = m * (xz * gx + yz * gy + zz * gz)
        cx, cy, cz = self.com
        bx, by, bz = self.force_bias
        tx, ty, tz = self.torque_bias
        return (
            fx + bx,
            fy + by,
            fz + bz,
            cy * fz - cz * fy + tx,
            cz * fx - cx * fz + ty,
            cx * fy - cy * fx + tz,
        )

    def zeroed(self, R_world_sensor: np.ndarray) -> Payload:
        """The same tool on a sensor zeroed at rest at ``R_world_sensor`` (``FT_SetZero``).

        A sensor zeroed at rest reads zero there: its offsets become minus the tool's weight
        wrench at that orientation, whatever they were. The mass and centre of mass stay.
        """
        weight = Payload(self.mass, self.com).wrench(R_world_sensor)
        return Payload(
            self.mass,
            self.com,
            tuple(-v for v in weight[:3]),
            tuple(-v for v in weight[3:]),
            self.residual,
            self.poses,
        )

    def compensate(self, wrench: np.ndarray, R_world_sensor: np.ndarray) -> np.ndarray:
        """Return ``wrench`` (6,) less the tool's weight and the offsets at that orientation."""
        return np.asarray(wrench, dtype=float) - np.array(self.wrench(R_world_sensor))

    def as_dict(self) -> dict:
        """The calibration as plain numbers (for a run's summary, or to store it)."""
        return {
            "mass_kg": self.mass,
            "com_m": list(self.com),
            "force_bias_N": list(self.force_bias),
            "torque_bias_N_m": list(self.torque_bias),
            "residual_N": self.residual,
            "poses": self.poses,
        }


class ToolInertia:
    """The tool's inertia as the sensor reads it: ``m a`` of its centre of mass, shaped.

    Each :meth:`wrench` call is one tick: the centre of mass's world position (from the
    sensor's pose and :attr:`Payload.com`), its second difference over ``dt`` (zero on the
    first tick after :meth:`reset`, the arm at rest), times the mass, in sensor axes, with
    its moment about the sensor; then the same transport delay and first-order low-pass as
    the sensor's reading (its ``delay_ticks`` and ``cutoff_hz``), so the two cancel.

    Args:
        dt: control period [s].
        delay_ticks: the reading's transport delay [ticks].
        cutoff_hz: the reading's low-pass cut-off [Hz], ``None`` for none.
    """

    def __init__(self, dt: float, delay_ticks: int = 0, cutoff_hz: float | None = None) -> None:
        if not dt > 0.0:
            raise InvalidParameter("dt", dt, "> 0 [s]")
        if delay_ticks < 0:
            raise InvalidParameter("delay_ticks", delay_ticks, ">= 0")
        if cutoff_hz is not None and not cutoff_hz > 0.0:
            raise InvalidParameter("cutoff_hz", cutoff_hz, "> 0 [Hz] or None")
        self.dt, self.delay_ticks, self.cutoff_hz = dt, int(delay_ticks), cutoff_hz
        self._inv_dt2 = 1.0 / (dt * dt)
        self._alpha = 1.0 if cutoff_hz is None else 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)
        self.reset()

    def reset(self) -> None:
        """At rest: no acceleration, the delay line and the filter empty."""
        self._c1: tuple[float, float, float] | None = None
        self._c2 = self._c1
        self._v1: tuple[float, float, float] | None = None
        self._line = [(0.0,) * 6] * (self.delay_ticks + 1)
        self._head = 0
        self._filtered = (0.0,) * 6

    def wrench(self, payload: Payload, placement, velocity=None) -> tuple[float, ...]:
        """Return the tick's ``(m a, c x m a)`` [N, N m] in sensor axes at sensor ``placement``.

        ``placement`` is the sensor's pose in the world (``pinocchio.SE3``, at the measured
        joints). ``velocity``: the sensor's twist ``(v, omega)`` (world axes, ``v`` of its
        origin) at the end of the period, from measured joint velocities; then ``a`` is the
        change of the centre of mass's velocity over the period, the period's mean
        acceleration, what a sensor averaging over the period reads. Without it, ``a`` is
        the centre of mass's second difference: the mean over the last two periods.
        Subtracted from the reading's inertia term ``-m a``: add it to the reading.
        """
        (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = placement.rotation.tolist()
        cx, cy, cz = payload.com
        # the centre of mass's lever from the sensor, world axes
        lx, ly, lz = (
            xx * cx + xy * cy + xz * cz,
            yx * cx + yy * cy + yz * cz,
            zx * cx + zy * cy + zz * cz,
        )
        if velocity is not None:
            (vx, vy, vz), (wx, wy, wz) = velocity
            v = (vx + wy * lz - wz * ly, vy + wz * lx - wx * lz, vz + wx * ly - wy * lx)
            v1 = self._v1 or v
            self._v1 = v
            s = payload.mass / self.dt
            ax, ay, az = (v[0] - v1[0]) * s, (v[1] - v1[1]) * s, (v[2] - v1[2]) * s
        else:
            px, py, pz = placement.translation.tolist()
            c = (px + lx, py + ly, pz + lz)
            c1 = self._c1 or c
            c2 = self._c2 or c1
            self._c2, self._c1 = c1, c
            s = payload.mass * self._inv_dt2
            ax, ay, az = (
                (c[0] - 2.0 * c1[0] + c2[0]) * s,
                (c[1] - 2.0 * c1[1] + c2[1]) * s,
                (c[2] - 2.0 * c1[2] + c2[2]) * s,
            )
        # R^T (m a): in sensor axes, and its moment about the sensor
        fx = xx * ax + yx * ay + zx * az
        fy = xy * ax + yy * ay + zy * az
        fz = xz * ax + yz * ay + zz * az
        line = self._line
        line[self._head] = (fx, fy, fz, cy * fz - cz * fy, cz * fx - cx * fz, cx * fy - cy * fx)
        self._head = (self._head + 1) % len(line)
        delayed = line[self._head]
        a = self._alpha
        if a < 1.0:
            f = self._filtered
            delayed = tuple(fi + a * (di - fi) for fi, di in zip(f, delayed, strict=True))
        self._filtered = delayed
        return delayed


@dataclass(frozen=True)
class Calibration:
    """A payload identification, run before the run (by ``Runner.calibrate``).

    Attributes:
        start: the joints it starts at, at rest, the tool clear of the part [rad].
        poses: the static poses (:func:`calibration_poses`) [rad].
        hold_ticks: ticks at rest at each pose (the second half is averaged).
        speed: the fastest joint's speed between poses [rad/s].
    """

    start: np.ndarray
    poses: list[np.ndarray]
    hold_ticks: int
    speed: float = 0.5

    def moves(self, dt: float):
        """Yield ``(command [rad], pose index or None)`` per tick: moves, then holds.

        Between poses the joints follow a cosine blend (at rest at both ends) with the
        fastest joint at about :attr:`speed`; at each pose the command is held
        :attr:`hold_ticks` ticks, yielded with the pose's index.
        """
        q = np.asarray(self.start, dtype=float)
        for i, pose in enumerate(self.poses):
            span = float(np.max(np.abs(pose - q)))
            ticks = max(1, math.ceil(0.5 * math.pi * span / (self.speed * dt)))
            for k in range(1, ticks + 1):
                s = 0.5 - 0.5 * math.cos(math.pi * k / ticks)
                yield q + s * (pose - q), None
            for _ in range(self.hold_ticks):
                yield pose, i
            q = pose


def _skew(v: np.ndarray) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _solve(A: np.ndarray, b: np.ndarray, what: str, count: int) -> np.ndarray:
    """Least squares ``A x = b``; refused if the columns are too close to dependent.

    The columns are scaled to unit length first, so the test does not depend on the units or
    the tool's mass.
    """
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0.0] = 1.0
    scaled = A / scale
    singular = np.linalg.svd(scaled, compute_uv=False)
    if singular[-1] < MIN_SINGULAR_RATIO * singular[0]:
        raise InvalidParameter(
            "payload poses",
            count,
            "orientations that tell the tool's " + what + " apart",
            f"the fit's condition is {singular[0] / max(singular[-1], 1e-300):.3g}: tilt the "
            "wrist further (payload.tilt)",
        )
    solution, *_ = np.linalg.lstsq(scaled, b, rcond=None)
    return solution / scale


def identify_payload(rotations: Sequence[np.ndarray], wrenches: Sequence[np.ndarray]) -> Payload:
    """Fit the tool's mass, centre of mass and the sensor offsets (see the module doc).

    Args:
        rotations: the sensor's orientation in the world (3, 3) at each static pose.
        wrenches: the reading (6,) ``[F, M]`` [N, N m] in the sensor frame at each pose.

    Raises:
        InvalidParameter: fewer than three poses, or orientations too alike for the fit.
    """
    n = len(rotations)
    if n < 3 or len(wrenches) != n:
        raise InvalidParameter("payload poses", n, "at least 3 orientations, one reading each")
    g = np.array(GRAVITY_WORLD)
    forces = np.array([np.asarray(w, dtype=float)[:3] for w in wrenches])
    moments = np.array([np.asarray(w, dtype=float)[3:] for w in wrenches])
    g_sensor = [np.asarray(R, dtype=float).T @ g for R in rotations]
    # F_i = m (R_i^T g) + b_F: unknowns (m, b_F)
    A = force_design(g_sensor)
    x = _solve(A, forces.reshape(-1), "mass and force offsets", n)
    mass, force_bias = float(x[0]), x[1:]
    residual = float(np.sqrt(np.mean((A @ x - forces.reshape(-1)) ** 2)))
    if abs(mass) < MIN_MASS:  # no tool to speak of: no centre of mass to find
        com, torque_bias = np.zeros(3), moments.mean(axis=0)
    else:
        # M_i = c x (m R_i^T g) + b_M = -[m R_i^T g]x c + b_M: unknowns (c, b_M)
        B = moment_design(g_sensor, mass)
        y = _solve(B, moments.reshape(-1), "centre of mass and moment offsets", n)
        com, torque_bias = y[:3], y[3:]
    return Payload(
        mass,
        tuple(com.tolist()),
        tuple(force_bias.tolist()),
        tuple(torque_bias.tolist()),
        residual,
        n,
    )


def force_design(g_sensor: Sequence[np.ndarray]) -> np.ndarray:
    """The force fit's matrix: rows ``[R_i^T g, I]`` for the unknowns ``(m, b_F)``."""
    eye = np.eye(3)
    return np.vstack([np.column_stack((gs, eye)) for gs in g_sensor])


def moment_design(g_sensor: Sequence[np.ndarray], mass: float = 1.0) -> np.ndarray:
    """The moment fit's matrix: rows ``[-[m R_i^T g]x, I]`` for the unknowns ``(c, b_M)``."""
    eye = np.eye(3)
    return np.vstack([np.hstack((-_skew(mass * np.asarray(gs)), eye)) for gs in g_sensor])


def check_poses(rotations: Sequence[np.ndarray]) -> None:
    """Refuse orientations too alike for :func:`identify_payload` (before moving the arm).

    Raises:
        InvalidParameter: the fits' matrices are ill-conditioned (see :data:`MIN_SINGULAR_RATIO`).
    """
    g = np.array(GRAVITY_WORLD)
    g_sensor = [np.asarray(R, dtype=float).T @ g for R in rotations]
    _solve(
        force_design(g_sensor), np.zeros(3 * len(g_sensor)), "mass and force offsets", len(g_sensor)
    )
    _solve(
        moment_design(g_sensor),
        np.zeros(3 * len(g_sensor)),
        "centre of mass and moment offsets",
        len(g_sensor),
    )


def calibration_poses(
    q_start: np.ndarray, lower: np.ndarray, upper: np.ndarray, tilt: float, margin: float
) -> list[np.ndarray]:
    """The static poses of an identification: the last three joints moved from ``q_start``.

    Seven poses: the start; the second-last joint (the wrist's tilt) by ``+-tilt``; the
    third-last by ``+-tilt``; and the tilt again with the last joint (the tool's spin) turned
    a quarter turn, so gravity falls along every sensor axis. Each pose is kept ``margin``
    [rad] inside the joint limits (a move that would leave them is mirrored).
    """
    q_start = np.asarray(q_start, dtype=float)
    n = q_start.size
    if n < 3:
        raise InvalidParameter("robot joints", n, "at least 3 (a wrist) for payload poses")
    wrist, tilt_joint, spin = n - 3, n - 2, n - 1
    moves = [
        {},
        {tilt_joint: tilt},
        {tilt_joint: -tilt},
        {wrist: tilt},
        {wrist: -tilt},
        {tilt_joint: tilt, spin: 0.5 * math.pi},
        {tilt_joint: -tilt, spin: -0.5 * math.pi},
    ]
    low, high = np.asarray(lower) + margin, np.asarray(upper) - margin
    poses = []
    for move in moves:
        q = q_start.copy()
        for joint, delta in move.items():
            value = q[joint] + delta
            if not low[joint] <= value <= high[joint]:
                value = q[joint] - delta  # the other way round
            q[joint] = min(max(value, low[joint]), high[joint])
        poses.append(q)
    return poses
