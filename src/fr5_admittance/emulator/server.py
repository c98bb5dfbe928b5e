"""The emulator on the wire: an XML-RPC server at ``http://HOST:PORT/RPC2``.

:class:`EmulatorServer` is the standard library's XML-RPC server, threaded (one thread per
connection) and speaking HTTP/1.1 with kept-alive connections, in front of an
:class:`~.controller.EmulatedFr5`. Its requests are read by a lean handler of its own by
default (``http="stdlib"``: the standard library's handler); the XML-RPC is the standard
library's either way. It adds what a network and a controller do to calls:

- ``latency`` + a uniform ``jitter`` in ``[0, jitter]`` before every answer [s];
- ``drop``: each call is lost with this probability: carried out never, answered never (the
  connection is held, then closed);
- the network faults of the schedule: ``disconnect`` (connections closed, new ones refused),
  ``hang`` (nothing answered any more), ``spike`` (one answer ``spike`` seconds late).

Calls to ``emulator.*`` (the emulator's own counts) skip all of that. It binds to the
loopback address unless told otherwise; port 0 picks a free port (:attr:`EmulatorServer.port`).
"""

from __future__ import annotations

import contextlib
import random
import socket
import threading
import xmlrpc.client
from collections.abc import Iterator
from socketserver import StreamRequestHandler, ThreadingMixIn
from xmlrpc.server import SimpleXMLRPCRequestHandler, SimpleXMLRPCServer

from ..plants.fr5_protocol import RPC_PATH
from .controller import EmulatedFr5

__all__ = ["DROP_HOLD", "LOOPBACK", "EmulatorServer", "running"]

#: The address the emulator binds to by default: this machine only.
LOOPBACK = "127.0.0.1"
#: How long a dropped call's connection is held before it is closed [s].
DROP_HOLD = 2.0
#: Extra delay of a ``spike`` fault's answer [s] (20 ms: two and a half 8 ms periods).
SPIKE = 0.02
#: Poll interval of the serving loop [s] (how fast it sees a stop).
POLL = 0.05
#: What :meth:`EmulatorServer.answer` returns for a call that gets no answer.
NO_ANSWER = None


#: Longest request line or header line read [bytes], and most header lines.
MAX_LINE = 8192
MAX_HEADERS = 100


class _StdlibHandler(SimpleXMLRPCRequestHandler):
    """The standard library's XML-RPC request handler, each call through the server's gates.

    HTTP/1.1 with kept-alive connections; used with ``http="stdlib"`` (the driver is tested
    against it too, so it is not only ever tested against :class:`_LeanHandler`).
    """

    protocol_version = "HTTP/1.1"
    disable_nagle_algorithm = True
    rpc_paths = (RPC_PATH, "/")

    def setup(self) -> None:
        super().setup()
        self.server.track(self.connection, True)

    def finish(self) -> None:
        self.server.track(self.connection, False)
        super().finish()

    def do_POST(self) -> None:  # noqa: N802 (the standard library's name)
        if not self.is_rpc_path_valid():
            self.report_404()
            return
        try:
            length = int(self.headers["content-length"])
            data = self.decode_request_content(self.rfile.read(length))
            if data is None:  # the decoder answered already
                return
            params, method = xmlrpc.client.loads(data)
        except Exception:  # not an XML-RPC request: a bad request, not a fault
            self.send_response(400)
            self.send_header("Content-length", "0")
            self.end_headers()
            return
        response = self.server.answer(method, params)
        if response is NO_ANSWER:
            self.close_connection = True
            return
        self.send_response(200)
        self.send_header("Content-Type", "text/xml")
        self.send_header("Content-length", str(len(response)))
        self.end_headers()
        self.wfile.write(response)

    def log_message(self, format: str, *args) -> None:  # noqa: A002 (the stdlib's name)
        """Quiet: a controller does not log each call to stderr."""


