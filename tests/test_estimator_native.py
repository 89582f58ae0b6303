"""The estimator's kinematics in C++ against the Python ones: the same estimate, tick by tick."""

import numpy as np
import pinocchio as pin
import pytest

from sim.controller.estimator import ComEstimator, EstimatorConfig
from sim.controller.estimator_native import CompiledComEstimator
from sim.controller.ik.native import library_path
from sim.robot.model import load_robot

needs_library = pytest.mark.skipif(
    library_path() is None, reason="the IK's C++ library is not built (native/ik/build.sh)"
)
DT = 0.001


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def wandering_states(robot, n_ticks: int, seed: int = 3):
    """Joints off half-sitting by up to 0.3 rad, a tilting and turning IMU, the load
    moving from foot to foot (so the anchor changes): (joints, quat_wxyz, wrenches) a tick."""
    rng = np.random.default_rng(seed)
    q0 = robot.q_half_sitting
    amplitude = rng.uniform(0.0, 0.3, q0.size - 7)
    phase = rng.uniform(0.0, 2.0 * np.pi, q0.size - 7)
    for n in range(n_ticks):
        t = n * DT
        joints = q0[7:] + amplitude * np.sin(2.0 * np.pi * 1.3 * t + phase)
        rpy = (0.1 * np.sin(7.0 * t), -0.08 * np.cos(5.0 * t), 2.5 * t - 0.4)
        x, y, z, w = pin.Quaternion(pin.rpy.rpyToMatrix(*rpy)).coeffs()
        wrenches = rng.normal(0.0, 20.0, (2, 6))
        share = 0.5 + 0.5 * np.sin(2.0 * np.pi * 2.0 * t)
        wrenches[:, 2] = 900.0 * share, 900.0 * (1.0 - share)
        yield joints, np.array([w, x, y, z]), wrenches


def lockstep(robot, config: EstimatorConfig, n_ticks: int = 600) -> set[int]:
    """Both estimators over the same readings, every attribute equal at every tick; the
    anchors they stood on."""
    python, cpp = ComEstimator(robot, DT, config), CompiledComEstimator(robot, DT, config)
    states = list(wandering_states(robot, n_ticks))
    joints, quat, _ = states[0]
    for estimator in (python, cpp):
        estimator.reset(0, np.array([0.1, 0.2, 0.0]), joints, quat)
    anchors = set()
    names = ("com", "com_velocity", "odometry_com", "zmp", "soles", "sole_tilts")
    for n, (joints, quat, wrenches) in enumerate(states):
        if n % 150 == 100:
            wrenches[:, 2] = 10.0  # both feet nearly unloaded: no ZMP, the filter predicts
        python.update(joints, quat, wrenches)
        cpp.update(joints, quat, wrenches)
        for name in names:
            np.testing.assert_array_equal(getattr(cpp, name), getattr(python, name), err_msg=name)
        np.testing.assert_array_equal(cpp.lipm.position, python.lipm.position)
        np.testing.assert_array_equal(cpp.lipm.velocity, python.lipm.velocity)
        assert cpp.anchor_side == python.anchor_side
        anchors.add(python.anchor_side)
    return anchors


@needs_library
def test_the_cpp_tick_gives_the_python_estimate_to_the_last_bit(robot):
    assert lockstep(robot, EstimatorConfig()) == {0, 1}  # the anchor changed feet


@needs_library
def test_the_cpp_tick_gives_the_low_pass_estimate_to_the_last_bit(robot):
    assert lockstep(robot, EstimatorConfig(velocity="low_pass")) == {0, 1}


@needs_library
def test_the_cpp_kinematics_are_pinocchios_soles_and_com(robot):
    """Not only the Python path's numbers: the soles and the CoM of the configuration."""
    estimator = CompiledComEstimator(robot, DT)
    joints, quat, _ = next(wandering_states(robot, 1))
    estimator.reset(0, np.zeros(3), joints, quat)
    q = estimator._q
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    left, right = (
        data.oMf[robot.model.getFrameId(frame)]
        for frame in (robot.left_sole_frame, robot.right_sole_frame)
    )
    out = estimator.kinematics()
    assert out == estimator._python_kinematics()
    np.testing.assert_allclose(out[0:3], left.translation, atol=1e-14)
    np.testing.assert_allclose(out[3:6], right.translation, atol=1e-14)
    np.testing.assert_allclose(out[12:15], pin.centerOfMass(robot.model, data, q), atol=1e-14)
    for angles, placement in ((out[6:9], left), (out[9:12], right)):
        yaw, roll, pitch = angles
        np.testing.assert_allclose(
            pin.rpy.rpyToMatrix(roll, pitch, yaw), placement.rotation, atol=1e-12
        )


@needs_library
def test_a_reset_restarts_the_cpp_estimator_at_rest_on_its_anchor(robot):
    estimator = CompiledComEstimator(robot, DT)
    for joints, quat, wrenches in wandering_states(robot, 50):
        estimator.update(joints, quat, wrenches)
    q = robot.q_half_sitting
    right = robot.sole_placements(q)[1].translation
    estimator.reset(1, right, q[7:], np.array([1.0, 0.0, 0.0, 0.0]))
    assert estimator.anchor_side == 1
    np.testing.assert_allclose(estimator.com, robot.com(q), atol=1e-12)
    np.testing.assert_array_equal(estimator.com_velocity, 0.0)
