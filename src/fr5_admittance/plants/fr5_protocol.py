"""The FR5 controller's XML-RPC interface, as facts: address, method names, units, codes.

The FAIRINO controller answers XML-RPC (HTTP POST to ``/RPC2``) on port 20003; the vendor's
Python SDK is a thin layer over the same calls. Its units are degrees and millimetres (forces
in N and N m). Every call answers an error code first: a command answers a bare ``int`` (0 =
success), a query a flat array ``[code, value, ...]``. Servo streaming is ``ServoMoveStart()``,
then one ``ServoJ`` per control period, then ``ServoMoveEnd()``; ``StopMotion()`` stops any
motion. The SDK refuses to send ``ServoJ`` while a safety-stop input (SI0 or SI1) is active
and reports code 99 itself for it.

``ServoJ`` has three argument lists on the wire, by firmware / SDK generation
(:data:`SERVOJ_FORMS`); :func:`servoj_args` builds the one a setting names.

This module needs only the standard library: the driver, the emulator and the settings
checks share it.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "ERROR_MEANINGS",
    "RPC_PATH",
    "SAFETY_STOP_CODE",
    "SERVOJ_FORMS",
    "SERVOJ_MAX_PERIOD",
    "SERVOJ_MIN_PERIOD",
    "URL_SCHEME",
    "deg",
    "meaning",
    "parse_robot_url",
    "rad",
    "servoj_args",
    "servoj_joints",
]

#: The controller's factory address and its XML-RPC port and path.
DEFAULT_HOST = "192.168.58.2"
DEFAULT_PORT = 20003
RPC_PATH = "/RPC2"
#: How ``--robot`` names an FR5: ``fr5://HOST[:PORT]``.
URL_SCHEME = "fr5"
#: The code the SDK reports while a safety-stop input (SI0 or SI1) is active.
SAFETY_STOP_CODE = 99
#: ``ServoJ``'s command period ``cmdT``: the vendor documents 1 ms to 16 ms [s].
SERVOJ_MIN_PERIOD = 0.001
SERVOJ_MAX_PERIOD = 0.016
#: External-axis positions sent with ``ServoJ`` (none fitted): the vendor's examples send 4.
AXIS_COUNT = 4

#: ``ServoJ`` wire forms: name -> what follows the 6 joint angles [deg], and where it is used.
SERVOJ_FORMS = {
    "8": "axisPos[4], acc, vel, cmdT, filterT, gain, id (SDK 2.1.3 and later, robot 3.8.3+)",
    "7": "axisPos[4], acc, vel, cmdT, filterT, gain (SDK 2.0.5 to 2.1.2)",
    "6": "acc, vel, cmdT, filterT, gain (the 2023 SDK, no external axes)",
}

#: Error codes and what they mean (the vendor's error table, in our words).
ERROR_MEANINGS = {
    -4: "the XML-RPC command failed inside the controller (see the controller's log)",
    -3: "XML-RPC communication failed (check the network and the controller's address)",
    -2: "communication with the controller failed (check the cable and the controller)",
    -1: "other error (see the controller's log)",
    0: "success",
    3: "the number of arguments does not match the interface",
    4: "an argument's value or type is out of range",
    14: "the interface could not execute: check the web interface or the state feedback "
    "for a fault",
    18: "a robot program is running: stop it first",
    25: "data error: the computation failed",
    28: "the inverse kinematics gave an abnormal result",
    29: "ServoJ joint overrun: a commanded joint is outside its range",
    30: "a fault that cannot be reset: power the control box off and on",
    32: "a joint is over its limit: move it back inside the soft limits in drag mode",
    38: "singular pose: the computation failed",
    59: "the force/torque sensor is not activated",
    60: "the force/torque sensor's reference frame is not the tool frame",
    64: "the command was not added to the motion queue",
    SAFETY_STOP_CODE: "safety stop: a safety-stop input (SI0 or SI1) is active",
    112: "the given pose cannot be reached",
}

_HOST = re.compile(r"^[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?$")


def meaning(code: int) -> str:
    """Return what error ``code`` means, in words (``"unknown error code N"`` if unlisted)."""
    return ERROR_MEANINGS.get(int(code), f"unknown error code {int(code)}")


def deg(q_rad: Sequence[float]) -> list[float]:
    """Return joint angles [rad] as the controller takes them: a list of floats [deg]."""
    return [math.degrees(float(v)) for v in q_rad]


def rad(q_deg: Sequence[float]) -> list[float]:
    """Return joint angles the controller reports [deg] in radians (a list of floats)."""
    return [math.radians(float(v)) for v in q_deg]


def servoj_args(form: str, joints_deg: list[float], period: float, command_id: int) -> tuple:
    """Return the ``ServoJ`` arguments of wire form ``form`` (see :data:`SERVOJ_FORMS`).

    Args:
        form: ``"8"``, ``"7"`` or ``"6"``.
        joints_deg: the six joint targets [deg].
        period: ``cmdT``, the command period [s].
        command_id: the command's number (form ``"8"`` only).

    ``acc``, ``vel``, ``filterT`` and ``gain`` are sent as 0, as the vendor documents them
    ("not open yet"); the external axes as zeros.
    """
    axes = [0.0] * AXIS_COUNT
    tail = (0.0, 0.0, float(period), 0.0, 0.0)
    if form == "8":
        return (joints_deg, axes, *tail, int(command_id))
    if form == "7":
        return (joints_deg, axes, *tail)
    if form == "6":
        return (joints_deg, *tail)
    raise ValueError(f"ServoJ form {form!r}: expected one of {', '.join(SERVOJ_FORMS)}")


def servoj_joints(params: Sequence) -> tuple[list[float], float] | int:
    """Return ``(joints [deg], cmdT [s])`` of received ``ServoJ`` arguments, or an error code.

    The inverse of :func:`servoj_args` for any of the three forms: 3 if the number of
    arguments matches none, 4 if a value has the wrong type or the joints are not six numbers.
    """
    n = len(params)
    shapes = {8: (True, 4), 7: (True, 4), 6: (False, 3)}
    if n not in shapes or not params:
        return 3
    with_axes, period_at = shapes[n]
    joints = params[0]
    if with_axes and not isinstance(params[1], list):
        return 4
    numbers = params[(2 if with_axes else 1) :]
    if n == 8:
        numbers = numbers[:-1]
        if not isinstance(params[-1], int) or isinstance(params[-1], bool):
            return 4
    if not isinstance(joints, list) or len(joints) != 6:
        return 4
    for value in (*joints, *numbers):
        if isinstance(value, bool) or not isinstance(value, int | float):
            return 4
        if not math.isfinite(value):
            return 4
    return [float(v) for v in joints], float(params[period_at])


def parse_robot_url(text: str) -> tuple[str, int]:
    """Return ``(host, port)`` of ``fr5://HOST[:PORT]`` (port 20003 if not given).

    Raises:
        ValueError: not such an address (the message says what is expected).
    """
    expected = f"{URL_SCHEME}://HOST[:PORT], e.g. {URL_SCHEME}://{DEFAULT_HOST}"
    prefix = f"{URL_SCHEME}://"
    if not isinstance(text, str) or not text.startswith(prefix):
        raise ValueError(f"expected {expected}")
    rest = text[len(prefix) :]
    host, _, port_text = rest.partition(":")
    if not _HOST.match(host):
        raise ValueError(f"the host {host!r} is not a host name or address: expected {expected}")
    if not port_text and rest.endswith(":"):
        raise ValueError(f"the port is empty: expected {expected}")
    port = DEFAULT_PORT
    if port_text:
        if not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
            raise ValueError(f"the port {port_text!r} is not a number in 1..65535")
        port = int(port_text)
    return host, port