class _LeanHandler(StreamRequestHandler):
    """HTTP/1.1 requests read by hand, each answer in one send (the default).

    The standard handler's header parsing costs about 0.4 ms of CPU per call on the 2-core
    test machine, as much as the driver's whole call; a real controller's server is not
    written in Python, so the emulator should not make each call cost that much more.
    """

    disable_nagle_algorithm = True

    def setup(self) -> None:
        super().setup()
        self.server.track(self.connection, True)

    def finish(self) -> None:
        self.server.track(self.connection, False)
        try:
            super().finish()
        except OSError:
            pass

    def handle(self) -> None:
        try:
            while self._one():
                pass
        except OSError:  # the client went away
            return

    def _one(self) -> bool:
        """Answer one request; return whether the connection stays open."""
        line = self.rfile.readline(MAX_LINE)
        if not line:
            return False
        parts = line.decode("latin-1").split()
        if len(parts) != 3 or parts[0] != "POST":
            self._send(400, b"")
            return False
        headers = {}
        for _ in range(MAX_HEADERS):
            line = self.rfile.readline(MAX_LINE)
            if line in (b"\r\n", b"\n", b""):
                break
            name, _, value = line.decode("latin-1").partition(":")
            headers[name.strip().lower()] = value.strip()
        length = headers.get("content-length", "")
        if parts[1] not in (RPC_PATH, "/") or not length.isdigit():
            self._send(404 if length.isdigit() else 411, b"")
            return False
        body = self.rfile.read(int(length))
        try:
            params, method = xmlrpc.client.loads(body)
        except Exception:  # not an XML-RPC request
            self._send(400, b"")
            return False
        response = self.server.answer(method, params)
        if response is NO_ANSWER:
            return False
        keep = parts[2] == "HTTP/1.1" and headers.get("connection", "").lower() != "close"
        self._send(200, response, keep)
        return keep

    def _send(self, status: int, body: bytes, keep: bool = False) -> None:
        reason = {200: "OK", 400: "Bad Request", 404: "Not Found", 411: "Length Required"}
        head = (
            f"HTTP/1.1 {status} {reason[status]}\r\nServer: fr5-admittance emulator\r\n"
            f"Content-Type: text/xml\r\nContent-Length: {len(body)}\r\n"
            f"{'' if keep else 'Connection: close' + chr(13) + chr(10)}\r\n"
        )
        self.connection.sendall(head.encode("ascii") + body)


_HANDLERS = {"lean": _LeanHandler, "stdlib": _StdlibHandler}


