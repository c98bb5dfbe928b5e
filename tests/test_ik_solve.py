"""Solving IK: convergence, singularities, recovery, failures and fallback, fast path."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers

from fr5_admittance.errors import InvalidParameter, NoSolutionFound
from fr5_admittance.ik import (
    AccelerationLimit,
    CartesianSpeedLimit,
    ConfigurationLimit,
    Constraint,
    DampingTask,
    DiffIK,
    FrameTask,
    Limit,
    Objective,
    PostureTask,
    Task,
    VelocityLimit,
    build_ik,
    solve_ik,
)
from fr5_admittance.ik.settings import SOLVER_SETTINGS
from fr5_admittance.robot import load_robot

DT = 0.008  # FR5 ServoJ period [s]
#: A well-conditioned UR5 configuration (its mid-range home, all zeros, is stretched).
UR5_START = np.array([0.0, -1.0, 1.5, -2.0, -1.57, 0.0])
TIGHT_OSQP = {"eps_abs": 1e-10, "eps_rel": 1e-10}
#: How closely two solutions of the same QP agree [rad/s]: exact active-set solvers to 1e-8;
#: OSQP (ADMM, eps 1e-7) to 1e-5; proxqp (augmented Lagrangian) stops on scaled residuals
#: and was seen 2e-5 off the active-set solution on a UR5 problem, hence 1e-4.
SOLUTION_TOLERANCE = {"daqp": 1e-8, "quadprog": 1e-8, "osqp": 1e-5, "proxqp": 1e-4}


@pytest.fixture(scope="module", params=["fr5", "ur5"])
def robot(request):
    return load_robot(request.param)


def start(robot):
    return robot.home.copy() if robot.name == "fr5" else UR5_START.copy()


def safety_limits(robot):
    return [ConfigurationLimit(robot, margin=0.01), VelocityLimit(robot)]


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_converges_to_reachable_target_with_decreasing_error(robot, solver):
    rng = np.random.default_rng(3)
    q = start(robot)
    robot.update(q + rng.uniform(-0.3, 0.3, robot.nv))
    task = FrameTask("tool_tip", 1.0, 1.0, gain=0.5)
    task.set_target_from_robot(robot)
    settings = TIGHT_OSQP if solver == "osqp" else {}
    ik = DiffIK(robot, [task], safety_limits(robot), DT, solver=solver, settings=settings)
    robot.update(q)
    errors = [np.linalg.norm(task.error(robot))]
    for _ in range(300):
        q = q + ik.step(q).dq
        robot.update(q)
        errors.append(np.linalg.norm(task.error(robot)))
        if errors[-1] < 1e-12:
            break
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0.0)
    e = task.error(robot)
    assert np.linalg.norm(e[:3]) < 1e-6  # [m]
    assert np.linalg.norm(e[3:]) < 1e-5  # [rad]


@pytest.mark.parametrize("solver", ["daqp", "osqp", "proxqp", "quadprog"])
def test_persistent_path_matches_qpsolvers_path(robot, solver):
    rng = np.random.default_rng(4)
    task = FrameTask("tool_tip", 1.0, [1.0, 1.0, 0.5], gain=0.5)
    posture = PostureTask(1e-2, start(robot))
    limits = safety_limits(robot)
    ik = DiffIK(robot, [task, posture], limits, DT, solver=solver)
    tolerance = SOLUTION_TOLERANCE[solver]
    for _ in range(10):
        robot.update(robot.random_configuration(rng, margin=0.05))
        task.set_target(robot.frame_pose("tool_tip") * pin.exp6(rng.normal(0.0, 0.2, 6)))
        fast = ik.step().v
        problem = build_ik(robot, [task, posture], limits, DT)
        np.testing.assert_array_equal(ik.problem().ub, problem.ub)
        np.testing.assert_allclose(ik.problem().P, problem.P, atol=1e-12)
        reference = solve_ik(robot, [task, posture], limits, DT, solver=solver)
        np.testing.assert_allclose(fast, reference, atol=tolerance)


class _ObjectiveOnlyTask(Task):
    """A task that only implements objective(): the IK must add it through the default path."""

    def objective(self, robot, dt):
        return Objective(np.diag(np.arange(1.0, robot.nv + 1.0)), np.linspace(-1.0, 1.0, robot.nv))


@pytest.mark.filterwarnings("ignore:Converted matrix")  # qpsolvers' note for OSQP's reference
@pytest.mark.parametrize("order", ["frame first", "posture first", "custom first"])
@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_persistent_assembly_equals_build_ik_whatever_the_order(robot, solver, order):
    """The fast path writes the first term and adds the rest, writes the first box in place and
    keeps the tool-speed rows two-sided: the same QP as build_ik's sums and stacks."""
    rng = np.random.default_rng(5)
    frame = FrameTask("tool_tip", 1.0, [1.0, 1.0, 0.5], gain=0.5)
    posture = PostureTask(1e-2, start(robot))
    custom = _ObjectiveOnlyTask()
    tasks = {
        "frame first": [frame, posture, DampingTask(1e-3)],
        "posture first": [posture, frame],
        "custom first": [custom, frame],
    }[order]
    limits = [
        ConfigurationLimit(robot, margin=0.01),
        VelocityLimit(robot, 0.5),
        AccelerationLimit(robot, 500.0),  # a box around v_prev (not resting), wide enough
        # that random jumps between configurations stay feasible with the speed rows
        CartesianSpeedLimit(robot, "tool_tip", 0.05),
    ]
    ik = DiffIK(robot, tasks, limits, DT, solver=solver)
    for _ in range(5):
        robot.update(robot.random_configuration(rng, margin=0.05))
        frame.set_target(robot.frame_pose("tool_tip") * pin.exp6(rng.normal(0.0, 0.2, 6)))
        reference = build_ik(robot, tasks, limits, DT)  # before step() records v
        expected = qpsolvers.solve_problem(
            reference, solver=solver, **SOLVER_SETTINGS.get(solver, {})
        )
        fast = ik.step().v
        mine = ik.problem()
        for name in ("P", "q", "G", "h", "lb", "ub"):
            np.testing.assert_allclose(getattr(mine, name), getattr(reference, name), atol=1e-9)
        assert mine.G.shape[0] == 6  # three two-sided rows, each bounded on both sides
        np.testing.assert_allclose(fast, expected.x, atol=SOLUTION_TOLERANCE[solver])
        speed = np.abs(robot.frame_jacobian("tool_tip", pin.LOCAL_WORLD_ALIGNED)[:3] @ fast)
        assert speed.max() <= 0.05 + 1e-6


