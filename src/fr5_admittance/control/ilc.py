"""Iterative learning across raster passes (ILC), a wrapper around any force controller.

A raster goes over the same strip of the part pass after pass, so the force error a pass
leaves (the surface's waviness the loop follows late, a hard or soft zone) comes back at the
same place on the next. ILC learns it: a force correction ``u`` [N], indexed by the arc
position along the strip ``s`` (see :class:`~fr5_admittance.stack.targets`), is taken off the
setpoint the inner controller gets (``F_d - u``: the inner loop turns it into the correction
along the normal, at the gain it has, so the learning acts through the loop's setpoint
response, which is near 1 for any working force loop, rather than through its rejection of a
position offset, which is near 0 for a stiff one), and after each pass

    u_{j+1}(s) = Q[ u_j(s) + gain * e_j(s + delta) ],

with ``e_j`` the pass's force error ``F - F_d`` averaged in bins of ``spacing`` along ``s``,
``delta`` a lead of ``lead`` seconds of travel along the pass (the inner loop answers late),
and ``Q`` a zero-phase first-order low-pass over ``filter_length`` (forward and backward
along ``s``: it keeps the learning from amplifying what the loop cannot follow).
Passes run both ways, and a lag shows on the other side of a bump on a pass that runs the
other way, so what is learnt is kept per direction: a pass learns from the last pass run the
same way. Between passes the correction fades (time constant :data:`FADE_TIME`).

Learning converges (the error falling pass after pass) where ``|1 - gain T e^{j w lead}| < 1``,
``T`` the inner loop's setpoint response at the error's frequency ``w``: near 1 in the band
the loop follows, so ``gain`` must lie in (0, 2); ``Q`` cuts the band above. The stability of
each pass is the inner controller's (its own check runs).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._checks import finite, in_range, non_negative, positive
from ..config import setting
from ..errors import InvalidParameter
from ..settings import non_negative_check, positive_check, range_check
from .controller import ForceController, uses_estimate
from .registry import register_wrapper

if TYPE_CHECKING:
    from ..estimation import ContactEstimate

__all__ = [
    "DEFAULT_FILTER_LENGTH",
    "DEFAULT_GAIN",
    "DEFAULT_SPACING",
    "FADE_TIME",
    "ILC_SETTINGS",
    "IterativeLearningController",
    "zero_phase_lowpass",
]

#: Time constant [s] with which the learnt correction fades off the passes (stepovers).
FADE_TIME = 0.05
#: Learning gain [-]: most of a pass's error is learnt for the next, well inside (0, 2).
DEFAULT_GAIN = 0.8
#: Bin width along the strip [m]: 1 mm, a few ticks of travel at polishing feeds.
DEFAULT_SPACING = 1e-3
#: Length of the zero-phase low-pass along the strip [m]: 2 mm keeps 91 % of a 40 mm wave
#: (and the learning's fixed point within ~10 % of it), and cuts what is finer than the bins.
DEFAULT_FILTER_LENGTH = 2e-3


def zero_phase_lowpass(values: np.ndarray, alpha: float) -> np.ndarray:
    """First-order low-pass of gain ``alpha`` run forward, then backward (no phase shift)."""
    out = np.array(values, dtype=float)
    for order in (range(1, out.size), range(out.size - 2, -1, -1)):
        step = 1 if order.step == 1 else -1
        for i in order:
            out[i] = out[i - step] + alpha * (out[i] - out[i - step])
    return out


class IterativeLearningController:
    """An inner controller plus a correction learnt pass by pass (see the module doc).

    Args:
        controller: the inner force controller.
        gain: learning gain [-], in (0, 2).
        spacing: bin width along the strip [m], > 0.
        filter_length: length of the zero-phase low-pass along the strip [m], >= 0 (0: none).
        lead: lead of the learning, in seconds of travel [s], >= 0.

    Attributes:
        name: the inner controller's name followed by ``"+ILC"``.
        controller: the inner controller.
        correction: the learnt force correction taken off the setpoint at the last tick [N].
        passes: how many passes have been learnt from.
    """

    def __init__(
        self,
        controller: ForceController,
        gain: float = DEFAULT_GAIN,
        spacing: float = DEFAULT_SPACING,
        filter_length: float = DEFAULT_FILTER_LENGTH,
        lead: float = 0.0,
    ) -> None:
        self.controller = controller
        self.name = controller.name + "+ILC"
        self.gain = in_range("gain", gain, 0.0, 2.0, low_open=True, high_open=True)
        self.spacing = positive("spacing", spacing, "m")
        self.filter_length = non_negative("filter_length", filter_length, "m")
        self.lead = non_negative("lead", lead, "s")
        self._alpha = (
            1.0 - math.exp(-self.spacing / self.filter_length) if self.filter_length else 1.0
        )
        self._fade = math.exp(-controller.dt / FADE_TIME)
        self._observes = uses_estimate(controller)
        self.reset()

    dt = property(lambda self: self.controller.dt, doc="Control period [s].")
    e = property(lambda self: self.controller.e, doc="Correction along the outward normal [m].")
    e_dot = property(lambda self: self.controller.e_dot, doc="Its rate [m/s].")

    @property
    def setpoint(self) -> float:
        """The setpoint used at the last tick, before the learnt correction [N]."""
        return self._setpoint

    def reset(self) -> None:
        """Return to rest and forget everything learnt."""
        self.controller.reset()
        self.correction = 0.0
        self._setpoint = 0.0
        self.passes = 0
        self._memory: dict[int, tuple[int, np.ndarray]] = {}  # direction -> (first bin, u)
        self._pass = -1
        self._direction = 0
        self._arc = math.nan
        self._bins: dict[int, list[float]] = {}  # bin -> [sum of errors, count]
        self._ticks = 0
        self._arc_first = self._arc_last = math.nan

    def observe(self, estimate: ContactEstimate) -> None:
        """Take where the tick is on the strip (and hand the estimate to the inner one)."""
        if self._observes:
            self.controller.observe(estimate)
        if estimate.pass_index != self._pass:
            self._finish_pass()
            self._pass, self._direction = estimate.pass_index, estimate.pass_direction
        self._arc = estimate.arc

    def step(self, f_desired: float, f_measured: float) -> float:
        """Advance the inner controller on the setpoint less the learnt correction [m]."""
        if self._pass >= 0 and math.isfinite(self._arc):
            index = round(self._arc / self.spacing)
            cell = self._bins.setdefault(index, [0.0, 0])
            cell[0] += f_measured - f_desired
            cell[1] += 1
            if self._ticks == 0:
                self._arc_first = self._arc
            self._arc_last = self._arc
            self._ticks += 1
            self.correction = self._learnt(self._direction, self._arc)
        else:
            self.correction *= self._fade
        self._setpoint = f_desired
        return self.controller.step(f_desired - self.correction, f_measured)

    def _learnt(self, direction: int, arc: float) -> float:
        stored = self._memory.get(direction)
        if stored is None:
            return 0.0
        first, u = stored
        position = arc / self.spacing - first
        if position <= 0.0:
            return float(u[0])
        if position >= u.size - 1:
            return float(u[-1])
        i = int(position)
        w = position - i
        return float(u[i] + w * (u[i + 1] - u[i]))

    def _finish_pass(self) -> None:
        """At a pass's end: update the direction's correction from the pass's errors."""
        if self._pass < 0 or not self._bins or self._ticks < 2:
            self._bins, self._ticks = {}, 0
            return
        first, last = min(self._bins), max(self._bins)
        indices = np.arange(first, last + 1)
        measured = np.array([i in self._bins for i in indices])
        errors = np.array(
            [self._bins[i][0] / self._bins[i][1] if i in self._bins else 0.0 for i in indices]
        )
        errors = np.interp(indices, indices[measured], errors[measured])
        # the lead: the error the pass met delta further along its own direction
        speed = abs(self._arc_last - self._arc_first) / ((self._ticks - 1) * self.dt)
        shift = self._direction * self.lead * speed / self.spacing
        errors = np.interp(indices + shift, indices, errors)
        learnt = np.array([self._learnt(self._direction, i * self.spacing) for i in indices])
        learnt = zero_phase_lowpass(learnt + self.gain * errors, self._alpha)
        self._memory[self._direction] = (first, learnt)
        self.passes += 1
        self._bins, self._ticks = {}, 0

    def realised(self, e_realised: float) -> None:
        """Anti-windup: the inner controller's (the correction is all its own)."""
        self.controller.realised(finite("e_realised", e_realised, "m"))

    def restart(self, f_measured: float) -> None:
        """Touch-down: the inner controller restarts."""
        self.controller.restart(f_measured)


