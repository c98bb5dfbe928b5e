"""Time one IK step on the FR5 against pink, same task, limits and QP backend, same run.

The scenario: a 6-D :class:`FrameTask` on ``tool_tip`` tracks a target circling the home tool
pose (radius :data:`CIRCLE_RADIUS`, period :data:`CIRCLE_PERIOD`) under joint position and
velocity limits, at the FR5's 8 ms period. Ours (:class:`DiffIK`, persistent backend) and
pink (``pink.solve_ik`` on a ``pink.Configuration`` over the same Pinocchio model and data)
each run the closed loop ``q += v dt`` on the same target sequence, alternating in blocks of
:data:`BLOCK_TICKS` ticks so that load on the machine hits both alike. A timed step includes
the kinematics update (FK + Jacobians) and the solve.
Both get the same backend settings (ours from :data:`SOLVER_SETTINGS`).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence

import numpy as np
import pinocchio as pin
import qpsolvers
from qpsolvers.warnings import SparseConversionWarning

from .._checks import positive
from ..errors import InvalidParameter
from ..robot import RobotModel, load_fr5
from .limits import ConfigurationLimit, VelocityLimit
from .settings import SOLVER_SETTINGS
from .solver import DiffIK
from .tasks import FrameTask

__all__ = ["BENCHMARK_SOLVERS", "PINK_INSTALL_HINT", "format_table", "run_ik_benchmark"]

#: Backends timed by default, when installed (both sides can use each of them).
BENCHMARK_SOLVERS = ("osqp", "proxqp", "daqp", "quadprog")
PINK_INSTALL_HINT = "pink is not installed: `pip install -e .[peers]` adds it"
DEFAULT_TICKS = 2000
WARMUP_TICKS = 50
#: Ours and pink alternate in blocks of this many ticks: each runs with warm caches, as a
#: control loop would, while slow changes in machine load hit both alike.
BLOCK_TICKS = 100
DT = 0.008  # FR5 ServoJ period [s]
CIRCLE_RADIUS = 0.05  # [m]
CIRCLE_PERIOD = 2.0  # [s]
TASK_GAIN = 0.5
LM_DAMPING = 1.0
DAMPING = 1e-6  # constant damping on both sides
POSITION_GAIN = 0.5  # configuration-limit gain, pink's default


def _target(T_home: pin.SE3, t: float) -> pin.SE3:
    """Return the target at time ``t`` [s]: the home tool pose moved along a circle."""
    phase = 2.0 * np.pi * t / CIRCLE_PERIOD
    offset = CIRCLE_RADIUS * np.array([np.cos(phase) - 1.0, np.sin(phase), 0.0])
    return pin.SE3(T_home.rotation, T_home.translation + offset)


def _percentiles(samples: list[float]) -> tuple[float, float]:
    micro = 1e6 * np.asarray(samples[WARMUP_TICKS:])
    return float(np.median(micro)), float(np.percentile(micro, 99))


class _Pink:
    """pink's side of the comparison: same model and data, same task and limits."""

    def __init__(self, robot: RobotModel, solver: str) -> None:
        import pink
        from pink.limits import ConfigurationLimit as PinkConfigurationLimit
        from pink.limits import VelocityLimit as PinkVelocityLimit

        self.pink = pink
        self.robot = robot
        self.solver = solver
        self.configuration = pink.Configuration(robot.model, robot.data, robot.home, False)
        self.task = pink.FrameTask("tool_tip", 1.0, 1.0, lm_damping=LM_DAMPING, gain=TASK_GAIN)
        self.limits = [
            PinkConfigurationLimit(robot.model, POSITION_GAIN),
            PinkVelocityLimit(robot.model),
        ]
        self.settings = SOLVER_SETTINGS.get(solver, {})

    def step(self, q: np.ndarray, T_world_target: pin.SE3) -> np.ndarray:
        self.configuration.update(q)
        self.task.set_target(T_world_target)
        return self.pink.solve_ik(
            self.configuration,
            [self.task],
            DT,
            self.solver,
            damping=DAMPING,
            limits=self.limits,
            **self.settings,
        )


def _pink_available() -> bool:
    try:
        import pink  # noqa: F401
    except ImportError:
        return False
    return True