def test_wrist_singularity_is_crossed_with_bounded_velocity(robot):
    q_a, q_b = start(robot), start(robot)
    q_a[4], q_b[4] = 0.3, -0.3  # j5 crosses 0, the wrist singularity
    robot.update(q_a)
    T_a = robot.frame_pose("tool_tip")
    robot.update(q_b)
    T_b = robot.frame_pose("tool_tip")
    task = FrameTask("tool_tip", 1.0, 1.0, gain=0.5)
    ik = DiffIK(robot, [task], [ConfigurationLimit(robot)], DT, solver="daqp")  # no v limit
    q, ticks, peak = q_a, 250, 0.0
    for k in range(ticks + 100):
        task.set_target(T_a * pin.exp6(min(k / ticks, 1.0) * pin.log6(T_a.actInv(T_b))))
        result = ik.step(q)
        q = q + result.dq
        peak = max(peak, float(np.abs(result.v).max()))
    assert q[4] == pytest.approx(-0.3, abs=1e-6)  # went through j5 = 0
    path_speed = 0.6 / (ticks * DT)  # [rad/s] of j5 along the path
    assert peak < 2.0 * path_speed


def test_elbow_singularity_beyond_reach_stays_bounded(robot):
    peaks = {}
    for lm_damping in (0.0, 1.0):
        q = start(robot)
        robot.update(q)
        T_a = robot.frame_pose("tool_tip")
        T_far = pin.SE3(T_a.rotation, 3.0 * T_a.translation)  # far beyond reach
        task = FrameTask("tool_tip", 1.0, 1.0, gain=0.5, lm_damping=lm_damping)
        ik = DiffIK(robot, [task], [ConfigurationLimit(robot)], DT, solver="daqp")
        peak = 0.0
        for k in range(350):
            task.set_target(T_a * pin.exp6(min(k / 250, 1.0) * pin.log6(T_a.actInv(T_far))))
            result = ik.step(q)
            assert np.all(np.isfinite(result.v))
            q = q + result.dq
            peak = max(peak, float(np.abs(result.v).max()))
        peaks[lm_damping] = peak
    assert peaks[1.0] < 0.2 * peaks[0.0]  # LM damping tames the stretched arm
    # With the safety limits on, the same run never exceeds them.
    q = start(robot)
    ik = DiffIK(robot, [task], safety_limits(robot), DT, solver="osqp")
    for _ in range(300):
        v = ik.step(q).v
        assert np.all(np.abs(v) <= robot.limits.velocity)
        q = q + v * DT


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_start_outside_a_limit_recovers_and_never_goes_further_out(robot, solver):
    joint = 1
    q = start(robot)
    robot.update(q)
    home_pose = robot.frame_pose("tool_tip")
    limits = safety_limits(robot)
    q[joint] = robot.limits.upper[joint] + 0.05
    outward = FrameTask("tool_tip", gain=0.5)  # pulls joint 1 further out
    robot.update(q + np.eye(robot.nv)[joint] * 0.3)
    outward.set_target_from_robot(robot)
    ik = DiffIK(robot, [outward], limits, DT, solver=solver)
    q_out = q.copy()
    for _ in range(100):
        q_next = q_out + ik.step(q_out).dq
        assert q_next[joint] <= q_out[joint]
        q_out = q_next
    inward = FrameTask("tool_tip", gain=0.5)
    inward.set_target(home_pose)
    ik = DiffIK(robot, [inward], limits, DT, solver=solver)
    for _ in range(500):
        q_next = q + ik.step(q).dq
        assert q_next[joint] <= q[joint] + 1e-12
        q = q_next
    assert q[joint] <= robot.limits.upper[joint]


