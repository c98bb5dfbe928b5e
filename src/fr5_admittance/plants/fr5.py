"""The real FR5 as a plant: its controller over XML-RPC, paced in wall-clock time.

:class:`Fr5Plant` speaks the controller's own interface (``fr5_protocol``) with the standard
library's XML-RPC client (``fr5_client``), in its units (degrees, mm), and is stepped once per
control period by :class:`~fr5_admittance.realtime.RealtimeRunner`:

- ``reset(q0)`` connects and checks the robot is ready (no safety stop, no fault, soft limits
  that hold the IK's range, the arm at the start pose ``q0`` within
  ``fr5.start_tolerance``), sets the F/T reference frame to the tool (``FT_SetRCS(0)``), sends
  the tool payload if one is set, zeroes the sensor (``FT_SetZero(1)``), then
  ``ServoMoveStart()``;
- ``step(q_cmd)`` checks the safety-stop inputs (as the vendor's SDK does before every
  ``ServoJ``), sends one ``ServoJ``, then reads the joints (``GetActualJointPosDegree``) and
  the wrench (``FT_GetForceTorqueRCS``);
- ``close()`` ends every run that connected with ``ServoMoveEnd()`` and ``StopMotion()``,
  however it ended (Ctrl-C is held off while they are sent).

Anything the controller refuses, or a call it does not answer within ``fr5.timeout``, raises
:class:`~fr5_admittance.plants.plant.PlantFault` with the run's status. The wrench is the
controller's reading in the tool frame, taken as the force on the tool (``fr5.force_sign``
flips it); it has no ground truth.

Payload: the sensor reads the tool's weight. ``FT_SetZero(1)`` at the start pose takes it off
at that orientation; the stack's own compensation with a stored payload
(``payload.compensation = "stored"``, ``payload.mass``, ``payload.com``) takes it off at every
orientation, its offsets set to that zero by the real-time runner. The stack does not
identify a payload on the real arm (that would move it through seven wrist poses before the
run): store one found on the controller (its load identification) or on a simulated plant.
``fr5.payload_mass`` / ``fr5.payload_cog`` instead hand a payload to the controller's own
compensation; the two are not combined. With both left at their defaults the controller keeps
its own setting.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from .._checks import in_range
from ..config import Setting, allows, setting
from ..errors import InvalidParameter
from .fr5_client import Fr5Client, refusal
from .fr5_protocol import (
    DEFAULT_HOST,
    DEFAULT_PORT,
    SAFETY_STOP_CODE,
    SERVOJ_FORMS,
    SERVOJ_MAX_PERIOD,
    SERVOJ_MIN_PERIOD,
    deg,
    meaning,
    rad,
    servoj_args,
)
from .plant import NO_TRUTH, Observation, PlantFault
from .registry import register_plant

__all__ = ["FR5_SETTINGS", "Check", "Fr5Plant", "Inspection", "check_fr5_settings"]

#: Longest wait for an answer of the controller [s]: about six 8 ms periods. A tick that
#: waits longer than one period is caught by the real-time watchdog anyway; this bounds how
#: long a dead controller can hold the loop.
DEFAULT_TIMEOUT = 0.05
#: Largest joint distance from the start pose at which a run starts [rad] (0.5 deg).
START_TOLERANCE = math.radians(0.5)
#: Queries the driver needs, with the number of values each answers (checked at start).
QUERIES = {
    "GetActualJointPosDegree": 6,
    "FT_GetForceTorqueRCS": 6,
    "GetSafetyStopState": 2,
    "GetRobotErrorCode": 2,
    "GetJointSoftLimitDeg": 12,
}
#: ``GetActualJointPosDegree`` flag: 1 = answer at once (0 waits for the next state).
JOINTS_NOW = 1
#: ``FT_SetRCS`` reference frame: 0 = the tool frame (the stack reads the wrench in it).
RCS_TOOL = 0


class Check(NamedTuple):
    """One readiness check of the robot.

    Attributes:
        name: what was checked (``connection``, ``methods``, ``safety``, ``fault``,
            ``soft_limits``, ``start_pose``).
        ok: whether it passed.
        detail: what was found, in words.
        status: the run's status if it failed.
    """

    name: str
    ok: bool
    detail: str
    status: str


class Inspection(NamedTuple):
    """What a look at the robot found (nothing moved).

    Attributes:
        checks: the readiness checks, in order (the first failure ends the list early when
            the robot cannot be asked further).
        q: measured joints [rad] (``None`` if not read).
        wrench: F/T reading in the tool frame [N, N m] (``None`` if not read).
        soft_limits: the controller's joint soft limits (6, 2) [rad] (``None`` if not read).
    """

    checks: list[Check]
    q: np.ndarray | None
    wrench: np.ndarray | None
    soft_limits: np.ndarray | None

    @property
    def ready(self) -> bool:
        """True if every check passed."""
        return all(check.ok for check in self.checks)


class Fr5Plant:
    """The FR5 through its controller (see the module doc).

    Args:
        host: the controller's address.
        port: its XML-RPC port.
        dt: the control period, sent as ``ServoJ``'s ``cmdT`` [s].
        timeout: longest wait for any answer [s].
        servoj_form: ``ServoJ``'s wire form (a key of ``SERVOJ_FORMS``).
        start_tolerance: largest joint distance from the start pose to start from [rad].
        zero_sensor: zero the F/T sensor at the start pose.
        force_sign: +1 or -1, applied to the controller's wrench reading.
        joint_range: ``(lower, upper)`` [rad], the joints the IK may command; the
            controller's soft limits must hold them.
        payload_mass: tool payload for the controller's compensation [kg]; 0 = leave it.
        payload_cog: its centre of mass in the sensor frame (3,) [m]; empty = leave it.

    Attributes:
        truth: always ``NO_TRUTH``: a real robot has no ground truth.
        wall_clock: True: stepped against the wall clock, once per period.
        stop_answers: the answers to ``ServoMoveEnd`` and ``StopMotion`` at close (an error
            code, or the failure in words).
        metadata: what a run's summary records of this plant (``plant_info``).
    """

    wall_clock = True

    def __init__(
        self,
        host: str,
        port: int,
        dt: float,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        servoj_form: str = "8",
        start_tolerance: float = START_TOLERANCE,
        zero_sensor: bool = True,
        force_sign: float = 1.0,
        joint_range: tuple[np.ndarray, np.ndarray] | None = None,
        payload_mass: float = 0.0,
        payload_cog: Sequence[float] = (),
    ) -> None:
        if servoj_form not in SERVOJ_FORMS:
            raise InvalidParameter("fr5.servoj_form", servoj_form, ", ".join(SERVOJ_FORMS))
        self.host, self.port, self.dt = host, int(port), float(dt)
        self.timeout, self.servoj_form = float(timeout), servoj_form
        self.start_tolerance, self.zero_sensor = float(start_tolerance), bool(zero_sensor)
        self.force_sign = float(force_sign)
        self.joint_range = joint_range
        self.payload_mass, self.payload_cog = float(payload_mass), tuple(payload_cog)
        self.truth = NO_TRUTH
        self.stop_answers: dict[str, Any] = {}
        self._client: Fr5Client | None = None
        self._run = False  # a run was begun on this connection: close() must stop it
        self._k = 0
        self.metadata: dict[str, Any] = {
            "plant": "fr5",
            "url": f"http://{self.host}:{self.port}/RPC2",
            "dt_s": self.dt,
            "servoj_form": servoj_form,
            "zero_sensor": self.zero_sensor,
            "force_sign": self.force_sign,
        }

    # --- looking ------------------------------------------------------------------------

    @property
    def sent(self) -> dict[str, int]:
        """Calls sent to the controller so far, by method name."""
        return dict(self._client.sent) if self._client is not None else {}

    def connect(self) -> Fr5Client:
        """Open the connection (once) and return its client."""
        if self._client is None:
            self._client = Fr5Client(self.host, self.port, self.timeout)
        return self._client

    def joints(self) -> np.ndarray:
        """Return the measured joints [rad]."""
        values = self.connect().query("GetActualJointPosDegree", JOINTS_NOW, values=6)
        return np.array(rad(values))

    def wrench(self) -> np.ndarray:
        """Return the F/T reading in the tool frame [N, N m], times ``force_sign``."""
        values = self.connect().query("FT_GetForceTorqueRCS", 0, values=6)
        return self.force_sign * np.array(values, dtype=float)

    def safety_code(self) -> int:
        """Return 99 while a safety-stop input (SI0 or SI1) is active, else 0.

        The SDK's own ``GetSafetyCode`` rule, on the controller's safety-stop state.
        """
        si0, si1 = self.connect().query("GetSafetyStopState", values=2)
        return SAFETY_STOP_CODE if si0 == 1 or si1 == 1 else 0

    def inspect(self, q0: np.ndarray | None = None) -> Inspection:
        """Look at the robot without moving it; return what was found (see :class:`Check`).

        Args:
            q0: the start pose [rad] to compare the measured joints with (``None``: skip).
        """
        checks: list[Check] = []
        q = wrench = limits = None

        def fail(name: str, fault: PlantFault, status: str | None = None) -> Inspection:
            checks.append(Check(name, False, fault.reason, status or fault.status))
            return Inspection(checks, q, wrench, limits)

        client = self.connect()
        try:
            ip = client.query("GetControllerIP", values=1)[0]
        except PlantFault as fault:
            return fail("connection", fault)
        checks.append(Check("connection", True, f"{client.url} answers (controller IP {ip})", ""))
        try:
            for method, count in QUERIES.items():
                client.query(method, *_query_args(method), values=count)
        except PlantFault as fault:
            lost = fault.status == "connection_lost"
            return fail("methods", fault, None if lost else "robot_not_ready")
        checks.append(Check("methods", True, "every query the driver needs answers", ""))
        try:
            checks.append(self._check_safety())
            checks.append(self._check_fault())
            limits = self.soft_limits()
            q, wrench = self.joints(), self.wrench()
        except PlantFault as fault:
            return fail("state", fault)
        checks.append(self._check_limits(limits))
        if q0 is not None:
            checks.append(self._check_start(q, np.asarray(q0, dtype=float)))
        return Inspection(checks, q, wrench, limits)

    def soft_limits(self) -> np.ndarray:
        """Return the controller's joint soft limits (6, 2) [rad]: ``[[lower, upper], ...]``."""
        values = self.connect().query("GetJointSoftLimitDeg", 1, values=12)
        return np.array(rad(values)).reshape(6, 2)

    def _check_safety(self) -> Check:
        code = self.safety_code()
        if code:
            return Check("safety", False, f"code {code}: {meaning(code)}", "safety_stop")
        return Check("safety", True, "no safety-stop input active", "")

    def _check_fault(self) -> Check:
        main, sub = self.connect().query("GetRobotErrorCode", values=2)
        if main:
            return Check(
                "fault",
                False,
                f"the controller reports fault {main}/{sub}: clear it on the pendant or web "
                "interface (ResetAllError clears resettable ones)",
                "robot_error",
            )
        return Check("fault", True, "no fault reported", "")

    def _check_limits(self, limits: np.ndarray) -> Check:
        if self.joint_range is None:
            return Check("soft_limits", True, "no joint range to compare", "")
        lower, upper = (np.asarray(v, dtype=float) for v in self.joint_range)
        bad = [
            f"j{j + 1} IK range [{math.degrees(lower[j]):.2f}, {math.degrees(upper[j]):.2f}] "
            f"deg beyond the soft limits [{math.degrees(limits[j, 0]):.2f}, "
            f"{math.degrees(limits[j, 1]):.2f}] deg"
            for j in range(len(lower))
            if lower[j] < limits[j, 0] or upper[j] > limits[j, 1]
        ]
        if bad:
            return Check(
                "soft_limits",
                False,
                "; ".join(bad) + " (raise ik.position_margin, or the soft limits on the pendant)",
                "robot_not_ready",
            )
        return Check("soft_limits", True, "the soft limits hold the IK's joint range", "")

    def _check_start(self, q: np.ndarray, q0: np.ndarray) -> Check:
        error = np.abs(q - q0)
        j = int(np.argmax(error))
        detail = (
            f"largest joint distance from the start pose {math.degrees(error[j]):.3f} deg "
            f"(j{j + 1}); allowed {math.degrees(self.start_tolerance):.3g} deg "
            "(fr5.start_tolerance)"
        )
        if error[j] > self.start_tolerance:
            target = ", ".join(f"{v:.3f}" for v in deg(q0))
            return Check(
                "start_pose",
                False,
                f"{detail}: move the arm to the start pose [{target}] deg first",
                "robot_not_ready",
            )
        return Check("start_pose", True, detail, "")

    # --- the plant protocol ---------------------------------------------------------------

    def reset(self, q0: np.ndarray) -> Observation:
        """Check the robot, set the sensor up, start servoing at ``q0``; return the reading.

        Raises:
            PlantFault: the robot is not ready (the failed check's status and detail), or a
                set-up call was refused; nothing has moved.
        """
        self._run = True
        found = self.inspect(q0)
        for check in found.checks:
            if not check.ok:
                raise PlantFault(check.status, f"{check.name}: {check.detail}")
        self._expect_zero("FT_SetRCS", RCS_TOOL, [0.0] * 6)
        if self.payload_mass > 0.0:
            self._expect_zero("SetForceSensorPayload", self.payload_mass)
        if self.payload_cog:
            self._expect_zero("SetForceSensorPayloadCog", *(1e3 * v for v in self.payload_cog))
        if self.zero_sensor:
            self._expect_zero("FT_SetZero", 1)
        self._expect_zero("ServoMoveStart")
        self._k = 0
        return self._observe()

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Send ``q_cmd`` [rad] as one ``ServoJ``; return the reading after it.

        Raises:
            PlantFault: a safety stop (no ``ServoJ`` is sent), the command refused, or no
                answer in time.
        """
        code = self.safety_code()
        if code:
            raise PlantFault(
                "safety_stop",
                f"the controller reports code {code}: {meaning(code)}; no ServoJ was sent",
            )
        self._k += 1
        args = servoj_args(self.servoj_form, deg(q_cmd), self.dt, self._k)
        code = self.connect().command("ServoJ", *args)
        if code:
            raise refusal("ServoJ", code)
        return self._observe()

    def _observe(self) -> Observation:
        return Observation(self._k * self.dt, self.joints(), self.wrench())

    def _expect_zero(self, method: str, *args: Any) -> None:
        code = self.connect().command(method, *args)
        if code:
            raise refusal(method, code)

    def close(self) -> None:
        """End a run that was begun: ``ServoMoveEnd()``, then ``StopMotion()``; disconnect.

        Each is sent once, whatever happened before (a call that failed leaves a fresh
        connection for them); their answers go to :attr:`stop_answers`. A Ctrl-C while they
        are sent is held until both are done.
        """
        if self._client is None:
            return
        from .._output import DeferredInterrupt

        client = self._client
        with DeferredInterrupt() as interrupt:
            if self._run:
                self._run = False
                for method in ("ServoMoveEnd", "StopMotion"):
                    try:
                        self.stop_answers[method] = client.command(method)
                    except PlantFault as fault:
                        self.stop_answers[method] = fault.reason
            client.close()
        self._client = None
        if interrupt.pending:
            raise KeyboardInterrupt("interrupted while stopping the robot (both stops were sent)")

    def __enter__(self) -> Fr5Plant:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


#: The arguments each query of :data:`QUERIES` is sent with.
_QUERY_ARGS = {
    "GetActualJointPosDegree": (JOINTS_NOW,),
    "FT_GetForceTorqueRCS": (0,),
    "GetJointSoftLimitDeg": (1,),
}


def _query_args(method: str) -> tuple:
    return _QUERY_ARGS.get(method, ())


# --- settings -------------------------------------------------------------------------------


@allows("a host name or IPv4 address")
def _host(key: str, value: Any, unit: str) -> str:
    from .fr5_protocol import parse_robot_url

    try:
        parse_robot_url(f"fr5://{value}")
    except ValueError:
        raise InvalidParameter(key, value, "a host name or IPv4 address") from None
    return value


@allows("a whole number in [1, 65535]")
def _port(key: str, value: Any, unit: str) -> int:
    if not 1 <= value <= 65535:
        raise InvalidParameter(key, value, "a whole number in [1, 65535]")
    return value


@allows("+1 or -1")
def _sign(key: str, value: Any, unit: str) -> float:
    if value not in (1.0, -1.0):
        raise InvalidParameter(key, value, "+1 or -1")
    return value


@allows("[] or three numbers in [-0.5, 0.5]")
def _cog(key: str, value: Any, unit: str) -> tuple:
    if value and (len(value) != 3 or any(abs(v) > 0.5 for v in value)):
        raise InvalidParameter(key, list(value), "[] or three numbers in [-0.5, 0.5] [m]")
    return value


@allows("[0.001, 10]")
def _timeout(key: str, value: Any, unit: str) -> float:
    return in_range(key, value, 0.001, 10.0, unit)


@allows("(0, 0.2]")
def _tolerance(key: str, value: Any, unit: str) -> float:
    return in_range(key, value, 0.0, 0.2, unit, low_open=True)


@allows("[0, 5]")
def _mass(key: str, value: Any, unit: str) -> float:
    return in_range(key, value, 0.0, 5.0, unit)


#: The driver's settings (``polish --robot fr5://HOST[:PORT]`` sets host and port).
FR5_SETTINGS: tuple[Setting, ...] = (
    setting(
        "fr5.host",
        DEFAULT_HOST,
        "",
        "the FR5 controller's address (polish --robot fr5://HOST[:PORT] sets it)",
        _host,
        kind="str",
    ),
    setting("fr5.port", DEFAULT_PORT, "", "the controller's XML-RPC port", _port, kind="int"),
    setting(
        "fr5.timeout",
        DEFAULT_TIMEOUT,
        "s",
        "longest wait for any answer of the controller; no answer in time is connection_lost",
        _timeout,
    ),
    setting(
        "fr5.servoj_form",
        "8",
        "",
        "ServoJ's argument list on the wire: '8' (SDK 2.1.3+, with id), '7' (SDK 2.0.5 to "
        "2.1.2), '6' (2023 SDK, no external axes)",
        kind="str",
        choices=tuple(SERVOJ_FORMS),
    ),
    setting(
        "fr5.start_tolerance",
        START_TOLERANCE,
        "rad",
        "largest joint distance from the start pose at which a run starts (0.5 deg)",
        _tolerance,
    ),
    setting(
        "fr5.zero_sensor",
        True,
        "",
        "zero the F/T sensor (FT_SetZero) at the start pose before streaming; the tool must "
        "touch nothing there",
        kind="bool",
    ),
    setting(
        "fr5.force_sign",
        1.0,
        "",
        "+1: the controller's F/T reading is the force on the tool (pressing reads Fz < 0); "
        "-1 flips it (check by pressing the tool by hand in a dry run)",
        _sign,
    ),
    setting(
        "fr5.payload_mass",
        0.0,
        "kg",
        "tool payload for the controller's compensation (SetForceSensorPayload) at start; "
        "0 = leave the controller's",
        _mass,
    ),
    setting(
        "fr5.payload_cog",
        (),
        "m",
        "its centre of mass in the sensor frame (SetForceSensorPayloadCog); [] = leave the "
        "controller's",
        _cog,
        kind="floats",
    ),
)


def check_fr5_settings(settings: Mapping[str, Any]) -> list[str]:
    """Refuse settings a real FR5 cannot run with; return warnings.

    A run on the FR5 needs the safety supervisor, a control period ``ServoJ`` takes, an FR5
    model (``robot.name`` ``fr5`` or an FR5 URDF file), and at most one payload compensation,
    not an identification (see the module doc).

    Raises:
        InvalidParameter: names the setting, its value and what is allowed.
    """
    if not settings["safety.enabled"]:
        raise InvalidParameter("safety.enabled", False, "true on a real robot (plant.kind = 'fr5')")
    dt = settings["sim.dt"]
    if not SERVOJ_MIN_PERIOD <= dt <= SERVOJ_MAX_PERIOD:
        raise InvalidParameter(
            "sim.dt",
            dt,
            f"a ServoJ period in [{SERVOJ_MIN_PERIOD:g}, {SERVOJ_MAX_PERIOD:g}] [s] on the FR5 "
            "(the FR5 streams at 0.008 s)",
        )
    name = settings["robot.name"]
    if name != "fr5" and not str(name).endswith(".urdf"):
        raise InvalidParameter(
            "robot.name", name, "'fr5' or an FR5 URDF file with plant.kind = 'fr5'"
        )
    _check_payload(settings)
    warnings = []
    if settings["fr5.timeout"] >= 0.5:
        warnings.append(
            f"fr5.timeout = {settings['fr5.timeout']:g} s: a dead controller holds the loop "
            "that long before the run stops"
        )
    return warnings


def _check_payload(settings: Mapping[str, Any]) -> None:
    """Refuse an identification on the real arm, or two compensations (see the module doc)."""
    mode = settings["payload.compensation"]
    if mode == "identify":
        raise InvalidParameter(
            "payload.compensation",
            mode,
            "'stored' (payload.mass, payload.com), 'auto' or 'off' on the real arm "
            "(plant.kind = 'fr5'): a robot run does not move the arm through the "
            "identification's poses",
        )
    if mode == "stored" and (settings["fr5.payload_mass"] > 0.0 or settings["fr5.payload_cog"]):
        raise InvalidParameter(
            "fr5.payload_mass",
            settings["fr5.payload_mass"],
            "0 and fr5.payload_cog = [] with payload.compensation = 'stored' (the stack takes "
            "the tool's weight off; the controller must not take it off again)",
        )


def _build(settings: Mapping[str, Any], robot, workpiece) -> Fr5Plant:
    margin = settings["ik.position_margin"]
    return Fr5Plant(
        settings["fr5.host"],
        settings["fr5.port"],
        settings["sim.dt"],
        timeout=settings["fr5.timeout"],
        servoj_form=settings["fr5.servoj_form"],
        start_tolerance=settings["fr5.start_tolerance"],
        zero_sensor=settings["fr5.zero_sensor"],
        force_sign=settings["fr5.force_sign"],
        joint_range=(robot.limits.lower + margin, robot.limits.upper - margin),
        payload_mass=settings["fr5.payload_mass"],
        payload_cog=settings["fr5.payload_cog"],
    )


register_plant(
    "fr5",
    _build,
    FR5_SETTINGS,
    doc="the real FR5 through its controller's XML-RPC interface, paced in wall-clock time",
    check=check_fr5_settings,
    reads_tool_weight=True,
    identifies_payload=False,
)
