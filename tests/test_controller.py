"""Tests of sim.controller.walking: sensor readings in, joint targets out, through typed seams."""

import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.robot.model import load_robot
from sim.runs.full import walking_controller


class Constant:
    """A command source that always asks for the same velocity."""

    def __init__(self, velocity):
        self.velocity = np.asarray(velocity, dtype=float)

    def velocity_at(self, t_s):
        return self.velocity


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def standing_readings(robot):
    """Encoders, IMU and F/T readings of the robot standing still at half-sitting."""
    q = robot.q_half_sitting
    weight = robot.mass_kg * 9.81
    wrenches = np.zeros((2, 6))
    wrenches[:, 2] = weight / 2.0
    return q[7:].copy(), np.array([q[6], *q[3:6]]), wrenches


def test_told_to_stand_the_plan_stands_and_the_feet_stay_down(robot):
    scenario = scenarios.load("stand")
    controller = walking_controller(robot, scenario, BasisChoice().build(16), 0.001)
    joints, quat, wrenches = standing_readings(robot)
    controller.start(robot.sole_placements(robot.q_half_sitting)[0].translation, joints, quat)
    com0 = robot.com(robot.q_half_sitting)[:2]
    centre = controller.footholds[:2, :2].mean(axis=0)
    for n in range(300):
        q = controller.tick(n * 0.001, joints, quat, wrenches)
        # the CoM reference only settles between the feet: it never leaves the box
        # spanned by where it started and the feet's centre
        com = controller.reference.com[0, :2]
        assert np.all(com >= np.minimum(com0, centre) - 1e-4)
        assert np.all(com <= np.maximum(com0, centre) + 1e-4)
        assert controller.reference.in_contact.all()
    assert len(controller.plans) == 3
    assert np.isfinite(q).all()
    assert controller.step_adjustments == 0


def test_the_command_comes_from_the_command_source_not_the_scenario(robot):
    scenario = scenarios.load("forward")
    bases = BasisChoice().build(16)
    joints, quat, wrenches = standing_readings(robot)
    left = robot.sole_placements(robot.q_half_sitting)[0].translation
    plans = {}
    for label, source in (("scenario", scenario), ("backwards", Constant([-0.1, 0.0, 0.0]))):
        controller = walking_controller(robot, scenario, bases, 0.001)
        controller.command = source
        controller.start(left, joints, quat)
        for n in range(2000):
            controller.tick(n * 0.001, joints, quat, wrenches)
        plans[label] = controller.plans[-1]
    # asked to walk backwards, the plan's CoM velocity heads the other way
    assert plans["scenario"].com[:, 1, 0].mean() > 0.05
    assert plans["backwards"].com[:, 1, 0].mean() < -0.02


def test_the_ik_targets_are_the_reference_plus_the_stabilisers_corrections(robot):
    # the Python tick's IkTargets (the C++ tick takes the same numbers in its own buffer,
    # tests/test_ik_native.py: solve_flat against solve)
    scenario = scenarios.load("forward")
    control = dataclasses.replace(scenario.control, ik_backend="python")
    scenario = dataclasses.replace(scenario, control=control)
    controller = walking_controller(robot, scenario, BasisChoice().build(16), 0.001)
    joints, quat, wrenches = standing_readings(robot)
    wrenches[0, 2] += 100.0  # unbalanced: the stabiliser has something to correct
    wrenches[1, 2] -= 100.0
    controller.start(robot.sole_placements(robot.q_half_sitting)[0].translation, joints, quat)
    for n in range(900):
        controller.tick(n * 0.001, joints, quat, wrenches)
    ref, correction, targets = controller.reference, controller.correction, controller.targets
    assert np.allclose(targets.com_m[:2], ref.com[0, :2] + correction.com_offset)
    for side, position in ((0, targets.left_sole_m), (1, targets.right_sole_m)):
        assert position[2] == pytest.approx(ref.sole_pose[side, 2] + correction.foot_height[side])
    assert np.abs(correction.foot_height).max() > 1e-5
