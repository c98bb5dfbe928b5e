"""The controller stack is plant-blind: it runs unchanged on a plant written here."""

from __future__ import annotations

import ast
import gc
from pathlib import Path

import numpy as np
import pinocchio as pin

from fr5_admittance.plants import Observation, Plant, Truth
from fr5_admittance.runner import Runner
from fr5_admittance.runs import load_scenario
from fr5_admittance.sim.scenario import build
from fr5_admittance.stack.record import STACK_CHANNELS, StackRecord

STACK = Path(__file__).resolve().parents[1] / "src" / "fr5_admittance" / "stack"
#: A short paper-plane pass: the real part is the planned plane, the tool vertical.
SHORT = {"path.length": 0.02, "sim.steady_window": 0.1}


class ScriptedSpring:
    """A 1-D spring of the paper's stiffness under a vertical tool, written for this test.

    Its own FK of the commanded joints (an ideal servo), the force along world z, read by a
    perfect sensor in the tool frame (z down): the wrench is ``(0, 0, -F, 0, 0, 0)``.
    """

    def __init__(self, robot, dt: float, z_surface: float, stiffness) -> None:
        self.dt, self.z_surface, self.stiffness = dt, z_surface, stiffness
        self.model, self.data = robot.model, robot.model.createData()
        self.tool = robot.frame_id("tool_tip")
        self.truth: Truth | None = None

    def reset(self, q0: np.ndarray) -> Observation:
        self.k, self.q = 0, np.array(q0, dtype=float)
        return self._observe()

    def step(self, q_cmd: np.ndarray) -> Observation:
        self.k, self.q = self.k + 1, np.array(q_cmd, dtype=float)
        return self._observe()

    def _observe(self) -> Observation:
        t = self.k * self.dt
        pin.forwardKinematics(self.model, self.data, self.q)
        tip = pin.updateFramePlacement(self.model, self.data, self.tool).translation.tolist()
        depth = self.z_surface - tip[2]
        k = self.stiffness(t)
        force = k * depth if depth > 0.0 else 0.0
        self.truth = Truth((0.0, 0.0, force), force, force, k if depth > 0 else 0.0, tip)
        return Observation(t, self.q, np.array([0.0, 0.0, -force, 0.0, 0.0, 0.0]))

    def close(self) -> None:
        pass


def test_the_stack_gets_the_same_force_from_a_scripted_spring_as_from_the_kinematic_plant():
    config = load_scenario("paper-plane", "TD+AAC", SHORT)
    kinematic = build(config)
    kinematic.run()
    reference = kinematic.log.view()
    scripted = build(config)  # a fresh stack; its plant replaced by the one above
    plant = ScriptedSpring(
        scripted.robot, config["sim.dt"], config["workpiece.z"], scripted.plant.contact.stiffness
    )
    assert isinstance(plant, Plant)
    runner = Runner(scripted.stack, plant, config["sim.steady_window"])
    runner.run()
    log = runner.log.view()
    assert runner.log.meta["status"] == kinematic.log.meta["status"] == "completed"
    assert len(log["t"]) == len(reference["t"]) > 1000
    np.testing.assert_allclose(log["force_measured"], reference["force_measured"], atol=1e-9)
    np.testing.assert_allclose(log["q_cmd"], reference["q_cmd"], atol=1e-12)
    assert reference["force_measured"].max() > 0.9 * config["setpoint.force"]


def test_the_stack_package_imports_nothing_from_the_plants_or_the_world():
    for path in STACK.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                module = (node.module or "").split(".")
                assert "plants" not in module and "world" not in module, (path.name, node.module)
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    assert ".plants" not in alias.name and ".world" not in alias.name


def test_the_record_has_one_field_per_stack_channel():
    assert StackRecord._fields == tuple(STACK_CHANNELS)


def test_the_targets_read_each_tick_are_the_whole_paths_across_refills(monkeypatch):
    # the first window planned at reset, short ones after it (a refill's stall stays a
    # fraction of a period), the points and normals as tuples (out of the collector's passes)
    from fr5_admittance.stack import targets as module

    monkeypatch.setattr(module, "FIRST_TICKS", 700)  # fr5-experiment's path in four windows
    path = build(load_scenario("fr5-experiment")).stack.path
    ticks = len(path)
    assert ticks > 700 + 2 * module.TARGET_TICKS
    whole = path.window(0, ticks)
    targets = module.PathTargets(path, 10.0)
    assert len(targets.p_world) == 701
    refills = 0
    for k in range(ticks):
        if k == targets.next_refill:
            targets.refill(k)
            refills += 1
            assert len(targets.p_world) <= module.TARGET_TICKS + 1
        i = k - targets.base
        assert type(targets.p_world[i]) is tuple and type(targets.n_out[i]) is tuple
        assert targets.p_world[i] == tuple(whole.p_world[k].tolist())
        assert targets.n_out[i] == tuple((-whole.R_world_tool[k][:, 2]).tolist())
        np.testing.assert_array_equal(targets.R_world_tool[i], whole.R_world_tool[k])
        assert targets.phase[i] == int(whole.phase[k])
    assert refills == 3


def _frozen_during_a_run() -> list[int]:
    loop = build(load_scenario("fr5-experiment", overrides=SHORT))
    seen = []
    loop.run(on_tick=lambda k, log: seen.append(gc.get_freeze_count()) if k in (0, 50) else None)
    return seen


def test_a_run_keeps_the_set_ups_objects_out_of_the_collectors_passes_and_lets_them_go():
    assert gc.get_freeze_count() == 0
    seen = _frozen_during_a_run()
    # the pinocchio model, the path, the stack: tens of thousands of objects, none visited
    assert len(seen) == 2 and min(seen) > 10_000
    assert gc.get_freeze_count() == 0  # back in the collector's care afterwards
    gc.freeze()  # a caller's own freeze is the caller's: the run leaves it as it was
    try:
        _frozen_during_a_run()
        assert gc.get_freeze_count() > 10_000  # still frozen (less what died meanwhile)
    finally:
        gc.unfreeze()
