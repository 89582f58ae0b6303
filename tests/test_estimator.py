"""Leg odometry from exact encoders and IMU: the CoM where Pinocchio puts it; the LIPM filter."""

import numpy as np
import pinocchio as pin
import pytest

from sim.controller.estimator import ComEstimator, EstimatorConfig, LipmKalmanFilter
from sim.robot.model import load_robot

DT = 0.001
LEFT, RIGHT = 0, 1
LOW_PASS = EstimatorConfig(velocity="low_pass")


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


def vertical(left_n: float, right_n: float) -> np.ndarray:
    """(2, 6) foot wrenches: these vertical forces at the sole origins."""
    wrenches = np.zeros((2, 6))
    wrenches[:, 2] = left_n, right_n
    return wrenches


def started(
    robot, q: np.ndarray, side: int = LEFT, config: EstimatorConfig | None = None
) -> ComEstimator:
    estimator = ComEstimator(robot, DT, config)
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
    estimator = started(robot, q0, config=LOW_PASS)
    for k in range(1, n + 1):
        q = yawed_about(robot, q0, LEFT, rate * k * DT)
        com = estimator.update(q[7:], quat_wxyz(q), vertical(600.0, 300.0))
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
    estimator = started(robot, q0, config=LOW_PASS)
    q = yawed_about(robot, q0, LEFT, 0.001)
    estimator.update(q[7:], quat_wxyz(q), vertical(600.0, 300.0))
    raw = (robot.com(q) - robot.com(q0)) / DT
    alpha = 1.0 - np.exp(-2.0 * np.pi * 30.0 * DT)
    np.testing.assert_allclose(estimator.com_velocity, alpha * raw, rtol=1e-9)
    # a slower filter follows less of it
    slow = ComEstimator(robot, DT, EstimatorConfig(velocity="low_pass", velocity_filter_hz=5.0))
    slow.reset(LEFT, sole(robot, q0, LEFT).translation, q0[7:], quat_wxyz(q0))
    slow.update(q[7:], quat_wxyz(q), vertical(600.0, 300.0))
    assert 0 < np.linalg.norm(slow.com_velocity) < 0.25 * np.linalg.norm(estimator.com_velocity)


def test_the_anchor_moves_to_the_foot_that_takes_the_load_and_the_estimate_stays_put(robot):
    q0 = robot.q_half_sitting
    estimator = started(robot, q0)
    before = estimator.odometry_com.copy()
    # 20 % more load on the right is not enough to switch
    estimator.update(q0[7:], quat_wxyz(q0), vertical(450.0, 530.0))
    assert estimator.anchor_side == LEFT
    estimator.update(q0[7:], quat_wxyz(q0), vertical(300.0, 600.0))
    assert estimator.anchor_side == RIGHT
    np.testing.assert_allclose(estimator.odometry_com, before, atol=1e-12)  # no jump
    np.testing.assert_allclose(
        estimator.soles[RIGHT, :3], sole(robot, q0, RIGHT).translation, atol=1e-12
    )
    # now the robot pivots on the right foot: the left one moves, the right one stays
    q = yawed_about(robot, q0, RIGHT, 0.3)
    estimator.update(q[7:], quat_wxyz(q), vertical(300.0, 600.0))
    np.testing.assert_allclose(estimator.odometry_com, robot.com(q), atol=1e-12)
    np.testing.assert_allclose(
        estimator.soles[RIGHT, :3], sole(robot, q0, RIGHT).translation, atol=1e-12
    )
    assert np.linalg.norm(estimator.soles[LEFT, :2] - sole(robot, q0, LEFT).translation[:2]) > 0.05
    # and back to the left where the kinematics now see it
    left_now = estimator.soles[LEFT, :3].copy()
    com_now = estimator.odometry_com.copy()
    estimator.update(q[7:], quat_wxyz(q), vertical(800.0, 100.0))
    assert estimator.anchor_side == LEFT
    np.testing.assert_allclose(estimator.soles[LEFT, :3], left_now, atol=1e-12)
    np.testing.assert_allclose(estimator.odometry_com, com_now, atol=1e-12)


OMEGA = np.sqrt(9.81 / 0.87)


