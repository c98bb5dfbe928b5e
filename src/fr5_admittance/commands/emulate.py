"""``fr5-admittance emulate``: an FR5 controller on this machine, for the driver to talk to.

Serves the FR5 controller's XML-RPC interface (``http://HOST:PORT/RPC2``) over a simulated
plant of a scenario (``--scenario``, ``--set``, ``--plant``: ``kinematic``, or ``mujoco``, whose
sensor reads the tool's weight as a real one does): the arm stands at the run's start pose,
each ``ServoJ`` steps it one period, and the joints and F/T reading it answers are the
plant's. Run ``polish --robot fr5://HOST:PORT`` with the same scenario and settings against it.

Latency, jitter and lost calls are injected with ``--latency-ms``, ``--jitter-ms`` and
``--drop``; faults at a time of the run with ``--fault KIND@T`` (repeatable): ``safety_stop``,
``error14``, ``disconnect``, ``hang``, ``spike`` (an answer ``--spike-ms`` late). It binds to
127.0.0.1 (this machine only) unless ``--host`` says otherwise, and says where it listens on
the first line of stdout; ``--port 0`` picks a free port. It stops on Ctrl-C or SIGTERM (exit
0), or after a ``disconnect`` fault, and then prints what the driver did: calls by method,
ServoJ carried out and refused, events, faults fired (``--json``: one JSON object per line).
"""

from __future__ import annotations

import argparse
import errno
import json
import math
from typing import Any

from .._heap import set_up_frozen
from ..config import scenario_names
from ..errors import ConfigError, InvalidParameter

__all__ = ["DEFAULT_SCENARIO", "register"]

#: The scenario emulated when ``--scenario`` is not given (the FR5's own 8 ms experiment).
DEFAULT_SCENARIO = "fr5-experiment"
#: Largest latency, jitter and spike accepted [ms] (10 s: far beyond any timeout).
MAX_DELAY_MS = 10_000.0


def _delay(flag: str, value: float) -> float:
    if not math.isfinite(value) or not 0.0 <= value <= MAX_DELAY_MS:
        raise InvalidParameter(flag, value, f"a number of milliseconds in [0, {MAX_DELAY_MS:g}]")
    return 1e-3 * value


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """Check every option before anything is built; return the server's options."""
    from ..emulator.faults import parse_fault
    from ..plants.fr5 import _host

    _host("--host", args.host, "")
    if not 0 <= args.port <= 65535:
        raise InvalidParameter("--port", args.port, "a port number in [0, 65535] (0: a free one)")
    if not math.isfinite(args.drop) or not 0.0 <= args.drop <= 1.0:
        raise InvalidParameter("--drop", args.drop, "a probability in [0, 1]")
    if args.seed < 0:
        raise InvalidParameter("--seed", args.seed, "a whole number >= 0")
    if not 0 <= args.priority <= 99:
        raise InvalidParameter("--priority", args.priority, "a whole number in [0, 99]")
    from ..realtime import check_priority

    check_priority(args.priority, "--priority")
    faults = []
    for text in args.fault:
        try:
            faults.append(parse_fault(text))
        except ValueError as error:
            raise ConfigError(f"--fault {text!r}: {error}") from None
    return {
        "latency": _delay("--latency-ms", args.latency_ms),
        "jitter": _delay("--jitter-ms", args.jitter_ms),
        "spike": _delay("--spike-ms", args.spike_ms),
        "drop": args.drop,
        "seed": args.seed,
        "http": args.http,
        "faults": faults,
    }


