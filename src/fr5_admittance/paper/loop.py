"""The paper's 1-D force loop (Section V.A): a tool pressing on a moving, springy surface.

``x`` runs along the surface normal, out of the workpiece. The real surface is the arm's own
(:meth:`~fr5_admittance.world.Workpiece.paper_case`: a plane, a rising plane or a sine, as a
straight pass at a unit feed sees it): ``x_e(t)`` is its height under a tool moving at 1 m/s,
so the slope rises at ``slope_rate`` per second and the sine has its period in time. The
robot's nominal path is the flat plane ``x_d = 0`` (offset outward by an optional initial
gap); the tool sits at ``x = x_d + e``, ``e`` being the controller's correction. Contact is a
unilateral spring with the arm's stiffness laws (``world.stiffness``), optionally damped:
``F = max(0, k_e(t) (x_e - x) - c (x' - x_e'))`` while ``x < x_e``, pressing positive.

Each tick: the force is measured (exactly, or through the arm's F/T sensor model), the
controller steps, and the tool moves to the commanded position through the arm's servo model
(ideal, lag, transport delay).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import non_negative, one_of, positive
from ..control.controller import ForceController
from ..control.stability import StabilityReport
from ..errors import InvalidParameter
from ..sim.sensor import ForceTorqueSensor
from ..sim.servo import JointServo
from ..world import PaperStiffness, Workpiece
from ..world.surface import Surface

__all__ = [
    "CONTROLLERS",
    "DIVERGENCE_DISTANCE",
    "SURFACES",
    "UNIT_FEED",
    "Paper1DResult",
    "paper_surface",
    "simulate",
    "surface_position",
]

#: Surfaces of the paper's Figs. 7-9.
SURFACES = ("plane", "slope", "sine")
#: Controllers compared in the paper.
CONTROLLERS = ("AC", "AAC", "TD+AAC")
#: Feed [m/s] of the pass that turns the arm's surfaces into the 1-D loop's ``x_e(t)``: at
#: 1 m/s a distance along the pass is a time.
UNIT_FEED = 1.0
#: A run stops as diverged once the tool is this far beyond the surface's and the nominal
#: path's range [m]: more than the FR5's 922 mm reach, so no real loop gets there.
DIVERGENCE_DISTANCE = 1.0


def paper_surface(
    kind: str, slope_rate: float = 0.01, sine_amplitude: float = 0.01, sine_period: float = 2.0
) -> Surface:
    """Return the real surface of the paper's case ``kind`` (part frame = world).

    Args:
        kind: ``"plane"``, ``"slope"`` or ``"sine"``.
        slope_rate: rise rate of the slope under the tool [m/s].
        sine_amplitude: amplitude of the sine [m].
        sine_period: period of the sine under the tool [s].
    """
    one_of("surface", kind, SURFACES)
    return Workpiece.paper_case(
        kind,
        UNIT_FEED,
        slope_rate=slope_rate,
        amplitude=sine_amplitude,
        period=sine_period,
    ).actual


def surface_position(surface: Surface, t: np.ndarray) -> np.ndarray:
    """Return ``x_e`` [m] at times ``t`` [s]: the height under the pass at :data:`UNIT_FEED`."""
    t = np.asarray(t, dtype=float)
    return np.asarray(surface.height(UNIT_FEED * t, np.zeros_like(t)), dtype=float)


@dataclass(frozen=True)
class Paper1DResult:
    """Time histories of one 1-D run, one entry per control tick.

    Attributes:
        t: tick times [s].
        force: contact force at the tick [N] (the true one).
        measured: the force the controller was given [N] (``force`` without a sensor model).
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
    measured: np.ndarray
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
    stiffness: PaperStiffness | None = None,
    initial_gap: float = 0.0,
    servo: JointServo | None = None,
    sensor: ForceTorqueSensor | None = None,
    damping: float = 0.0,
) -> Paper1DResult:
    """Run the 1-D loop with an existing controller (reset first), starting at rest.

    Args:
        controller: any force controller; its ``dt`` is the tick [s].
        f_desired: desired force, a step applied at t = 0 [N], > 0.
        duration: simulated time [s], > 0 (``round(duration/dt)`` ticks).
        surface: the real surface (:func:`paper_surface`); the plane by default.
        stiffness: the contact stiffness ``k(t)``; the paper's by default.
        initial_gap: distance between tool and surface at t = 0 [m], >= 0 (0 = touching).
        servo: the position servo (a scalar :class:`JointServo`); ideal by default. It is
            reset to the start position.
        sensor: the force sensor model; exact readings by default. It is reset.
        damping: contact damping [N s/m], >= 0.

    Returns:
        The time histories; if the tool runs away (an unstable loop, see
        :data:`DIVERGENCE_DISTANCE`) they end at that tick and ``diverged_at`` says when.
    """
    surface = surface or paper_surface("plane")
    stiffness = stiffness or PaperStiffness()
    dt = positive("sim.dt", controller.dt, "s")
    f_d = positive("setpoint.force", f_desired, "N")
    duration = positive("sim.duration", duration, "s")
    gap = non_negative("sim.initial_gap", initial_gap, "m")
    damping = non_negative("env.damping", damping, "N s/m")
    ticks = int(round(duration / dt))
    if ticks < 2:
        raise InvalidParameter("sim.duration", duration, f">= 2 ticks of sim.dt = {dt:g} [s]")
    servo = servo or JointServo(dt, gap)
    servo.reset(gap)
    if sensor is not None:
        sensor.reset()

    t = np.arange(ticks) * dt
    x_e = surface_position(surface, t)
    k_e = np.array([stiffness(ti) for ti in t.tolist()])
    controller.reset()
    e_limit = DIVERGENCE_DISTANCE + gap + float(np.max(np.abs(x_e)))
    force, measured, setpoint, e_out, x_out = _loop(
        controller, f_d, x_e.tolist(), k_e.tolist(), gap, servo, sensor, damping, e_limit
    )
    done = len(force)
    return Paper1DResult(
        t=t[:done],
        force=np.asarray(force),
        measured=np.asarray(measured),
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


_IDENTITY = np.eye(3)


def _read(sensor: ForceTorqueSensor, force: float) -> float:
    """The sensor's pressing force for a true one: ``-F_z`` of a reading of ``(0, 0, -F)``."""
    return -float(sensor.measure((0.0, 0.0, -force, 0.0, 0.0, 0.0), _IDENTITY)[2])


def _loop(
    controller: ForceController,
    f_d: float,
    x_e: list[float],
    k_e: list[float],
    x_d: float,
    servo: JointServo,
    sensor: ForceTorqueSensor | None,
    damping: float,
    e_limit: float,
) -> tuple[list[float], ...]:
    """The per-tick loop, kept to plain floats and lists: it runs ~10^5-10^6 times per run.

    Stops after the first tick whose correction exceeds ``e_limit`` [m] (or is not finite); the
    lists then end with that tick.
    """
    ticks = len(x_e)
    force, measured = [0.0] * ticks, [0.0] * ticks
    setpoint, e_out, x_out = [0.0] * ticks, [0.0] * ticks, [0.0] * ticks
    step, move = controller.step, servo.step
    inv_dt = 1.0 / controller.dt
    x = x_prev = x_d
    for i in range(ticks):
        depth = x_e[i] - x
        f = k_e[i] * depth if depth > 0.0 else 0.0
        if damping and f > 0.0:
            outward = (x - x_prev) - (x_e[i] - x_e[i - 1] if i else 0.0)  # tool from surface
            f = max(0.0, f - damping * outward * inv_dt)
        f_m = f if sensor is None else _read(sensor, f)
        e = step(f_d, f_m)
        force[i], measured[i] = f, f_m
        setpoint[i] = controller.setpoint
        e_out[i] = e
        x_out[i] = x
        if not abs(e) <= e_limit:  # also catches NaN
            for values in (force, measured, setpoint, e_out, x_out):
                del values[i + 1 :]
            break
        x_prev = x
        x = move(x_d + e)
    return force, measured, setpoint, e_out, x_out