def lipm_filter() -> LipmKalmanFilter:
    """The estimator's default noise model on a 0.87 m LIPM."""
    config = EstimatorConfig()
    return LipmKalmanFilter(
        OMEGA, DT, config.lipm_acceleration_density_m2_s3, config.odometry_noise_m
    )


def test_the_filter_follows_a_lipm_motion_from_a_wrong_start():
    """A CoM coming to rest over its ZMP on the LIPM: the estimate converges to it, exactly.

    c = p + a e^(-ω t) + b e^(ω t) solves c̈ = ω² (c - p) for a fixed ZMP p.
    """
    n = 800
    t = np.arange(n)[:, None] * DT
    zmp = np.array([0.05, -0.02])
    a, b = np.array([0.05, -0.03]), np.array([0.001, 0.0005])
    com = zmp + a * np.exp(-OMEGA * t) + b * np.exp(OMEGA * t)
    velocity = OMEGA * (-a * np.exp(-OMEGA * t) + b * np.exp(OMEGA * t))
    kalman = lipm_filter()
    kalman.reset(com[0] + (0.01, -0.01))  # 1 cm off, at rest (the truth moves at 16 cm/s)
    for k in range(1, n):
        kalman.update(com[k], zmp)
    np.testing.assert_allclose(kalman.position, com[-1], atol=1e-10)
    np.testing.assert_allclose(kalman.velocity, velocity[-1], atol=1e-9)


def test_the_velocity_under_white_odometry_noise_is_quiet():
    """2 mm of white noise per tick on a CoM at rest over its ZMP: the velocity stays small.

    A finite difference would carry 2 mm · √2 / 1 ms ≈ 2.8 m/s; the filter's DCM error
    ξ - ξ_true must stay well inside the step adjustment's 3 cm dead band.
    """
    rng = np.random.default_rng(0)
    kalman = lipm_filter()
    kalman.reset(np.zeros(2))
    n = 5000
    velocity = np.zeros((n, 2))
    position = np.zeros((n, 2))
    for k in range(n):
        kalman.update(rng.normal(0.0, 0.002, 2), np.zeros(2))
        velocity[k], position[k] = kalman.velocity, kalman.position
    dcm = position + velocity / OMEGA
    assert np.sqrt(np.mean(velocity[500:] ** 2)) < 0.03  # [m/s]
    assert np.sqrt(np.mean(position[500:] ** 2)) < 0.001  # noise averaged below 2 mm
    assert np.abs(dcm[500:]).max() < 0.03


def test_the_filter_predicts_through_an_unmeasured_zmp():
    """No ZMP (NaN) and a still CoM measurement: no acceleration is invented."""
    kalman = lipm_filter()
    kalman.reset(np.array([0.3, 0.1]), np.array([0.0, 0.0]))
    for _ in range(100):
        kalman.update(np.array([0.3, 0.1]), np.array([np.nan, np.nan]))
    np.testing.assert_allclose(kalman.position, (0.3, 0.1), atol=1e-12)
    np.testing.assert_allclose(kalman.velocity, 0.0, atol=1e-12)


def test_the_estimator_filters_the_odometry_with_the_measured_zmp(robot):
    """Standing still with the load centred under the CoM: the estimate stays on the odometry."""
    q = robot.q_half_sitting
    estimator = started(robot, q)
    com = robot.com(q)
    left, right = sole(robot, q, LEFT).translation, sole(robot, q, RIGHT).translation
    # split the weight so the net ZMP is the CoM's ground projection (along y, and CoPs in x)
    share = (com[1] - right[1]) / (left[1] - right[1])
    weight = robot.mass_kg * 9.81
    wrenches = vertical(share * weight, (1.0 - share) * weight)
    for side, origin in ((LEFT, left), (RIGHT, right)):
        wrenches[side, 4] = -wrenches[side, 2] * (com[0] - origin[0])  # CoP at x = c_x
    for _ in range(200):
        estimator.update(q[7:], quat_wxyz(q), wrenches)
    np.testing.assert_allclose(estimator.zmp, com[:2], atol=1e-9)
    np.testing.assert_allclose(estimator.com, com, atol=1e-9)
    np.testing.assert_allclose(estimator.com_velocity[:2], 0.0, atol=1e-9)
