"""``fr5-admittance bench {ik,loop,mujoco}``: per-step timings against peers.

Each benchmark is one entry in :data:`BENCHMARKS`: a function adding its arguments and a
function running it and returning its JSON-ready rows. ``--json`` prints
``{"<name>": rows}``; otherwise a table. Adding ``loop`` means adding one entry.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from typing import Any, NamedTuple

__all__ = ["BENCHMARKS", "register"]


class Benchmark(NamedTuple):
    """One ``bench`` sub-command: its help, its arguments, its run and its table."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], list[dict[str, Any]]]
    table: Callable[[list[dict[str, Any]]], str]


def _ik_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ticks", type=int, help="timed IK steps per solver (default: ik.benchmark's, 2000)"
    )
    parser.add_argument(
        "--solver",
        dest="solvers",
        action="append",
        help="backend to time (repeatable; default: every installed one)",
    )


def _ik_run(args: argparse.Namespace) -> list[dict[str, Any]]:
    from ..ik.benchmark import DEFAULT_TICKS, PINK_INSTALL_HINT, _pink_available, run_ik_benchmark

    if not _pink_available():
        print(PINK_INSTALL_HINT + "; timing ours only", file=sys.stderr)
    ticks = DEFAULT_TICKS if args.ticks is None else args.ticks
    return run_ik_benchmark(ticks=ticks, solvers=args.solvers)


def _ik_table(rows: list[dict[str, Any]]) -> str:
    from ..ik.benchmark import format_table

    return format_table(rows)


def _loop_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ticks", type=int, help="timed ticks per round and solver (default: 1000)"
    )
    parser.add_argument(
        "--rounds",
        type=int,
        help="rounds per solver, interleaved; the quietest round's median is reported (default: 5)",
    )
    parser.add_argument(
        "--solver",
        dest="solvers",
        action="append",
        help="backend to time (repeatable; default: every installed one)",
    )


def _loop_run(args: argparse.Namespace) -> list[dict[str, Any]]:
    from ..sim.benchmark import DEFAULT_ROUNDS, DEFAULT_TICKS, run_loop_benchmark

    ticks = DEFAULT_TICKS if args.ticks is None else args.ticks
    rounds = DEFAULT_ROUNDS if args.rounds is None else args.rounds
    return run_loop_benchmark(ticks=ticks, solvers=args.solvers, rounds=rounds)


def _loop_table(rows: list[dict[str, Any]]) -> str:
    from ..sim.benchmark import format_table

    return format_table(rows)


def _mujoco_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ticks", type=int, help="timed polishing ticks per round and plant (default: 1000)"
    )
    parser.add_argument("--rounds", type=int, help="rounds per plant, interleaved (default: 5)")
    parser.add_argument(
        "--control-period",
        type=float,
        metavar="S",
        help="the stack's tick [s], whole 1 ms physics steps up to 0.02 (default: 0.001; "
        "the FR5's ServoJ period: 0.008)",
    )


def _mujoco_run(args: argparse.Namespace) -> list[dict[str, Any]]:
    from ..sim.benchmark import (
        DEFAULT_ROUNDS,
        DEFAULT_TICKS,
        PLANT_BENCH_DT,
        run_plant_benchmark,
    )

    ticks = DEFAULT_TICKS if args.ticks is None else args.ticks
    rounds = DEFAULT_ROUNDS if args.rounds is None else args.rounds
    period = PLANT_BENCH_DT if args.control_period is None else args.control_period
    return run_plant_benchmark(ticks=ticks, rounds=rounds, control_period=period)


def _mujoco_table(rows: list[dict[str, Any]]) -> str:
    from ..sim.benchmark import format_plant_table

    return format_plant_table(rows)


BENCHMARKS: dict[str, Benchmark] = {
    "ik": Benchmark(
        "one IK step on the FR5 (6-D tool task, joint limits) per solver, next to pink",
        _ik_arguments,
        _ik_run,
        _ik_table,
    ),
    "loop": Benchmark(
        "one whole polishing-loop tick on the FR5 per solver",
        _loop_arguments,
        _loop_run,
        _loop_table,
    ),
    "mujoco": Benchmark(
        "a polishing run on the MuJoCo plant (1 kHz physics, the stack at 1 kHz or "
        "--control-period): real-time factor, physics vs stack, next to the kinematic plant",
        _mujoco_arguments,
        _mujoco_run,
        _mujoco_table,
    ),
}


def _run(args: argparse.Namespace) -> int:
    benchmark = BENCHMARKS[args.benchmark]
    rows = benchmark.run(args)
    if args.json:
        print(json.dumps({args.benchmark: rows}, indent=2))
    else:
        print(benchmark.table(rows))
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bench`` sub-command and one sub-sub-command per benchmark."""
    parser = subparsers.add_parser("bench", help="per-step timings against peers")
    benches = parser.add_subparsers(
        dest="benchmark", metavar="BENCHMARK", parser_class=type(parser)
    )
    benches.required = True
    for name, benchmark in BENCHMARKS.items():
        sub = benches.add_parser(name, help=benchmark.help, description=benchmark.help)
        sub.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        benchmark.add_arguments(sub)
        sub.set_defaults(func=_run)
