"""QP differential IK on the FR5: drive the tool tip to a pose, never past a joint limit.

Each step solves one QP for the joint velocity (tool pose task, small posture task, joint
position and velocity limits as bounds) and integrates it over dt. A reachable pose converges to
micrometres; a pose that needs a joint past its (margin-shrunk) limit ends as close as the
limit allows, the joint exactly at it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from _common import SMOKE
from fr5_admittance.ik import ConfigurationLimit, DiffIK, FrameTask, PostureTask, VelocityLimit
from fr5_admittance.robot import load_robot

DT = 0.01  # [s] IK step
STEPS = 300 if SMOKE else 1500
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])  # tool z axis pointing down (world -z)


def reach(robot, target: pin.SE3, label: str, margin: float = 0.0) -> float:
    """Run the IK from home to ``target`` with ``margin`` [rad] off every joint limit.

    Returns:
        The smallest distance of a joint to its limit at the end [rad].
    """
    task = FrameTask("tool_tip", position_cost=1.0, orientation_cost=1.0)
    task.set_target(target)
    limits = [ConfigurationLimit(robot, margin), VelocityLimit(robot)]
    ik = DiffIK(robot, [task, PostureTask(1e-3, robot.home)], limits, DT)
    q = robot.home.copy()
    robot.update(q)
    for _ in range(STEPS):
        q = q + ik.step().dq
        robot.update(q)
    reached = robot.frame_pose("tool_tip")
    error_mm = 1e3 * np.linalg.norm(reached.translation - target.translation)
    margin = robot.limits.margin(q)
    print(f"{label}: target {np.round(target.translation, 3)} m")
    print(f"  reached {np.round(reached.translation, 4)} m, position error {error_mm:.4f} mm")
    joint = int(np.argmin(margin))
    print(f"  joints  {np.round(q, 3)} rad")
    print(f"  closest to a limit: joint {joint + 1}, {margin[joint]:.4f} rad from it")
    return float(margin.min())


def main() -> None:
    """Reach three tool poses from the home configuration."""
    robot = load_robot("fr5", tool=True)
    reach(robot, pin.SE3(TOOL_DOWN, np.array([0.45, -0.1, 0.25])), "a polishing pose")
    close_in = pin.SE3(TOOL_DOWN, np.array([0.1, -0.1, 0.1]))
    reach(robot, close_in, "close to the base (the elbow folds)")
    # the same pose with a 0.3 rad safety margin: the elbow stops at it, the pose is missed
    reach(robot, close_in, "close to the base, 0.3 rad margin", margin=0.3)


if __name__ == "__main__":
    main()
