"""Whole-body IK: Jacobians, convergence, limits, and Talos standing on its output in MuJoCo."""

import sys

import numpy as np
import pinocchio as pin
import pytest

from sim.bench.ik import measure_ik_us
from sim.bench.ik_pink import measure_pink_us, pink_missing
from sim.controller.ik import (
    IkConfig,
    JointVelocityBounds,
    PostureTask,
    Task,
    WholeBodyIk,
    default_tasks,
)
from sim.errors import BadInput
from sim.robot.model import load_robot
from sim.world.physics import Physics

DT_S = 0.001


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture()
def ik(robot):
    return WholeBodyIk(robot)


def smooth(s):
    """0 to 1 with zero slope at both ends (s clipped to [0, 1])."""
    s = np.clip(s, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * s)


def rotation_error_rad(target, rotation):
    return float(np.linalg.norm(pin.log3(target @ rotation.T)))


def yaw(angle_rad):
    return pin.utils.rpyToMatrix(0.0, 0.0, angle_rad)


def test_task_jacobians_match_finite_differences(robot, ik):
    model, model_data = ik.model, ik.model.createData()
    rng = np.random.default_rng(0)
    q = pin.neutral(model)
    q[:] = robot.q_half_sitting[ik.full_q_index]
    q[7:] += rng.uniform(-0.2, 0.2, model.nq - 7)
    q[:3] += rng.uniform(-0.1, 0.1, 3)
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.1, -0.05, 0.3)).coeffs()
    full = robot.q_half_sitting.copy()
    full[ik.full_q_index] = q
    ik.reset(full)
    ik.solve(ik.current_targets())  # the Jacobian is built at the start-of-tick q
    jacobian = ik.jacobian
    frames = (robot.left_sole_frame, robot.right_sole_frame, ik.config.torso_frame)
    frame_ids = [model.getFrameId(name) for name in frames]

    def tasks(qk):
        pin.framesForwardKinematics(model, model_data, qk)
        com = pin.centerOfMass(model, model_data, qk)
        return com.copy(), [model_data.oMf[f].copy() for f in frame_ids]

    eps = 1e-6
    numeric = np.zeros_like(jacobian)
    for k in range(model.nv):
        dv = np.zeros(model.nv)
        dv[k] = eps
        com_p, frames_p = tasks(pin.integrate(model, q, dv))
        com_m, frames_m = tasks(pin.integrate(model, q, -dv))
        numeric[0:3, k] = (com_p - com_m) / (2 * eps)
        for i, (plus, minus) in enumerate(zip(frames_p, frames_m, strict=True)):
            linear = (plus.translation - minus.translation) / (2 * eps)
            angular = pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps)
            if i < 2:
                numeric[3 + 6 * i : 6 + 6 * i, k] = linear
                numeric[6 + 6 * i : 9 + 6 * i, k] = angular
            else:
                numeric[15:18, k] = angular
    np.testing.assert_allclose(jacobian, numeric, atol=1e-6)
    assert np.abs(jacobian).max() > 0.1  # not trivially zero


def test_converges_to_moved_targets_and_keeps_the_stance_foot(robot, ik):
    targets = ik.current_targets()
    com0, left0 = targets.com_m.copy(), targets.left_sole_m.copy()
    right0 = targets.right_sole_m.copy()
    ramp, hold = 500, 100
    left_drift = 0.0
    for i in range(ramp + hold):
        a = smooth((i + 1) / ramp)
        targets.com_m[:] = com0 + a * np.array([0.0, 0.05, -0.03])
        targets.right_sole_m[:] = right0 + a * np.array([0.15, 0.0, 0.05])
        targets.right_sole_yaw_rad = 0.2 * a
        q = ik.solve(targets)
        left, _ = robot.sole_placements(q)
        left_drift = max(left_drift, np.linalg.norm(left.translation - left0))
    left, right = robot.sole_placements(q)
    assert np.linalg.norm(robot.com(q) - targets.com_m) < 1e-3
    assert np.linalg.norm(right.translation - targets.right_sole_m) < 1e-3
    assert rotation_error_rad(yaw(0.2), right.rotation) < 0.01
    assert rotation_error_rad(yaw(0.0), left.rotation) < 0.01
    assert left_drift < 0.5e-3
    assert np.linalg.norm(ik.com_error_m) < 1e-3  # the IK's own errors agree
    # the locked joints (arms, grippers, head) stay at half-sitting
    locked = np.setdiff1d(np.arange(7, robot.model.nq), ik.full_q_index)
    np.testing.assert_array_equal(q[locked], robot.q_half_sitting[locked])


