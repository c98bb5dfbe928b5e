"""A force controller written outside the package (a PI law), registered and polished with.

Registering a controller is one call: a name, a factory ``factory(settings, dt)`` returning
an object with ``reset``, ``step(f_desired, f_measured) -> e``, ``realised`` and ``restart``,
the settings it reads (they join every scenario's schema, so ``--set pi.kp=...`` works), and,
if a theory exists, a stability check run before any simulation. The new kind is then
selectable everywhere a built-in one is: ``controller.kind``, ``--controller PI``, ``TD+PI``
(the tracking differentiator in front), ``faults --controller PI``. This script runs
``fr5-experiment`` with the PI law and with TD+PI beside the paper's TD+AAC.
"""

from __future__ import annotations

from _common import SMOKE
from fr5_admittance import Setting, UnstableSettings, register_controller, run_scenario

#: A short pass in smoke mode (the tests), the whole raster otherwise.
OVERRIDES = (
    {"path.kind": "line", "path.length": 0.02, "path.dwell": 0.5, "sim.steady_window": 0.5}
    if SMOKE
    else {}
)


class PIForceController:
    """Position-based PI force control: ``e = kp (F - F_d) + ki * integral of (F - F_d) dt``.

    ``e`` [m] is the correction along the outward normal (too much force moves the tool
    away). Anti-windup: when the arm could not realise ``e``, the integral is set back so
    that the law gives the realised correction.
    """

    name = "PI"

    def __init__(self, kp: float, ki: float, dt: float) -> None:
        self.kp, self.ki, self.dt = kp, ki, dt
        self.reset()

    def reset(self) -> None:
        """Rest: no correction, no integral."""
        self.e = self.e_dot = self.setpoint = 0.0
        self.integral = 0.0  # [N s]
        self._error = 0.0

    def step(self, f_desired: float, f_measured: float) -> float:
        """One tick: the correction [m] for the measured force [N]."""
        self.setpoint = f_desired
        self._error = f_measured - f_desired
        self.integral += self._error * self.dt
        e = self.kp * self._error + self.ki * self.integral
        self.e_dot, self.e = (e - self.e) / self.dt, e
        return e

    def realised(self, e_realised: float) -> None:
        """Back-calculate the integral to the correction the arm really made."""
        if self.ki:
            self.integral = (e_realised - self.kp * self._error) / self.ki
        self.e = e_realised

    def restart(self, f_measured: float) -> None:
        """Touch-down: nothing to restart (no setpoint shaping of its own)."""


def pi_stability(settings, dt, stiffness, changed=(), dt_key="sim.dt") -> None:
    """The proportional part alone on the stiffest contact: ``kp k_e < 1`` or it oscillates.

    (Position-based force control on a spring of stiffness k_e: each tick's correction is
    ``kp k_e`` times the last one's, with the sign flipped.)
    """
    worst = settings["pi.kp"] * stiffness[1]
    if worst >= 1.0:
        raise UnstableSettings(
            f"pi.kp = {settings['pi.kp']:g} m/N times the stiffness {stiffness[1]:g} N/m is "
            f"{worst:.3g} >= 1: stable from pi.kp < {1.0 / stiffness[1]:.3g} m/N"
        )


register_controller(
    "PI",
    lambda settings, dt: PIForceController(settings["pi.kp"], settings["pi.ki"], dt),
    settings=[
        Setting("pi.kp", 2e-5, unit="m/N", doc="PI force controller: proportional gain"),
        Setting("pi.ki", 2e-3, unit="m/(N s)", doc="PI force controller: integral gain"),
    ],
    stability=pi_stability,
    doc="PI force control (examples/07_custom_controller.py)",
    replace=True,
)


def main() -> None:
    """Polish fr5-experiment with PI, TD+PI and TD+AAC; print peak force and steady band."""
    print(f"{'controller':<8}  {'status':<10}  {'peak [N]':>8}  {'steady band [N]':>15}")
    for kind in ("PI", "TD+PI", "TD+AAC"):
        summary = run_scenario("fr5-experiment", kind, overrides=OVERRIDES)
        band = summary["steady_state_band_N"]
        band_text = "n/a" if band is None else f"{band:.3f}"
        print(f"{kind:<8}  {summary['status']:<10}  {summary['peak_N']:>8.2f}  {band_text:>15}")


if __name__ == "__main__":
    main()
