"""The FR5 controller as documented, over a simulated plant: what each XML-RPC call does.

:class:`EmulatedFr5` answers the calls the driver makes (and a few more of the vendor's
interface) the way the controller is documented to, in its units (degrees, mm, N, N m), and
steps its plant once per accepted ``ServoJ`` with the commanded joints:

- ``ServoJ`` is carried out only between ``ServoMoveStart`` and ``ServoMoveEnd`` (or
  ``StopMotion``); without ``ServoMoveStart`` it blocks for :data:`NOT_STARTED_BLOCK` seconds,
  then answers 14 (the vendor's driver reports it blocking for seconds);
- any of its three argument lists is taken; another count answers 3, a value of the wrong type
  4, a ``cmdT`` other than the plant's period 4, a joint outside the soft limits 29;
- with a safety-stop input active, ``GetSafetyStopState`` reports it and motion commands are
  refused (the controller's own answer then is not documented: 14 here); faulted (the
  ``error14`` fault), motion commands answer 14 and ``GetRobotErrorCode`` a fault until
  ``ResetAllError``;
- ``FT_GetForceTorqueRCS`` is the plant's F/T reading (tool frame) less the zero taken by
  ``FT_SetZero(1)``; ``FT_GetForceTorqueOrigin`` the reading itself.

Faults are scheduled at the run's time (:mod:`.faults`). Every call is counted, and
:meth:`EmulatedFr5.stats` reports what the driver did (also on the wire as ``emulator.stats``,
a name the vendor's interface does not use).
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from ..plants.fr5_protocol import deg, rad, servoj_joints
from ..plants.plant import Plant
from .faults import NETWORK_FAULTS, ScheduledFault

__all__ = ["NOT_STARTED_BLOCK", "EmulatedFr5"]

#: How long ``ServoJ`` blocks without ``ServoMoveStart`` before it answers 14 [s].
NOT_STARTED_BLOCK = 2.0
#: The fault code ``GetRobotErrorCode`` reports while faulted (main, sub): the numbers'
#: meanings are not published, so any non-zero pair stands for "a fault".
FAULT_CODE = (1, 0)
#: Error codes answered (see ``fr5_protocol.ERROR_MEANINGS``).
OK, ARGUMENT_COUNT, ARGUMENT_VALUE, NOT_EXECUTED, JOINT_OVERRUN = 0, 3, 4, 14, 29
#: ``cmdT`` must equal the plant's period to this tolerance [s].
PERIOD_TOLERANCE = 1e-9
#: Calls recorded one by one in the event list (the per-tick queries and ServoJ are counted).
EVENT_CALLS = (
    "ServoMoveStart",
    "ServoMoveEnd",
    "StopMotion",
    "FT_SetZero",
    "FT_SetRCS",
    "FT_Activate",
    "SetForceSensorPayload",
    "SetForceSensorPayloadCog",
    "ResetAllError",
    "RobotEnable",
    "Mode",
)


class EmulatedFr5:
    """An FR5 controller over ``plant`` (see the module doc).

    Args:
        plant: the simulated arm; stepped once per accepted ``ServoJ``.
        dt: the plant's control period, the ``cmdT`` it expects [s].
        q_start: joints the arm stands at when the emulator starts [rad].
        soft_limits: joint soft limits (n, 2) [rad], ``[[lower, upper], ...]``.
        faults: the fault schedule.
        address: the address ``GetControllerIP`` reports.
        clock: wall clock for the event times [s] (monotonic, shared by processes).

    Attributes:
        lock: held while a call changes or reads the state.
    """

    def __init__(
        self,
        plant: Plant,
        dt: float,
        q_start: Sequence[float],
        soft_limits: np.ndarray,
        faults: Iterable[ScheduledFault] = (),
        address: str = "127.0.0.1",
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.plant, self.dt, self.clock = plant, float(dt), clock
        self.soft_limits = np.asarray(soft_limits, dtype=float)
        self.address = address
        self.lock = threading.RLock()
        self._methods: dict[str, Callable[..., Any]] = {name: getattr(self, name) for name in _WIRE}
        self._methods["emulator.stats"] = self.stats
        self.restart(q_start, faults)

    def restart(self, q_start: Sequence[float], faults: Iterable[ScheduledFault] = ()) -> None:
        """Stand the arm at ``q_start`` [rad], clear faults and counts, arm ``faults``."""
        with self.lock:
            observation = self.plant.reset(np.array(q_start, dtype=float))
            self._q = np.array(observation.q, dtype=float)
            self._wrench = np.array(observation.wrench, dtype=float)
            self._zero = np.zeros(6)
            self.k = 0
            self.servoing = False
            self.safety_inputs = [0, 0]
            self.fault = (0, 0)
            self.faults = sorted(faults, key=lambda f: f.at)
            self.fired: list[dict[str, Any]] = []
            self.stopped = False  # a fault that stops the arm has fired
            self.calls: Counter[str] = Counter()
            self.refused: Counter[str] = Counter()
            self.servoj_after_fault = 0
            self.servoj_without_start = 0
            self.events: list[list] = []
            self.first_servoj = self.last_servoj = None
            self.safety_seen: float | None = None
            self.payload: list[float] = []

    @property
    def time(self) -> float:
        """The run's time: one period per accepted ``ServoJ`` [s]."""
        return self.k * self.dt

    # --- faults ---------------------------------------------------------------------------

    def fire_due(self) -> list[str]:
        """Fire the faults whose time has come; return the network kinds among them."""
        network = []
        with self.lock:
            while self.faults and self.faults[0].at <= self.time + 1e-12:
                fault = self.faults.pop(0)
                self.fired.append(
                    {"kind": fault.kind, "at_s": fault.at, "run_s": self.time, "wall": self.clock()}
                )
                if fault.kind != "spike":
                    self.stopped = True  # every kind but a spike stops the arm
                if fault.kind == "safety_stop":
                    self.safety_inputs[0] = 1
                elif fault.kind == "error14":
                    self.fault = FAULT_CODE
                if fault.kind in NETWORK_FAULTS:
                    network.append(fault.kind)
        return network

    # --- dispatch -------------------------------------------------------------------------

    def call(self, method: str, params: Sequence) -> Any:
        """Answer one call (raises for a method the controller does not have)."""
        handler = self._methods.get(method)
        if handler is None:
            raise LookupError(f'method "{method}" is not supported')
        if method == "ServoJ" and not self.servoing:
            with self.lock:
                self.calls[method] += 1
                self.servoj_without_start += 1
            time.sleep(NOT_STARTED_BLOCK)  # outside the lock: other calls go on
            return NOT_EXECUTED
        with self.lock:
            self.calls[method] += 1
            if method in EVENT_CALLS:
                self.events.append([method, self.time, self.clock()])
            return handler(*params)

    # --- motion ---------------------------------------------------------------------------

    def _motion_refused(self) -> bool:
        return bool(self.fault[0]) or any(self.safety_inputs)

    def ServoMoveStart(self) -> int:  # noqa: N802 (the vendor's method names)
        """Enter servo mode (refused while faulted or in a safety stop)."""
        if self._motion_refused():
            self.refused["ServoMoveStart"] += 1
            return NOT_EXECUTED
        self.servoing = True
        return OK

    def ServoMoveEnd(self) -> int:  # noqa: N802
        """Leave servo mode."""
        self.servoing = False
        return OK

    def StopMotion(self) -> int:  # noqa: N802
        """Stop any motion (servo mode ends)."""
        self.servoing = False
        return OK

    def ServoJ(self, *params) -> int:  # noqa: N802
        """Step the plant to the commanded joints [deg] for one period; return the code."""
        now = self.clock()
        if self.stopped:
            self.servoj_after_fault += 1
        parsed = servoj_joints(params)
        if isinstance(parsed, int):
            return self._refuse(parsed)
        joints_deg, period = parsed
        if abs(period - self.dt) > PERIOD_TOLERANCE:
            return self._refuse(ARGUMENT_VALUE)
        if self._motion_refused():
            return self._refuse(NOT_EXECUTED)
        q = np.array(rad(joints_deg))
        lower, upper = self.soft_limits[:, 0], self.soft_limits[:, 1]
        if q.shape != lower.shape or np.any(q < lower) or np.any(q > upper):
            return self._refuse(JOINT_OVERRUN)
        observation = self.plant.step(q)
        self._q = np.array(observation.q, dtype=float)
        self._wrench = np.array(observation.wrench, dtype=float)
        self.k += 1
        if self.first_servoj is None:
            self.first_servoj = now
        self.last_servoj = now
        return OK

    def _refuse(self, code: int) -> int:
        self.refused[str(code)] += 1
        return code

    def ResetAllError(self) -> int:  # noqa: N802
        """Clear a resettable fault (not a safety stop)."""
        self.fault = (0, 0)
        return OK

    def RobotEnable(self, state: int) -> int:  # noqa: N802
        """Enable (1) or disable (0) the drives: accepted, nothing to do here."""
        return OK if state in (0, 1) else ARGUMENT_VALUE

    def Mode(self, state: int) -> int:  # noqa: N802
        """Automatic (0) or manual (1) mode: accepted, nothing to do here."""
        return OK if state in (0, 1) else ARGUMENT_VALUE

    # --- state ----------------------------------------------------------------------------

    def GetControllerIP(self) -> list:  # noqa: N802
        """``[0, address]``."""
        return [OK, self.address]

    def GetSoftwareVersion(self) -> list:  # noqa: N802
        """``[0, model, web version, controller version]``."""
        return [OK, "FR5", "emulator", "fr5-admittance emulator"]

    def GetActualJointPosDegree(self, flag: int = 1) -> list:  # noqa: N802
        """``[0, j1..j6]`` [deg]."""
        return [OK, *deg(self._q)]

    def GetActualJointPosRadian(self, flag: int = 1) -> list:  # noqa: N802
        """``[0, j1..j6]`` [rad]."""
        return [OK, *(float(v) for v in self._q)]

    def GetJointSoftLimitDeg(self, flag: int = 1) -> list:  # noqa: N802
        """``[0, j1 min, j1 max, ..., j6 min, j6 max]`` [deg]."""
        return [OK, *deg(self.soft_limits.reshape(-1))]

    def GetSafetyStopState(self) -> list:  # noqa: N802
        """``[0, SI0, SI1]``: 1 where a safety-stop input is active."""
        if any(self.safety_inputs) and self.safety_seen is None:
            self.safety_seen = self.clock()
        return [OK, *self.safety_inputs]

    def GetRobotErrorCode(self) -> list:  # noqa: N802
        """``[0, main code, sub code]`` (0, 0 without a fault)."""
        return [OK, *self.fault]

    # --- force/torque sensor --------------------------------------------------------------

    def FT_GetForceTorqueRCS(self, flag: int = 0) -> list:  # noqa: N802
        """``[0, fx, fy, fz, tx, ty, tz]`` [N, N m], tool frame, less the zero."""
        return [OK, *(float(v) for v in self._wrench - self._zero)]

    def FT_GetForceTorqueOrigin(self, flag: int = 0) -> list:  # noqa: N802
        """``[0, fx, ..., tz]``: the raw reading [N, N m]."""
        return [OK, *(float(v) for v in self._wrench)]

    def FT_SetZero(self, state: int) -> int:  # noqa: N802
        """1: take the present reading as zero; 0: remove the zero."""
        if state not in (0, 1):
            return ARGUMENT_VALUE
        self._zero = self._wrench.copy() if state == 1 else np.zeros(6)
        return OK

    def FT_SetRCS(self, ref: int, coord: Sequence[float] = ()) -> int:  # noqa: N802
        """Reference frame of the reading: only the tool frame (0) is emulated."""
        return OK if ref == 0 else ARGUMENT_VALUE

    def FT_Activate(self, state: int) -> int:  # noqa: N802
        """Activate (1) or reset (0) the sensor: accepted."""
        return OK if state in (0, 1) else ARGUMENT_VALUE

    def SetForceSensorPayload(self, weight: float) -> int:  # noqa: N802
        """Tool payload [kg]: recorded, not applied.

        How the controller takes it off its reading is not published; the stack's own
        compensation is the path emulated here.
        """
        if not math.isfinite(weight) or weight < 0.0:
            return ARGUMENT_VALUE
        self.payload = [float(weight), *self.payload[1:]]
        return OK

    def SetForceSensorPayloadCog(self, x: float, y: float, z: float) -> int:  # noqa: N802
        """Tool payload centre of mass [mm]: recorded."""
        mass = self.payload[:1] or [0.0]
        self.payload = [*mass, float(x), float(y), float(z)]
        return OK

    # --- what the driver did ----------------------------------------------------------------

    def stats(self) -> dict[str, Any]:
        """Return what the driver did, and what the emulator did to it.

        Calls by method, ServoJ accepted, refused (by code), after a fault and without
        ServoMoveStart; the events (``[method, run time, wall time]``),
        the faults fired, the first and last ServoJ's wall time, when a safety stop was first
        read, the run's time and whether the arm is in servo mode (no ``None`` values: -1
        stands for "never").
        """
        with self.lock:
            never = -1.0
            return {
                "dt": self.dt,
                "run_time_s": self.time,
                "servoj": self.k,
                "servoing": self.servoing,
                "calls": dict(self.calls),
                "refused": dict(self.refused),
                "servoj_after_fault": self.servoj_after_fault,
                "servoj_without_start": self.servoj_without_start,
                "events": [list(e) for e in self.events],
                "faults": [dict(f) for f in self.fired],
                "pending_faults": [[f.kind, f.at] for f in self.faults],
                "first_servoj_wall": never if self.first_servoj is None else self.first_servoj,
                "last_servoj_wall": never if self.last_servoj is None else self.last_servoj,
                "safety_seen_wall": never if self.safety_seen is None else self.safety_seen,
                "payload": list(self.payload),
                "joints_deg": deg(self._q),
            }


#: The vendor method names this emulator answers.
_WIRE = (
    "ServoMoveStart",
    "ServoMoveEnd",
    "StopMotion",
    "ServoJ",
    "ResetAllError",
    "RobotEnable",
    "Mode",
    "GetControllerIP",
    "GetSoftwareVersion",
    "GetActualJointPosDegree",
    "GetActualJointPosRadian",
    "GetJointSoftLimitDeg",
    "GetSafetyStopState",
    "GetRobotErrorCode",
    "FT_GetForceTorqueRCS",
    "FT_GetForceTorqueOrigin",
    "FT_SetZero",
    "FT_SetRCS",
    "FT_Activate",
    "SetForceSensorPayload",
    "SetForceSensorPayloadCog",
)