def test_tilted_sole_target_is_reached(robot, ik):
    targets = ik.current_targets()
    tilt = pin.utils.rpyToMatrix(0.03, -0.04, 0.1)
    targets.left_sole_rotation = tilt
    for _ in range(100):
        q = ik.solve(targets)
    left, _ = robot.sole_placements(q)
    assert rotation_error_rad(tilt, left.rotation) < 1e-3


def test_holding_current_targets_keeps_still(robot, ik):
    targets = ik.current_targets()
    targets.left_sole_rotation = robot.sole_placements(robot.q_half_sitting)[0].rotation
    targets.right_sole_rotation = robot.sole_placements(robot.q_half_sitting)[1].rotation
    for _ in range(200):
        q = ik.solve(targets)
    assert np.abs(q - robot.q_half_sitting).max() < 1e-3


def test_unreachable_target_respects_joint_limits(robot, ik):
    model = ik.model
    q_min, q_max = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    v_max = model.velocityLimit[6:]
    targets = ik.current_targets()
    targets.com_m[0] += 1.0
    left0, right0 = targets.left_sole_m.copy(), targets.right_sole_m.copy()
    previous = ik.q[ik.full_q_index].copy()
    limited = 0
    for _ in range(1000):
        q = ik.solve(targets)[ik.full_q_index]
        assert np.all(np.isfinite(q))
        assert np.all(q[7:] >= q_min - 1e-9) and np.all(q[7:] <= q_max + 1e-9)
        assert np.all(np.abs(q[7:] - previous[7:]) <= v_max * DT_S + 1e-9)
        previous[:] = q
        limited += ik.limits_active
    assert limited > 0  # the bounds were active: the test tested them
    left, right = robot.sole_placements(ik.q)
    assert np.linalg.norm(left.translation - left0) < 0.01  # the feet barely slide
    assert np.linalg.norm(right.translation - right0) < 0.01


def test_reset_rejects_a_wrong_configuration(ik):
    with pytest.raises(BadInput):
        ik.reset(np.zeros(7))


def test_talos_shifts_its_weight_onto_the_left_foot_in_mujoco(robot, ik):
    physics = Physics(robot)
    physics.reset()
    targets = ik.current_targets()
    com0 = targets.com_m.copy()
    shift_s, hold_s = 1.0, 0.5
    n = round((shift_s + hold_s) / DT_S)
    worst = 0.0
    for i in range(n):
        t = (i + 1) * DT_S
        targets.com_m[1] = com0[1] + 0.07 * smooth(t / shift_s)
        rate = 0.07 * np.pi / (2 * shift_s) * np.sin(np.pi * t / shift_s)
        targets.com_vel_m_s[1] = rate if t < shift_s else 0.0
        q = ik.solve(targets)
        physics.step(q[7:])
        assert not physics.has_fallen()
        worst = max(worst, np.linalg.norm(physics.com_position()[:2] - targets.com_m[:2]))
    assert worst < 0.02
    assert abs(physics.com_position()[1] - (com0[1] + 0.07)) < 0.01
    assert physics.contacts()[0]  # standing on the left foot


def test_bench_reports_a_fast_tick():
    result = measure_ik_us(repeats=1)
    assert 0 < result["tick_us"]["median"] < 1000  # generous: CI machines vary
    assert result["max_com_error_mm"] < 1.0
    assert result["max_sole_position_error_mm"] < 1.0


# --- the tasks one by one ----------------------------------------------------------------


class HandPositionTask(Task):
    """A frame's origin pulled to ``target_m`` (world, [m]): a task the walking IK lacks."""

    name = "left_hand"
    dim = 3

    def __init__(self, frame, gain, weight):
        self.frame, self.gain = frame, gain
        self.target_m = np.zeros(3)
        self._weight = np.full(3, weight)

    def bind(self, model):
        self._id = model.getFrameId(self.frame)

    def weight(self):
        return self._weight

    def jacobian(self, model, data, out):
        out[:] = pin.getFrameJacobian(model, data, self._id, pin.LOCAL_WORLD_ALIGNED)[:3]

    def error(self, model, data, q, targets, out):
        np.subtract(self.target_m, data.oMf[self._id].translation, out=out)

    def velocity(self, error, targets, out):
        np.multiply(error, self.gain, out=out)


