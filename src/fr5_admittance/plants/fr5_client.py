"""One XML-RPC connection to the FR5 controller, every call bounded by a timeout.

Python's ``xmlrpc.client`` waits for ever by default, re-sends a request once when a kept-alive
connection was reset, and leaves the connection in an unknown state when a call is cut short by
Ctrl-C. None of that may happen to a servo stream: here every call has a timeout (connect,
send and receive), is sent exactly once, and a call that did not complete closes the
connection (the next call opens a fresh one). Requests go out in one packet (``TCP_NODELAY``)
on a kept-alive HTTP/1.1 connection of our own; the XML-RPC on it is the standard library's.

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


#: Longest status or header line read from the controller [bytes].
MAX_LINE = 8192
#: Most header lines read from one answer.
MAX_HEADERS = 100


class _Transport(xmlrpc.client.Transport):
    """XML-RPC over one kept-alive HTTP/1.1 socket (see the module doc).

    One ``sendall`` per request (header and body together, ``TCP_NODELAY``), a timeout on
    every socket operation, the answer read by its ``Content-Length`` (or chunked), and no
    re-send. ``http.client``'s general machinery (two sends per request, e-mail header
    parsing) costs about 0.5 ms of CPU per call on the 2-core test machine, a twentieth of
    the FR5's 8 ms period for each of the four calls of a tick; this costs a fraction of that.
    The XML-RPC itself (marshalling, parsing) is the standard library's.
    """

    def __init__(self, address: tuple[str, int], timeout: float) -> None:
        super().__init__()
        self.address, self.timeout = address, timeout
        self._sock: socket.socket | None = None
        self._file = None

    def _open(self):
        if self._sock is None:
            sock = socket.create_connection(self.address, timeout=self.timeout)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._sock, self._file = sock, sock.makefile("rb")
        return self._sock, self._file

    def request(self, host, handler, request_body, verbose=False):  # type: ignore[override]
        # exactly once: the standard transport re-sends after a reset, which could run a
        # servo command twice
        return self.single_request(host, handler, request_body, verbose)

    def single_request(self, host, handler, request_body, verbose=False):  # type: ignore[override]
        sock, answer = self._open()
        head = (
            f"POST {handler} HTTP/1.1\r\nHost: {host}\r\nUser-Agent: fr5-admittance\r\n"
            f"Content-Type: text/xml\r\nContent-Length: {len(request_body)}\r\n\r\n"
        )
        sock.sendall(head.encode("ascii") + request_body)
        status, reason, headers = _read_head(answer)
        body = _read_body(answer, headers)
        if status != 200:
            self.close()
            raise xmlrpc.client.ProtocolError(host + handler, status, reason, headers)
        if headers.get("connection", "").lower() == "close":
            self.close()
        parser, unmarshaller = self.getparser()
        parser.feed(body)
        parser.close()
        return unmarshaller.close()

    def close(self) -> None:
        """Close the socket (the next call opens a new one)."""
        sock, answer = self._sock, self._file
        self._sock = self._file = None
        for thing in (answer, sock):
            if thing is not None:
                try:
                    thing.close()
                except OSError:
                    pass


def _read_head(answer) -> tuple[int, str, dict[str, str]]:
    """Read an HTTP status line and its headers; return ``(status, reason, headers)``."""
    line = answer.readline(MAX_LINE)
    if not line:
        raise http.client.RemoteDisconnected("the controller closed the connection")
    parts = line.decode("latin-1").rstrip("\r\n").split(None, 2)
    if len(parts) < 2 or not parts[0].startswith("HTTP/") or not parts[1].isdigit():
        raise http.client.BadStatusLine(line)
    headers: dict[str, str] = {}
    for _ in range(MAX_HEADERS):
        line = answer.readline(MAX_LINE)
        if line in (b"\r\n", b"\n"):
            return int(parts[1]), parts[2] if len(parts) > 2 else "", headers
        if not line:
            raise http.client.RemoteDisconnected("the controller closed the connection")
        name, _, value = line.decode("latin-1").partition(":")
        headers[name.strip().lower()] = value.strip()
    raise http.client.HTTPException(f"more than {MAX_HEADERS} header lines")


def _read_exactly(answer, size: int) -> bytes:
    data = answer.read(size)
    if len(data) != size:
        raise http.client.IncompleteRead(data, size - len(data))
    return data


def _read_body(answer, headers: dict[str, str]) -> bytes:
    """Read an answer's body: ``Content-Length`` bytes, or the chunks of a chunked one."""
    if headers.get("transfer-encoding", "").lower() == "chunked":
        chunks = []
        while True:
            size = int(answer.readline(MAX_LINE).split(b";")[0].strip() or b"0", 16)
            if size == 0:
                while answer.readline(MAX_LINE) not in (b"\r\n", b"\n", b""):
                    pass  # trailers
                return b"".join(chunks)
            chunks.append(_read_exactly(answer, size))
            answer.readline(MAX_LINE)
    length = headers.get("content-length")
    if length is None or not length.isdigit():
        raise http.client.HTTPException("an answer without Content-Length")
    return _read_exactly(answer, int(length))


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
        self._transport = _Transport((host, int(port)), self.timeout)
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