def run_ik_benchmark(
    ticks: int = DEFAULT_TICKS,
    solvers: Sequence[str] | None = None,
    robot: RobotModel | None = None,
) -> list[dict]:
    """Time one IK step, ours next to pink's, for each solver; return one row per solver.

    Args:
        ticks: timed ticks per solver (after :data:`WARMUP_TICKS` untimed ones), >= 1.
        solvers: backend names; the installed ones of :data:`BENCHMARK_SOLVERS` when ``None``.
        robot: the model to use (default: the FR5 with its tool).

    Returns:
        Rows ``{"solver", "ours_median_us", "ours_p99_us", "pink_median_us", "pink_p99_us",
        "speedup_vs_pink"}``; the pink fields are ``None`` when pink is not installed.
    """
    ticks = int(positive("ticks", ticks))
    if solvers is None:
        solvers = [s for s in BENCHMARK_SOLVERS if s in qpsolvers.available_solvers]
    for name in solvers:
        if name not in qpsolvers.available_solvers:
            raise InvalidParameter(
                "solver", name, "an installed backend: " + ", ".join(qpsolvers.available_solvers)
            )
    robot = robot if robot is not None else load_fr5(geometry=False)
    with_pink = _pink_available()
    with warnings.catch_warnings():
        # qpsolvers warns that pink's dense matrices get converted for OSQP: known, not news.
        warnings.simplefilter("ignore", SparseConversionWarning)
        return [_time_solver(robot, solver, ticks, with_pink) for solver in solvers]


def _time_solver(robot: RobotModel, solver: str, ticks: int, with_pink: bool) -> dict:
    robot.update(robot.home)
    T_home = robot.frame_pose("tool_tip")
    task = FrameTask("tool_tip", 1.0, 1.0, gain=TASK_GAIN, lm_damping=LM_DAMPING, damping=DAMPING)
    limits = [ConfigurationLimit(robot, gain=POSITION_GAIN), VelocityLimit(robot)]
    ik = DiffIK(robot, [task], limits, DT, solver=solver)
    peer = _Pink(robot, solver) if with_pink else None
    q_ours = robot.home.copy()
    q_pink = robot.home.copy()
    ours: list[float] = []
    theirs: list[float] = []
    clock = time.perf_counter
    total = WARMUP_TICKS + ticks
    for block_start in range(0, total, BLOCK_TICKS):
        block = range(block_start, min(block_start + BLOCK_TICKS, total))
        for tick in block:
            task.set_target(_target(T_home, tick * DT))
            start = clock()
            robot.update(q_ours)
            v = ik.step().v
            ours.append(clock() - start)
            q_ours = q_ours + v * DT
        if peer is None:
            continue
        for tick in block:
            T_target = _target(T_home, tick * DT)
            start = clock()
            v_pink = peer.step(q_pink, T_target)
            theirs.append(clock() - start)
            q_pink = q_pink + v_pink * DT
    ours_median, ours_p99 = _percentiles(ours)
    row = {
        "solver": solver,
        "ours_median_us": ours_median,
        "ours_p99_us": ours_p99,
        "pink_median_us": None,
        "pink_p99_us": None,
        "speedup_vs_pink": None,
    }
    if peer is not None:
        pink_median, pink_p99 = _percentiles(theirs)
        row.update(
            pink_median_us=pink_median,
            pink_p99_us=pink_p99,
            speedup_vs_pink=pink_median / ours_median,
        )
    return row


def format_table(rows: list[dict]) -> str:
    """Return the rows as a text table (per-step times in microseconds)."""
    names = ("ours med", "ours p99", "pink med", "pink p99")
    header = f"{'solver':<10} " + " ".join(f"{n:>9}" for n in names) + f" {'speedup':>8}"
    lines = [header, "-" * len(header)]

    def cell(value: float | None, width: int, fmt: str) -> str:
        return f"{'-':>{width}}" if value is None else f"{value:>{width}{fmt}}"

    for row in rows:
        lines.append(
            f"{row['solver']:<10} "
            + " ".join(
                cell(row[key], 9, ".1f")
                for key in ("ours_median_us", "ours_p99_us", "pink_median_us", "pink_p99_us")
            )
            + " "
            + cell(row["speedup_vs_pink"], 7, ".1f")
            + ("x" if row["speedup_vs_pink"] is not None else "")
        )
    lines.append("times per IK step [us] (FK + Jacobians + QP), FR5 tool_tip 6-D task")
    return "\n".join(lines)