HAND_FRAME = "gripper_left_base_link"
WITH_LEFT_ARM = IkConfig(joint_prefixes=("leg_", "torso_", "arm_left_"))


def task_errors(ik, task, targets, q, data):
    """The task's error at reduced configuration q, evaluated as the solver does."""
    pin.computeJointJacobians(ik.model, data, q)
    jacobian = np.zeros((task.dim, ik.model.nv))
    task.jacobian(ik.model, data, jacobian)
    error = np.zeros(task.dim)
    task.error(ik.model, data, q, targets, error)
    return jacobian, error


@pytest.mark.parametrize("name", ["com", "left_sole", "right_sole", "torso", "left_hand"])
def test_each_task_jacobian_is_minus_the_derivative_of_its_error(robot, name):
    hand = HandPositionTask(HAND_FRAME, gain=10.0, weight=1.0)
    ik = WholeBodyIk(robot, WITH_LEFT_ARM, tasks=[*default_tasks(robot, WITH_LEFT_ARM), hand])
    task = next(t for t in ik.tasks if t.name == name)
    model, data = ik.model, ik.model.createData()
    rng = np.random.default_rng(1)
    q = robot.q_half_sitting[ik.full_q_index].copy()
    q[7:] += rng.uniform(-0.2, 0.2, model.nq - 7)
    q[:3] += rng.uniform(-0.1, 0.1, 3)
    q[3:7] = pin.Quaternion(yaw(0.4)).coeffs()  # the waist upright: its target reachable
    full = robot.q_half_sitting.copy()
    full[ik.full_q_index] = q
    ik.reset(full)
    # targets where the robot is: zero errors, so the rotation errors' derivative is -ω
    targets = ik.current_targets()
    pin.framesForwardKinematics(model, data, q)
    targets.left_sole_rotation = data.oMf[model.getFrameId(robot.left_sole_frame)].rotation.copy()
    targets.right_sole_rotation = data.oMf[model.getFrameId(robot.right_sole_frame)].rotation.copy()
    hand.target_m[:] = data.oMf[model.getFrameId(HAND_FRAME)].translation
    jacobian, error = task_errors(ik, task, targets, q, data)
    np.testing.assert_allclose(error, 0.0, atol=1e-12)
    eps = 1e-6
    numeric = np.zeros_like(jacobian)
    for k in range(model.nv):
        dv = np.zeros(model.nv)
        dv[k] = eps
        _, plus = task_errors(ik, task, targets, pin.integrate(model, q, dv), data)
        _, minus = task_errors(ik, task, targets, pin.integrate(model, q, -dv), data)
        numeric[:, k] = -(plus - minus) / (2 * eps)
    np.testing.assert_allclose(jacobian, numeric, atol=1e-6)
    assert np.abs(jacobian).max() > 0.1  # not trivially zero


def test_the_default_tasks_stack_in_order(ik):
    assert [t.name for t in ik.tasks] == ["com", "left_sole", "right_sole", "torso", "posture"]
    assert ik.rows == {
        "com": slice(0, 3),
        "left_sole": slice(3, 9),
        "right_sole": slice(9, 15),
        "torso": slice(15, 18),
    }
    assert ik.jacobian.shape == (18, ik.model.nv)


def test_a_custom_task_added_to_the_list_pulls_the_hand(robot):
    hand = HandPositionTask(HAND_FRAME, gain=50.0, weight=10.0)
    plain = WholeBodyIk(robot, WITH_LEFT_ARM)
    ik = WholeBodyIk(robot, WITH_LEFT_ARM, tasks=[*default_tasks(robot, WITH_LEFT_ARM), hand])
    assert ik.rows["left_hand"] == slice(18, 21)
    targets = ik.current_targets()
    feet = (targets.left_sole_m.copy(), targets.right_sole_m.copy())
    model, data = ik.model, ik.model.createData()
    pin.framesForwardKinematics(model, data, ik.q[ik.full_q_index])
    hand_id = model.getFrameId(HAND_FRAME)
    start = data.oMf[hand_id].translation.copy()
    hand.target_m[:] = start + np.array([0.15, 0.0, 0.10])
    for _ in range(600):
        q = ik.solve(targets)
        q_plain = plain.solve(targets)
    pin.framesForwardKinematics(model, data, q[ik.full_q_index])
    assert np.linalg.norm(data.oMf[hand_id].translation - hand.target_m) < 2e-3
    assert np.linalg.norm(ik.error[ik.rows["left_hand"]]) < 2e-3
    left, right = robot.sole_placements(q)
    assert np.linalg.norm(left.translation - feet[0]) < 1e-3  # the feet stay
    assert np.linalg.norm(right.translation - feet[1]) < 1e-3
    pin.framesForwardKinematics(model, data, q_plain[plain.full_q_index])
    assert np.linalg.norm(data.oMf[hand_id].translation - start) < 1e-3  # without it, no pull
    arm = [i for i, n in enumerate(model.names[2:]) if n.startswith("arm_left_")]
    assert np.abs(q[ik.full_q_index][7:][arm] - q_plain[plain.full_q_index][7:][arm]).max() > 0.1


