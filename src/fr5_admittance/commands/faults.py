"""``fr5-admittance faults``: run the fault-injection matrix against the force controllers.

Each injected fault (a part higher or lower than planned, a hard spot, sensor spike, dropout
and drift, a servo delay, QP solver failures, a start next to or outside a joint limit) runs
on a short 8 ms FR5 scenario with each controller. Prints a table (or, with ``--json``,
``{"faults": [{fault, controller, peak_force_N, force_limit_N, limit_violations, status,
expected_status, recovery_time_s, passed}, ...]}``). Exit code 0 if every run passed, else 1.
"""

from __future__ import annotations

import argparse
import json

from ..control.registry import controller_kinds
from ..errors import ConfigError
from ..plants.registry import PLANTS

__all__ = ["register"]


def _main(args: argparse.Namespace) -> int:
    from ..sim.faults import FAULTS, MATRIX_CONTROLLERS, run_matrix

    names = [f.name for f in FAULTS]
    unknown = [name for name in args.fault or () if name not in names]
    if unknown:
        raise ConfigError(
            f"--fault {unknown[0]!r} is not a fault of the matrix: expected one of "
            + ", ".join(names)
        )
    kinds = controller_kinds()
    for kind in args.controller or ():
        if kind not in kinds:
            raise ConfigError(
                f"--controller {kind!r} is not a registered controller: expected one of "
                + ", ".join(kinds)
            )
    if args.plant is not None:
        PLANTS.get(args.plant)  # refuses an unknown plant by name
        if args.plant == "fr5":
            raise ConfigError(
                "--plant 'fr5' is the real arm: the fault matrix corrupts a simulated plant's "
                "sensor and servo; run it on a simulated plant (or inject faults with "
                "`fr5-admittance emulate --fault`)"
            )
    controllers = tuple(args.controller) if args.controller else MATRIX_CONTROLLERS
    faults = [f for f in FAULTS if not args.fault or f.name in args.fault]
    results = run_matrix(controllers, faults, plant=args.plant)
    if args.json:
        print(json.dumps({"faults": [r.as_dict() for r in results]}))
    else:
        for r in results:
            recovery = "-" if r.recovery_time_s is None else f"{r.recovery_time_s:.3f} s"
            print(
                f"{r.fault:30s} {r.controller:7s} peak {r.peak_force_N:7.2f} N "
                f"(limit {r.force_limit_N:g}) violations {r.limit_violations} "
                f"{r.status:20s} (expected {r.expected_status}) recovery {recovery:>9s} "
                f"{'ok' if r.passed else 'FAIL'}"
            )
    return 0 if all(r.passed for r in results) else 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``faults`` sub-command."""
    parser = subparsers.add_parser(
        "faults",
        help="run the fault-injection matrix on the simulated FR5",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--controller",
        action="append",
        metavar="KIND",
        help="controller(s) to test (default: AC, AAC, TD+AAC): " + ", ".join(controller_kinds()),
    )
    parser.add_argument(
        "--plant", metavar="KIND", help="the plant to run on: " + ", ".join(PLANTS.names())
    )
    parser.add_argument(
        "--fault",
        action="append",
        metavar="NAME",
        help="fault(s) to inject (default: all; the names are listed by --json's rows)",
    )
    parser.set_defaults(func=_main)
