"""One XML-RPC connection to the FR5 controller, every call bounded by a timeout.

Python's ``xmlrpc.client`` waits for ever by default, re-sends a request once when a kept-alive
connection was reset, and leaves the connection in an unknown state when a call is cut short by
Ctrl-C. None of that may happen to a servo stream: here every call has a timeout (connect,
send and receive), is sent exactly once, and a call that did not complete closes the
connection (the next call opens a fresh one). Small requests go out at once (``TCP_NODELAY``).

A call that fails ends the run through :class:`~fr5_admittance.plants.plant.PlantFault`: no
answer in time or a broken connection is ``connection_lost``; the controller refusing a call
(an XML-RPC fault, or a non-zero error code where one is checked) is ``robot_error``, or
``safety_stop`` for the safety-stop code.
"""

from __future__ import annotations

import http.client
import socket
import xmlrpc.client
from collections import Counter
from typing import Any
from xml.parsers.expat import ExpatError

from .fr5_protocol import RPC_PATH, SAFETY_STOP_CODE, meaning
from .plant import PlantFault

__all__ = ["Fr5Client", "refusal"]


class _Connection(http.client.HTTPConnection):
    """An HTTP connection that sends small requests at once (no Nagle delay)."""

    def connect(self) -> None:
        super().connect()
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)


class _Transport(xmlrpc.client.Transport):
    """Kept-alive HTTP/1.1 transport with a timeout on every socket operation, no re-send."""

    def __init__(self, timeout: float) -> None:
        super().__init__()
        self.timeout = timeout

    def make_connection(self, host):  # type: ignore[override]
        if self._connection and host == self._connection[0]:
            return self._connection[1]
        chost, self._extra_headers, _ = self.get_host_info(host)
        self._connection = host, _Connection(chost, timeout=self.timeout)
        return self._connection[1]

    def request(self, host, handler, request_body, verbose=False):  # type: ignore[override]
        # exactly once: the standard transport re-sends after a reset, which could run a
        # servo command twice
        return self.single_request(host, handler, request_body, verbose)


def refusal(method: str, code: int) -> PlantFault:
    """Return the fault of the controller answering ``method`` with error ``code``."""
    status = "safety_stop" if code == SAFETY_STOP_CODE else "robot_error"
    reason = f"the controller answered {method} with error {code}: {meaning(code)}"
    return PlantFault(status, reason)


class Fr5Client:
    """Calls to the controller at ``http://host:port/RPC2`` (see the module doc).

    Args:
        host: the controller's address.
        port: its XML-RPC port.
        timeout: the longest wait for any socket operation of a call [s].

    Attributes:
        sent: calls sent so far, by method name.
    """

    def __init__(self, host: str, port: int, timeout: float) -> None:
        self.url = f"http://{host}:{port}{RPC_PATH}"
        self.timeout = float(timeout)
        self._transport = _Transport(self.timeout)
        self._proxy = xmlrpc.client.ServerProxy(self.url, transport=self._transport)
        self.sent: Counter[str] = Counter()

    def call(self, method: str, *args: Any) -> Any:
        """Call ``method`` once; return its answer (raises :class:`PlantFault`, see above)."""
        self.sent[method] += 1
        try:
            return getattr(self._proxy, method)(*args)
        except xmlrpc.client.Fault as fault:
            raise PlantFault(
                "robot_error",
                f"the controller refused {method}: {fault.faultString} (fault {fault.faultCode})",
            ) from None
        except TimeoutError:
            self.close()
            raise PlantFault(
                "connection_lost",
                f"no answer to {method} from {self.url} within {1e3 * self.timeout:g} ms "
                "(fr5.timeout)",
            ) from None
        except (OSError, http.client.HTTPException, xmlrpc.client.Error, ExpatError) as error:
            self.close()
            raise PlantFault(
                "connection_lost", f"{method} to {self.url} failed: {_describe(error)}"
            ) from None
        except BaseException:  # Ctrl-C mid-call: the connection's state is unknown
            self.close()
            raise

    def command(self, method: str, *args: Any) -> int:
        """Call a command; return its error code (0 = success)."""
        answer = self.call(method, *args)
        if isinstance(answer, list) and answer:  # some firmware wraps the code in an array
            answer = answer[0]
        if isinstance(answer, bool) or not isinstance(answer, int):
            raise PlantFault(
                "robot_error", f"{method} answered {answer!r}: expected an integer error code"
            )
        return answer

    def query(self, method: str, *args: Any, values: int) -> list:
        """Call a query answering ``[code, v1, ...]``; return its ``values`` values.

        Raises:
            PlantFault: a non-zero code (``robot_error``, or ``safety_stop`` for 99), or an
                answer of another shape.
        """
        answer = self.call(method, *args)
        if isinstance(answer, int) and not isinstance(answer, bool) and answer != 0:
            raise refusal(method, answer)  # the SDK's queries answer a bare code on error
        if not isinstance(answer, list) or len(answer) < values + 1:
            raise PlantFault(
                "robot_error",
                f"{method} answered {answer!r}: expected [error code, {values} values]",
            )
        code = answer[0]
        if code != 0:
            raise refusal(method, code)
        return answer[1 : values + 1]

    def close(self) -> None:
        """Close the connection (the next call opens a fresh one)."""
        self._transport.close()


def _describe(error: BaseException) -> str:
    if isinstance(error, ConnectionRefusedError):
        return "connection refused (is the controller on, and is this its address?)"
    if isinstance(error, http.client.RemoteDisconnected | ConnectionResetError):
        return "the controller closed the connection"
    if isinstance(error, xmlrpc.client.ProtocolError):
        return f"HTTP {error.errcode} {error.errmsg}"
    if isinstance(error, ExpatError):
        return f"the answer is not XML-RPC ({error})"
    text = getattr(error, "strerror", None) or str(error) or type(error).__name__
    return text