def _start_joints(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InvalidParameter(
            "--start-joints", text, "joint angles in degrees, comma-separated"
        ) from None
    if not all(math.isfinite(v) for v in values):
        raise InvalidParameter("--start-joints", text, "finite joint angles in degrees")
    return [math.radians(v) for v in values]


def _emit(args: argparse.Namespace, record: dict[str, Any], text: str) -> None:
    print(json.dumps(record) if args.json else text, flush=True)


def _main(args: argparse.Namespace) -> int:
    from ..emulator.server import LOOPBACK
    from ..runs import load_scenario

    options = _options(args)
    faults = options.pop("faults")
    q_start = _start_joints(args.start_joints)
    config = load_scenario(args.scenario, None, tuple(args.set), args.plant)
    if config["plant.kind"] == "fr5":
        raise InvalidParameter("--plant", "fr5", "a simulated plant to emulate (e.g. 'kinematic')")
    from ..emulator.build import emulator_for
    from ..emulator.server import EmulatorServer

    emulator = emulator_for(config, q_start, faults, args.host)
    from ..realtime import real_time_priority

    real_time_priority(args.priority)  # before the server's threads start: they inherit it
    # what is built never becomes garbage: collections walk only the calls' objects
    with set_up_frozen():
        try:
            server = EmulatorServer(emulator, args.host, args.port, **options)
        except OSError as error:
            why = "already in use" if error.errno == errno.EADDRINUSE else error.strerror
            raise ConfigError(
                f"--host {args.host} --port {args.port}: cannot listen there: {why}"
            ) from None
        loopback = args.host == LOOPBACK or args.host.startswith("127.")
        where = "this machine only (loopback)" if loopback else "reachable from the network"
        try:  # from here on, Ctrl-C or SIGTERM stops it and it says what happened
            _emit(
                args,
                {
                    "listening": server.url,
                    "host": args.host,
                    "port": server.port,
                    "loopback": loopback,
                    "scenario": args.scenario,
                    "plant": config["plant.kind"],
                    "dt": config["sim.dt"],
                },
                f"emulate: FR5 controller emulator at {server.url} ({where}); plant "
                f"{config['plant.kind']}, scenario {args.scenario}; Ctrl-C stops it",
            )
            server.serve()
        except KeyboardInterrupt:
            pass
        finally:
            server.close()
        stats = emulator.stats()
        stats["dropped"] = server.dropped
        _emit(
            args,
            {"stats": stats},
            f"emulate: stopped; {stats['servoj']} ServoJ carried out, "
            f"{sum(stats['refused'].values())} refused; calls {stats['calls']}",
        )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``emulate`` sub-command."""
    from ..emulator.faults import FAULT_KINDS
    from ..emulator.server import LOOPBACK, SPIKE
    from ..plants.fr5_protocol import DEFAULT_PORT
    from ..plants.registry import PLANTS

    parser = subparsers.add_parser(
        "emulate",
        help="serve an emulated FR5 controller (XML-RPC) over a simulated plant",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--scenario",
        default=DEFAULT_SCENARIO,
        help="the scenario whose part and plant are emulated ("
        + ", ".join(scenario_names(arm=True))
        + f", or a .toml file; default {DEFAULT_SCENARIO})",
    )
    parser.add_argument(
        "--plant",
        metavar="KIND",
        help="the simulated plant: " + ", ".join(n for n in PLANTS.names() if n != "fr5"),
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a setting"
    )
    parser.add_argument("--host", default=LOOPBACK, help=f"address to bind (default {LOOPBACK})")
    parser.add_argument(
        "--port", type=int, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT}; 0: free)"
    )
    parser.add_argument("--latency-ms", type=float, default=0.0, help="delay of every answer")
    parser.add_argument("--jitter-ms", type=float, default=0.0, help="up to this much more")
    parser.add_argument("--drop", type=float, default=0.0, help="probability a call is lost")
    parser.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="KIND@T",
        help="inject a fault at run time T [s]: " + ", ".join(FAULT_KINDS),
    )
    parser.add_argument(
        "--spike-ms", type=float, default=1e3 * SPIKE, help="delay of a spike fault's answer"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the jitter and drops")
    parser.add_argument(
        "--priority",
        type=int,
        default=0,
        help="serve under the real-time scheduler (Linux SCHED_FIFO) at this priority, 1-99",
    )
    parser.add_argument(
        "--start-joints",
        metavar="DEG,...",
        help="joints the arm stands at [deg] (default: the scenario's start pose)",
    )
    parser.add_argument(
        "--http",
        choices=("lean", "stdlib"),
        default="lean",
        help="the HTTP request handler: our lean one (default) or the standard library's",
    )
    parser.add_argument("--json", action="store_true", help="one JSON object per line")
    parser.set_defaults(func=_main)