def test_two_tasks_of_one_name_are_refused(robot):
    tasks = default_tasks(robot, IkConfig())
    with pytest.raises(BadInput):
        WholeBodyIk(robot, tasks=[*tasks, tasks[0]])


def test_a_missing_frame_is_refused(robot):
    with pytest.raises(BadInput):
        WholeBodyIk(robot, IkConfig(torso_frame="no_such_frame"))


def test_the_posture_task_picks_its_reference_by_joint_name(robot):
    ik = WholeBodyIk(robot, WITH_LEFT_ARM)
    posture = ik.tasks[-1]
    assert posture.name == "posture" and posture.dofs == slice(6, ik.model.nv)
    np.testing.assert_array_equal(posture.q_reference, robot.q_half_sitting[ik.full_q_index][7:])


def test_velocity_bounds_keep_the_next_step_within_the_position_limits(ik):
    bounds = JointVelocityBounds(ik.model)
    dt = 0.001
    rng = np.random.default_rng(2)
    span = bounds.q_max - bounds.q_min
    q = bounds.q_min + span * rng.uniform(0.0, 1.0, span.size)
    q[0] = bounds.q_min[0] + 1e-5  # near the lower limit: the bound is tighter than v_max
    q[1] = bounds.q_max[1] + 0.1  # outside: brought back at no more than v_max
    bounds.update(q, dt)
    assert np.all(bounds.lower <= bounds.upper)
    assert np.all(q + bounds.lower * dt >= bounds.q_min - 1e-12)
    assert np.all(q[2:] + bounds.upper[2:] * dt <= bounds.q_max[2:] + 1e-12)
    assert bounds.lower[0] == pytest.approx(-1e-5 / dt) and -1e-5 / dt > -bounds.v_max[0]
    assert bounds.upper[1] == -bounds.v_max[1] == bounds.lower[1]
    assert np.all(np.abs(bounds.lower) <= bounds.v_max) and np.all(bounds.upper <= bounds.v_max)
    v = np.full(span.size, 1e3)
    assert not bounds.hold(v)
    bounds.clip(v)
    assert bounds.hold(v)
    np.testing.assert_array_equal(v, bounds.upper)


def test_the_posture_task_alone_drives_the_joints_back_at_its_gain(robot):
    config = IkConfig()
    posture = PostureTask(robot.model, robot.q_half_sitting, gain=10.0, weight=1e-3)
    ik = WholeBodyIk(robot, config, tasks=[posture])
    assert ik.rows == {} and ik.jacobian.shape == (0, ik.model.nv)
    full = robot.q_half_sitting.copy()
    offset = np.random.default_rng(3).uniform(-0.05, 0.05, ik.model.nq - 7)
    full[ik.full_q_index[7:]] += offset
    ik.reset(full)
    ik.solve(ik.current_targets())
    # v = w K (q_ref - q) / (w + damping): K (q_ref - q) but for the damping's 0.1 %
    expected = -10.0 * offset * 1e-3 / (1e-3 + config.damping)
    np.testing.assert_allclose(ik.v[6:], expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ik.v[:6], 0.0, atol=1e-12)


def test_bench_ik_says_why_pink_is_skipped(monkeypatch):
    monkeypatch.setitem(sys.modules, "pink", None)  # `import pink` raises ImportError
    assert "pink is not installed" in pink_missing()


def test_pink_tracks_the_bench_stride_as_ours_does():
    pytest.importorskip("pink")
    pink, ours = measure_pink_us(repeats=1), measure_ik_us(repeats=1)
    for key in ("max_com_error_mm", "max_sole_position_error_mm"):
        assert pink[key] < 2.0 * ours[key] + 1e-3  # the same tasks: errors alike, not worse
