"""Any arm through the same loader: the tool on its flange, grippers locked, a settable home."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fr5_admittance.cli import main
from fr5_admittance.errors import ModelError
from fr5_admittance.ik import ConfigurationLimit, DiffIK, FrameTask, VelocityLimit
from fr5_admittance.robot import MOUNT_FRAMES, TESTED_ARMS, load_robot

SHORT = ['path.kind="line"', "path.length=0.04", "path.dwell=0.5", "sim.steady_window=0.3"]


def test_the_pandas_fingers_are_locked_out_of_the_model():
    panda = load_robot("panda")
    assert panda.nq == 7 and all("finger" not in n for n in panda.joint_names)
    assert set(panda.locked_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    sensor = panda.model.frames[panda.frame_id("ft_sensor")]
    assert sensor.parentFrame == panda.frame_id(MOUNT_FRAMES["panda"])


def test_the_ik_moves_arm_joints_only():
    panda = load_robot("panda")
    task = FrameTask("tool_tip", 1.0, (1.0, 1.0, 0.0))
    T = panda.frame_pose("tool_tip")
    T.translation = T.translation + np.array([0.02, -0.01, -0.03])
    task.set_target(T)
    ik = DiffIK(panda, [task], [ConfigurationLimit(panda), VelocityLimit(panda)], 0.01)
    q = panda.home.copy()
    for _ in range(300):
        q = q + ik.step().dq
        panda.update(q)
    assert q.shape == (7,)
    assert np.linalg.norm(task.error(panda)[:3]) < 1e-4


def test_home_is_checked_against_the_arm():
    assert np.allclose(load_robot("ur5", home=np.full(6, 0.1)).home, 0.1)
    with pytest.raises(ModelError, match="robot.home has 5 values"):
        load_robot("ur5", home=np.zeros(5))
    with pytest.raises(ModelError, match="outside its limits"):
        load_robot("fr5", home=np.full(6, 4.0))


@pytest.mark.parametrize("arm", [a for a in TESTED_ARMS if a != "fr5"])
def test_every_tested_arm_polishes_in_its_own_folder(arm, tmp_path, capsys):
    argv = ["polish", "--scenario", "fr5-experiment", "--json", "--out", str(tmp_path)]
    for value in [*SHORT, f'robot.name="{arm}"']:
        argv += ["--set", value]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "completed" and summary["robot"] == arm
    assert summary["min_joint_margin_rad"] > 0.0
    assert (tmp_path / f"fr5-experiment-{arm}-kinematic-TDAAC" / "log.npz").is_file()