class InfeasibleLimit(Limit):
    """Test limit: v_0 <= -1 and -v_0 <= -1 at once (no solution)."""

    @property
    def constraint_rows(self):
        return 2

    def constraint(self, robot, dt):
        G = np.zeros((2, robot.nv))
        G[0, 0], G[1, 0] = 1.0, -1.0
        return Constraint(G, np.array([-1.0, -1.0]))


@pytest.mark.filterwarnings("ignore:OSQP exited with status")  # qpsolvers' note on failure
def test_solver_failure_raises_with_the_problem(robot):
    task = PostureTask(1.0, start(robot))
    limits = [InfeasibleLimit(robot), VelocityLimit(robot)]
    robot.update(start(robot))
    for solver in ("osqp", "daqp"):
        with pytest.raises(NoSolutionFound) as caught:
            solve_ik(robot, [task], limits, DT, solver=solver)
        assert caught.value.problem.G.shape == (2, robot.nv)
        with pytest.raises(NoSolutionFound) as caught:
            DiffIK(robot, [task], limits, DT, solver=solver, fallback="proxqp").step()
        assert caught.value.problem.G.shape == (2, robot.nv)


@pytest.mark.filterwarnings("ignore:OSQP exited with status")  # qpsolvers' note on failure
def test_fallback_solver_is_used_when_the_primary_fails(robot):
    robot.update(start(robot))
    task = FrameTask("tool_tip", gain=0.5)
    task.set_target(robot.frame_pose("tool_tip") * pin.exp6(np.full(6, 0.1)))
    limits = safety_limits(robot)
    starved = {"max_iter": 1}  # OSQP cannot converge in one iteration
    with pytest.raises(NoSolutionFound):
        DiffIK(robot, [task], limits, DT, solver="osqp", settings=starved).step()
    result = DiffIK(robot, [task], limits, DT, "osqp", fallback="daqp", settings=starved).step()
    assert result.solver == "daqp"
    expected = solve_ik(robot, [task], limits, DT, solver="daqp")
    np.testing.assert_allclose(result.v, expected, atol=1e-8)
    v = solve_ik(robot, [task], limits, DT, solver="osqp", fallback="daqp", max_iter=1)
    np.testing.assert_allclose(v, expected, atol=1e-8)


def test_ctrl_c_caught_by_osqp_is_handed_back_not_solved_around(robot):
    """OSQP stops on SIGINT and reports it as a status; the IK must raise KeyboardInterrupt
    rather than try its fallback, or a Ctrl-C during a solve is lost."""
    import osqp

    class _Interrupted:  # the extension object as after a SIGINT mid-solve
        def __init__(self, raw):
            self._raw = raw

        def __getattr__(self, name):
            return getattr(self._raw, name)

        info = SimpleNamespace(
            status_val=osqp.SolverStatus.OSQP_SIGINT, status="interrupted", iter=1
        )

    robot.update(start(robot))
    task = PostureTask(1.0, start(robot))
    ik = DiffIK(robot, [task], safety_limits(robot), DT, solver="osqp", fallback="daqp")
    ik.step()  # OSQP set up
    backend = ik._backends[0]
    assert backend._raw is not None, "osqp >= 1.0 gives the extension object"
    backend._raw = _Interrupted(backend._raw)
    with pytest.raises(KeyboardInterrupt):
        ik.step()


def test_unknown_solver_is_refused(robot):
    with pytest.raises(InvalidParameter):
        DiffIK(robot, [PostureTask(1.0, start(robot))], [], DT, solver="no_such_solver")