#: The ILC wrapper's settings.
ILC_SETTINGS = (
    setting(
        "ilc.gain",
        DEFAULT_GAIN,
        "",
        "ILC learning gain (fraction of a pass's force error learnt for the next)",
        range_check(0.0, 2.0, low_open=True, high_open=True),
    ),
    setting("ilc.spacing", DEFAULT_SPACING, "m", "ILC bin width along the strip", positive_check),
    setting(
        "ilc.filter_length",
        DEFAULT_FILTER_LENGTH,
        "m",
        "ILC zero-phase low-pass length along the strip; 0 = none",
        non_negative_check,
    ),
    setting(
        "ilc.lead", 0.0, "s", "ILC lead of the learning, in seconds of travel", non_negative_check
    ),
)


def _ilc(settings, dt: float, controller: ForceController) -> IterativeLearningController:
    try:
        return IterativeLearningController(
            controller,
            settings["ilc.gain"],
            settings["ilc.spacing"],
            settings["ilc.filter_length"],
            settings["ilc.lead"],
        )
    except InvalidParameter as error:
        raise InvalidParameter(
            "ilc." + error.name, error.value, error.allowed, error.hint
        ) from None


register_wrapper(
    "ILC",
    _ilc,
    ILC_SETTINGS,
    "iterative learning across raster passes, indexed by arc position along the strip",
)
