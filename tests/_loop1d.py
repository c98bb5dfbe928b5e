"""A 1-D force loop with the arm's servo and sensor models and the stack's estimator.

For the new controllers' tests: the tool at ``x`` along the outward normal presses on a
spring of stiffness ``k`` whose surface is at ``x_e(t)``; the controller's correction goes
through the servo model (delay, lag), the force through the sensor model (delay, low-pass),
and the stack's contact estimator is fed the measured position and force each tick, as the
stack feeds it on the arm.
"""

from __future__ import annotations

import math

import numpy as np

from fr5_admittance.control.controller import uses_estimate
from fr5_admittance.estimation import ContactEstimator, ContactRLS, NormalEstimator
from fr5_admittance.sim.sensor import ForceTorqueSensor
from fr5_admittance.sim.servo import JointServo

UP = (0.0, 0.0, 1.0)
_I = np.eye(3)


def run_1d(
    controller,
    *,
    force: float = 10.0,
    seconds: float = 2.0,
    k: float = 6000.0,
    surface=lambda t: 0.0,
    servo_delay: int = 0,
    servo_tau: float = 0.0,
    sensor_delay: int = 0,
    sensor_cutoff: float = 0.0,
    noise: float = 0.0,
    stiffness_initial: float = 6000.0,
    limit: float = 1.0,
) -> dict[str, np.ndarray]:
    """Run the loop from rest touching the surface; return t, force, measured, e, x.

    Stops early (the arrays end there) once ``|e|`` passes ``limit`` [m] or is not finite.
    """
    dt = controller.dt
    ticks = int(round(seconds / dt))
    servo = JointServo(dt, 0.0, "lag" if servo_tau else "ideal", servo_tau or None, servo_delay)
    sensor = ForceTorqueSensor(
        dt, noise_std_force=noise, delay_ticks=sensor_delay, cutoff_hz=sensor_cutoff or None, seed=3
    )
    rls = ContactRLS(dt, stiffness_initial=stiffness_initial)
    estimator = ContactEstimator(dt, rls, NormalEstimator(dt), sensor_delay, sensor_cutoff)
    estimator.reset(UP, 0.0)
    controller.reset()
    observes = uses_estimate(controller)
    out = {name: [] for name in ("t", "force", "measured", "e", "x")}
    x = x_prev = 0.0
    for i in range(ticks):
        t = i * dt
        depth = surface(t) - x
        f = k * depth if depth > 0.0 else 0.0
        f_m = -float(sensor.measure((0.0, 0.0, -f, 0.0, 0.0, 0.0), _I)[2])
        estimate = estimator.update(
            t, x, f_m, (0.0, 0.0, f_m), (0.0, 0.0, (x - x_prev) / dt), UP, UP
        )
        if observes:
            controller.observe(estimate)
        e = controller.step(force, f_m)
        for name, value in zip(out, (t, f, f_m, e, x), strict=True):
            out[name].append(value)
        if not (math.isfinite(e) and abs(e) <= limit):
            break
        x_prev = x
        x = servo.step(e)
    return {name: np.asarray(values) for name, values in out.items()}


def diverged(run: dict[str, np.ndarray], seconds: float, dt: float, force: float = 10.0) -> bool:
    """True if the loop did not settle: it stopped early (the correction ran away), or over
    its last tenth the force is still off the set force by more than half of it somewhere (a
    linear loop that is unstable grows until the contact lets go, then bounces on and off the
    part, or leaves it)."""
    if len(run["t"]) < int(round(seconds / dt)):
        return True
    f = run["force"]
    tail = f[-len(f) // 10 :]
    return bool(np.max(np.abs(tail - force)) > 0.5 * force)
