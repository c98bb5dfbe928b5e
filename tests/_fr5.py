"""Shared by the FR5 driver tests: a short run, emulators (in a thread or a process), polish.

Everything goes over a real socket on 127.0.0.1: the emulator is the package's own XML-RPC
server, in a thread of the test process or as ``fr5-admittance emulate`` in its own process.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from functools import lru_cache

from fr5_admittance.cli import main
from fr5_admittance.emulator import EmulatedScenario, parse_fault, running
from fr5_admittance.runs import load_scenario

#: A short fr5-experiment run: 0.5 s dwell, one 40 mm pass (384 ticks, about 3 s at 8 ms).
SHORT = ('path.kind="line"', "path.length=0.04", "path.dwell=0.5", "sim.steady_window=0.3")
#: What a test's polish writes: the log and the summary, not the figures nor the CSV.
LEAN = ("log.plots=false", "log.csv=false")
#: An emulator in a thread shares the test process's interpreter lock with the run: a watchdog
#: and a timeout that tolerate that, for the tests whose subject is not the timing.
PATIENT = ("realtime.max_lateness=1.0", "fr5.timeout=2.0")
#: Wait at most this long for a process to start listening, or to end [s].
PROCESS_TIMEOUT = 120.0


@lru_cache(maxsize=4)
def scenario(*sets: str) -> EmulatedScenario:
    """The emulated short run (built once per settings)."""
    return EmulatedScenario(load_scenario("fr5-experiment", overrides=[*SHORT, *sets]))


@contextlib.contextmanager
def emulated(faults=(), q_start=None, sets=(), **options) -> Iterator:
    """Serve a fresh emulated FR5 in a thread; yield ``(emulator, server)``."""
    emulator = scenario(*sets).emulator(q_start, [parse_fault(f) for f in faults])
    with running(emulator, port=0, **options) as server:
        yield emulator, server


def polish_argv(port: int, out, *sets: str, extra=()) -> list[str]:
    """``polish --robot fr5://127.0.0.1:PORT`` of the short run, with ``sets``."""
    argv = ["polish", "--scenario", "fr5-experiment", "--robot", f"fr5://127.0.0.1:{port}"]
    argv += ["--json", "--out", str(out), *extra]
    for value in (*SHORT, *LEAN, *sets):
        argv += ["--set", value]
    return argv


def polish(port: int, out, capsys, *sets: str, extra=()) -> tuple[int, dict, str]:
    """Run polish in this process; return ``(exit code, JSON summary or report, stderr)``."""
    code = main(polish_argv(port, out, *sets, extra=extra))
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


class EmulateProcess:
    """``fr5-admittance emulate --port 0 --json`` of the short run (or the whole one), in its
    own process."""

    def __init__(self, *args: str, sets=(), short: bool = True, wait: bool = True) -> None:
        argv = [sys.executable, "-m", "fr5_admittance", "emulate", "--port", "0", "--json"]
        for value in (*(SHORT if short else ()), *sets):
            argv += ["--set", value]
        self.process = subprocess.Popen(
            [*argv, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.listening: dict = {}
        self.port = 0
        if wait:
            self.wait()

    def wait(self) -> EmulateProcess:
        """Wait until it listens (``wait=False``: the test does other work while it starts)."""
        line = self.process.stdout.readline()
        if not line:
            raise RuntimeError("emulate ended before listening: " + self.process.stderr.read())
        self.listening = json.loads(line)
        self.port = self.listening["port"]
        return self

    def stop(self, ends_by_itself: bool = False) -> dict:
        """Stop it (SIGTERM, as Ctrl-C) if still running; return its final stats.

        ``ends_by_itself``: it is ending on its own (a disconnect fault): wait for that, as a
        SIGTERM sent while it is past its handler would kill it.
        """
        if not ends_by_itself and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
        out, err = self.process.communicate(timeout=PROCESS_TIMEOUT)
        assert self.process.returncode == 0, err
        return json.loads(out.strip().splitlines()[-1])["stats"]

    def __enter__(self) -> EmulateProcess:
        return self

    def __exit__(self, *exc) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()


def with_default_sigint() -> None:
    """In a child: take SIGINT as a user's shell would (a background test runner ignores it)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    os.setpgrp()
