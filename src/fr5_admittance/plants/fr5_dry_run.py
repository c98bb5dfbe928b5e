"""A dry run on the FR5: connect, read, check everything a run needs, move nothing.

:func:`dry_run` takes a built run whose plant is the FR5 driver and asks the controller what a
run would ask it at start (``Fr5Plant.inspect``: the connection, every query the driver uses,
the safety-stop inputs, a fault, the soft limits against the IK's joint range, the arm at the
start pose), then checks what only the model can: the tool tip of the measured joints inside
the workspace box, and its distance from the first pose of the path. It sends no command (no
``ServoMoveStart``, no ``ServoJ``, no zeroing): the robot is left exactly as it was.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..planning import Phase
from .fr5 import Check, Fr5Plant
from .fr5_protocol import deg

__all__ = ["dry_run"]


def _workspace(p_tip: np.ndarray, supervisor) -> Check:
    settings = supervisor.settings
    inside = not settings.outside(p_tip)[0]
    where = f"tool tip {np.round(p_tip, 4).tolist()} m"
    box = f"{list(settings.workspace_min)} .. {list(settings.workspace_max)} m"
    if inside:
        return Check("workspace", True, f"{where} inside the workspace box {box}", "")
    return Check(
        "workspace",
        False,
        f"{where} outside the workspace box {box} (safety.workspace_*)",
        "robot_not_ready",
    )


def dry_run(loop: Any) -> dict[str, Any]:
    """Look at the robot of ``loop`` (a built run on ``Fr5Plant``); return the report.

    The report: ``dry_run`` (true), ``robot``, ``ready`` (every check passed), ``status``
    (the first failed check's, or ``completed``), ``checks`` (``[{name, ok, detail}]``),
    ``joints_deg`` and ``start_joints_deg``, ``wrench`` (the F/T reading [N, N m], before
    any zeroing), ``tip_m`` and ``first_pose_m`` (tool tip of the measured joints and the
    path's first point, base frame), ``tip_to_first_pose_mm``, ``soft_limits_deg``,
    ``sent`` (the calls sent, by method: queries only) and ``notes``.
    """
    import pinocchio as pin

    plant: Fr5Plant = loop.plant
    robot, q0 = loop.robot, loop.q0
    try:
        found = plant.inspect(q0)
        sent = plant.sent
    finally:
        plant.close()  # nothing was begun: this only disconnects
    checks = list(found.checks)
    first = loop.path.window(0, 1)
    report: dict[str, Any] = {
        "dry_run": True,
        "robot": f"fr5://{plant.host}:{plant.port}",
        "start_joints_deg": deg(q0),
        "first_pose_m": first.p_world[0].tolist(),
        "joints_deg": None,
        "wrench": None,
        "tip_m": None,
        "tip_to_first_pose_mm": None,
        "soft_limits_deg": None,
        "notes": [],
    }
    if found.soft_limits is not None:
        report["soft_limits_deg"] = np.degrees(found.soft_limits).tolist()
    if found.q is not None:
        data = robot.model.createData()
        frame = robot.frame_id(loop.tool_frame)
        pin.forwardKinematics(robot.model, data, found.q)
        pin.updateFramePlacement(robot.model, data, frame)
        tip = data.oMf[frame].translation.copy()
        if loop.supervisor is not None:
            checks.append(_workspace(tip, loop.supervisor))
        report.update(
            joints_deg=deg(found.q),
            wrench=[float(v) for v in found.wrench],
            tip_m=tip.tolist(),
            tip_to_first_pose_mm=1e3 * float(np.linalg.norm(tip - first.p_world[0])),
        )
    if plant.zero_sensor and int(first.phase[0]) != int(Phase.APPROACH):
        report["notes"].append(
            "the path starts on the part (path.approach_height = 0): the sensor would be "
            "zeroed in contact; give the path an approach height, or set fr5.zero_sensor=false "
            "and zero it by hand in the air"
        )
    failed = [check for check in checks if not check.ok]
    report.update(
        ready=not failed,
        status=failed[0].status if failed else "completed",
        checks=[{"name": c.name, "ok": c.ok, "detail": c.detail} for c in checks],
        sent=sent,
    )
    report["notes"].append(
        f"nothing was moved: {sum(sent.values())} queries sent, no command "
        f"(tolerance {math.degrees(plant.start_tolerance):.3g} deg at the start pose)"
    )
    return report
