"""Leg odometry from exact encoders and IMU: the CoM where Pinocchio puts it."""

import numpy as np
import pinocchio as pin
import pytest

from sim.controller.estimator import ComEstimator, EstimatorConfig
from sim.robot.model import load_robot

DT = 0.001
LEFT, RIGHT = 0, 1


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def quat_wxyz(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q[3:7]
    return np.array([w, x, y, z])


def sole(robot, q: np.ndarray, side: int) -> pin.SE3:
    return robot.sole_placements(q)[side]


def yawed_about(robot, q: np.ndarray, side: int, yaw: float) -> np.ndarray:
    """``q`` turned rigidly by ``yaw`` about the vertical through the sole ``side``."""
    pivot = sole(robot, q, side).translation
    turn = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.zeros(3))
    base = pin.XYZQUATToSE3(q[:7])
    turned = pin.SE3(np.eye(3), pivot) * turn * pin.SE3(np.eye(3), -pivot) * base
    out = q.copy()
    out[:7] = pin.SE3ToXYZQUAT(turned)
    return out


def started(robot, q: np.ndarray, side: int = LEFT) -> ComEstimator:
    estimator = ComEstimator(robot, DT)
    estimator.reset(side, sole(robot, q, side).translation, q[7:], quat_wxyz(q))
    return estimator


def test_at_half_sitting_the_estimate_is_pinocchios_com_and_soles(robot):
    q = robot.q_half_sitting
    estimator = started(robot, q)
    np.testing.assert_allclose(estimator.com, robot.com(q), atol=1e-12)
    for side in (LEFT, RIGHT):
        placement = sole(robot, q, side)
        np.testing.assert_allclose(estimator.soles[side, :3], placement.translation, atol=1e-12)
        assert estimator.soles[side, 3] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(estimator.com_velocity, 0.0)
    assert estimator.anchor_side == LEFT


def test_the_estimate_follows_the_anchor_and_the_imu(robot):
    """Half-sitting turned 0.7 rad and moved 1 m: the IMU's yaw and the anchor say so."""
    q = yawed_about(robot, robot.q_half_sitting, LEFT, 0.7)
    q[:3] += (1.0, -2.0, 0.0)
    estimator = started(robot, q)
    np.testing.assert_allclose(estimator.com, robot.com(q), atol=1e-12)
    for side in (LEFT, RIGHT):
        np.testing.assert_allclose(
            estimator.soles[side, :3], sole(robot, q, side).translation, atol=1e-12
        )
        assert estimator.soles[side, 3] == pytest.approx(0.7, abs=1e-6)
    # anchored on the right foot instead: the same answer
    estimator = started(robot, q, RIGHT)
    np.testing.assert_allclose(estimator.com, robot.com(q), atol=1e-12)


def test_turning_about_the_stance_foot_gives_the_com_velocity(robot):
    """The IMU's yaw turns at 0.5 rad/s, the joints still: the robot pivots on its anchor."""
    rate, n = 0.5, 200
    q0 = robot.q_half_sitting
    estimator = started(robot, q0)
    for k in range(1, n + 1):
        q = yawed_about(robot, q0, LEFT, rate * k * DT)
        com = estimator.update(q[7:], quat_wxyz(q), np.array([600.0, 300.0]))
        np.testing.assert_allclose(com, robot.com(q), atol=1e-12)
    arm = robot.com(q) - sole(robot, q, LEFT).translation
    expected = rate * np.array([-arm[1], arm[0], 0.0])  # ω ẑ × (c - p)
    assert np.linalg.norm(expected) > 0.004  # the CoM is well off the pivot
    # after 0.2 s the 30 Hz filter has settled: its lag (~ 6 ms) turns the velocity by 3 mrad
    velocity = estimator.com_velocity
    assert np.linalg.norm(velocity) == pytest.approx(np.linalg.norm(expected), rel=1e-3)
    assert np.linalg.norm(velocity - expected) < 0.005 * np.linalg.norm(expected)


def test_the_velocity_is_low_pass_filtered_from_the_first_difference(robot):
    q0 = robot.q_half_sitting
    estimator = started(robot, q0)
    q = yawed_about(robot, q0, LEFT, 0.001)
    estimator.update(q[7:], quat_wxyz(q), np.array([600.0, 300.0]))
    raw = (robot.com(q) - robot.com(q0)) / DT
    alpha = 1.0 - np.exp(-2.0 * np.pi * 30.0 * DT)
    np.testing.assert_allclose(estimator.com_velocity, alpha * raw, rtol=1e-9)
    # a slower filter follows less of it
    slow = ComEstimator(robot, DT, EstimatorConfig(velocity_filter_hz=5.0))
    slow.reset(LEFT, sole(robot, q0, LEFT).translation, q0[7:], quat_wxyz(q0))
    slow.update(q[7:], quat_wxyz(q), np.array([600.0, 300.0]))
    assert 0 < np.linalg.norm(slow.com_velocity) < 0.25 * np.linalg.norm(estimator.com_velocity)


def test_the_anchor_moves_to_the_foot_that_takes_the_load_and_the_estimate_stays_put(robot):
    q0 = robot.q_half_sitting
    estimator = started(robot, q0)
    before = estimator.com.copy()
    # 20 % more load on the right is not enough to switch
    estimator.update(q0[7:], quat_wxyz(q0), np.array([450.0, 530.0]))
    assert estimator.anchor_side == LEFT
    estimator.update(q0[7:], quat_wxyz(q0), np.array([300.0, 600.0]))
    assert estimator.anchor_side == RIGHT
    np.testing.assert_allclose(estimator.com, before, atol=1e-12)  # no jump
    np.testing.assert_allclose(
        estimator.soles[RIGHT, :3], sole(robot, q0, RIGHT).translation, atol=1e-12
    )
    # now the robot pivots on the right foot: the left one moves, the right one stays
    q = yawed_about(robot, q0, RIGHT, 0.3)
    estimator.update(q[7:], quat_wxyz(q), np.array([300.0, 600.0]))
    np.testing.assert_allclose(estimator.com, robot.com(q), atol=1e-12)
    np.testing.assert_allclose(
        estimator.soles[RIGHT, :3], sole(robot, q0, RIGHT).translation, atol=1e-12
    )
    assert np.linalg.norm(estimator.soles[LEFT, :2] - sole(robot, q0, LEFT).translation[:2]) > 0.05
    # and back to the left where the kinematics now see it
    left_now = estimator.soles[LEFT, :3].copy()
    com_now = estimator.com.copy()
    estimator.update(q[7:], quat_wxyz(q), np.array([800.0, 100.0]))
    assert estimator.anchor_side == LEFT
    np.testing.assert_allclose(estimator.soles[LEFT, :3], left_now, atol=1e-12)
    np.testing.assert_allclose(estimator.com, com_now, atol=1e-12)
