"""The force-controller protocol shared by AC, AAC and TD-shaped controllers.

Sign conventions (all controllers):

- forces are magnitudes, positive when the tool presses on the part [N];
- the returned correction ``e`` is along the surface's OUTWARD normal [m]: positive moves the
  tool away from the part, so too much force makes ``e`` grow.

A controller that uses the online contact estimate (stiffness, surface position and rate,
where the tick is on the strip of passes) also has ``observe(estimate)``
(:class:`EstimatingController`): the loop hands it the tick's
:class:`~fr5_admittance.estimation.ContactEstimate` before ``step``. One without it never
sees an estimate, and runs exactly as before.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from ..estimation import ContactEstimate

__all__ = ["EstimatingController", "ForceController", "uses_estimate"]


@runtime_checkable
class ForceController(Protocol):
    """What the 1-D loop, the arm loop and a driver need from a force controller.

    Attributes:
        name: short label, e.g. ``"AC"``, ``"AAC"``, ``"TD+AAC"``.
        dt: control period [s].
        e: correction along the outward normal [m].
        e_dot: its rate [m/s].
        setpoint: force setpoint actually used at the last tick [N].
    """

    name: str
    dt: float
    e: float
    e_dot: float
    setpoint: float

    def reset(self) -> None:
        """Return to rest: zero correction, zero rate, no memory of past errors."""

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance one tick; return the correction ``e`` [m] along the outward normal."""

    def realised(self, e_realised: float) -> None:
        """Anti-windup hook: tell the controller the correction the robot actually realised [m]."""

    def restart(self, f_measured: float) -> None:
        """Touch-down hook: contact was just made, with ``f_measured`` [N] felt.

        A setpoint shaper restarts from the force felt, so the contact builds up along a ramp
        instead of a step; a plain controller has nothing to restart.
        """


@runtime_checkable
class EstimatingController(ForceController, Protocol):
    """A force controller that also reads the online contact estimate each tick."""

    def observe(self, estimate: ContactEstimate) -> None:
        """Take this tick's contact estimate (called before :meth:`step`)."""


def uses_estimate(controller: object) -> bool:
    """True if ``controller`` has an ``observe(estimate)`` hook (see the module doc)."""
    return callable(getattr(controller, "observe", None))