class EmulatorServer(ThreadingMixIn, SimpleXMLRPCServer):
    """The emulated controller's XML-RPC server (see the module doc).

    Args:
        emulator: the controller it answers for.
        host: the address to bind (:data:`LOOPBACK` by default).
        port: the port (0: a free one).
        latency: delay before every answer [s].
        jitter: up to this much more, uniform [s].
        drop: probability that a call is lost, in [0, 1].
        spike: extra delay of a ``spike`` fault's answer [s].
        seed: seed of the jitter and drop draws.
        http: ``"lean"`` (requests read by hand, one send per answer) or ``"stdlib"`` (the
            standard library's XML-RPC request handler).
    """

    daemon_threads = True
    allow_reuse_address = True

    def __init__(
        self,
        emulator: EmulatedFr5,
        host: str = LOOPBACK,
        port: int = 0,
        *,
        latency: float = 0.0,
        jitter: float = 0.0,
        drop: float = 0.0,
        spike: float = SPIKE,
        seed: int = 0,
        http: str = "lean",
    ) -> None:
        super().__init__((host, port), _HANDLERS[http], logRequests=False, allow_none=True)
        self.emulator = emulator
        self.latency, self.jitter, self.drop, self.spike = latency, jitter, drop, spike
        self._random = random.Random(seed)
        self._connections: set[socket.socket] = set()
        self._guard = threading.Lock()
        self._stopped = threading.Event()
        self.down = False  # disconnected: the listener is shut, connections closed
        self.hung = False
        self.dropped = 0
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """The port it listens on."""
        return self.server_address[1]

    @property
    def url(self) -> str:
        """``http://HOST:PORT/RPC2``."""
        return f"http://{self.server_address[0]}:{self.port}{RPC_PATH}"

    def track(self, connection: socket.socket, open_: bool) -> None:
        """Keep the set of open connections (a disconnect closes them all)."""
        with self._guard:
            (self._connections.add if open_ else self._connections.discard)(connection)

    # --- one call -------------------------------------------------------------------------

    def answer(self, method: str, params: tuple) -> bytes | None:
        """Return the marshalled answer to one call, or :data:`NO_ANSWER`."""
        if not method.startswith("emulator."):
            delay = self._gate()
            if delay is None:
                return NO_ANSWER
            if delay > 0.0:
                self._stopped.wait(delay)
        try:
            result = self.emulator.call(method, params)
            text = xmlrpc.client.dumps((result,), methodresponse=True, allow_none=True)
        except Exception as error:  # the controller's answer to a call it cannot take
            fault = xmlrpc.client.Fault(1, f"{type(error).__name__}: {error}")
            text = xmlrpc.client.dumps(fault, methodresponse=True)
        return text.encode("utf-8", "xmlcharrefreplace")

    def _gate(self) -> float | None:
        """Fire due faults; return this call's delay [s], or ``None``: it gets no answer."""
        fired = self.emulator.fire_due()
        if "disconnect" in fired:
            self.disconnect()
        if "hang" in fired:
            self.hung = True
        if self.down:
            return None
        if self.hung:
            self._stopped.wait()
            return None
        with self._guard:
            lost = self.drop > 0.0 and self._random.random() < self.drop
            extra = self._random.uniform(0.0, self.jitter) if self.jitter > 0.0 else 0.0
        if lost:
            self.dropped += 1
            self._stopped.wait(DROP_HOLD)
            return None
        return self.latency + extra + (self.spike if "spike" in fired else 0.0)

    # --- going away -----------------------------------------------------------------------

    def disconnect(self) -> None:
        """Go away: refuse new connections, reset the open ones (the serving loop ends)."""
        if self.down:
            return
        self.down = True
        with contextlib.suppress(OSError):
            self.socket.shutdown(socket.SHUT_RDWR)
        with self._guard:
            connections = list(self._connections)
        for connection in connections:
            with contextlib.suppress(OSError):
                connection.shutdown(socket.SHUT_RDWR)
        threading.Thread(target=self.shutdown, daemon=True).start()

    def serve(self) -> None:
        """Answer calls until :meth:`close` or a disconnect (blocks)."""
        try:
            self.serve_forever(POLL)
        finally:
            self._stopped.set()

    def start(self) -> EmulatorServer:
        """Serve in a background thread; return self."""
        self._thread = threading.Thread(target=self.serve, name="fr5-emulator", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop serving, release held calls, close every connection and the listener."""
        self._stopped.set()
        if self._thread is not None and self._thread.is_alive() and not self.down:
            self.shutdown()
        self.disconnect_quietly()
        self.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def disconnect_quietly(self) -> None:
        """Close every open connection (used on close)."""
        with self._guard:
            connections = list(self._connections)
        for connection in connections:
            with contextlib.suppress(OSError):
                connection.shutdown(socket.SHUT_RDWR)


@contextlib.contextmanager
def running(
    emulator: EmulatedFr5, host: str = LOOPBACK, port: int = 0, **options
) -> Iterator[EmulatorServer]:
    """Serve ``emulator`` in a background thread for the ``with`` block; yield the server.

    ``options`` are :class:`EmulatorServer`'s (latency, jitter, drop, spike, seed).
    """
    server = EmulatorServer(emulator, host, port, **options).start()
    try:
        yield server
    finally:
        server.close()
