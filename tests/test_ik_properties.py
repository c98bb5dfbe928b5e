"""Property test: random ticks toward random targets never break position or velocity limits."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fr5_admittance.ik import ConfigurationLimit, DiffIK, FrameTask, PostureTask, VelocityLimit
from fr5_admittance.robot import load_robot

DT = 0.008  # [s]
EXAMPLES = 20
TICKS = 50  # EXAMPLES * TICKS = 1000 ticks per solver
#: q + v dt may land one rounding step past a bound that v meets exactly [rad].
ROUNDING = 1e-12
ROBOT = load_robot("fr5")


@pytest.mark.parametrize("solver", ["osqp", "daqp"])
@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    seed=st.integers(0, 2**32 - 1),
    reach=st.floats(0.0, 1.5),  # target offset [m]: up to far beyond the FR5's reach
    scale=st.floats(0.1, 1.0),
)
def test_random_ticks_never_violate_limits(solver, seed, reach, scale):
    robot = ROBOT
    rng = np.random.default_rng(seed)
    limits = robot.limits
    q = robot.random_configuration(rng)
    task = FrameTask("tool_tip", 1.0, 1.0, gain=float(rng.uniform(0.1, 1.0)))
    posture = PostureTask(1e-3, robot.home)
    velocity = VelocityLimit(robot, scale=scale)
    ik = DiffIK(robot, [task, posture], [ConfigurationLimit(robot), velocity], DT, solver)
    for tick in range(TICKS):
        if tick % 10 == 0:
            robot.update(robot.random_configuration(rng))
            T = robot.frame_pose("tool_tip")
            offset = rng.normal(size=3)
            offset *= reach / max(np.linalg.norm(offset), 1e-9)
            task.set_target(pin.SE3(T.rotation, T.translation + offset))
        v = ik.step(q).v
        assert np.all(np.abs(v) <= velocity.velocity)
        q = q + v * DT
        assert np.all(q >= limits.lower - ROUNDING)
        assert np.all(q <= limits.upper + ROUNDING)
