"""Recovery steps from standing: the stepping foot, and the walk added to the schedule."""

import numpy as np

from sim.controller.recovery import choose_swing_side
from sim.planner.steps import LEFT, RIGHT, GaitTiming, SupportSchedule

FEET = np.array([[0.0, 0.085, 0.0], [0.0, -0.085, 0.0]])  # by side: left, right


def test_the_foot_on_the_side_the_dcm_leaves_steps():
    # whatever the loads: the other foot would have to cross
    loads = np.array([300.0, 600.0])
    assert choose_swing_side(np.array([0.0, 0.2]), FEET, loads, 0.042) == LEFT
    assert choose_swing_side(np.array([0.05, -0.2]), FEET, loads[::-1], 0.042) == RIGHT


def test_the_side_is_read_in_the_feet_frame():
    # feet turned by 90 degrees: the left foot at -x, so a DCM far out along -x is on its side
    turned = np.array([[-0.085, 0.0, np.pi / 2], [0.085, 0.0, np.pi / 2]])
    loads = np.array([600.0, 300.0])
    assert choose_swing_side(np.array([-0.2, 0.0]), turned, loads, 0.042) == LEFT
    assert choose_swing_side(np.array([0.0, 0.2]), turned, loads, 0.042) == RIGHT  # forward


def test_forward_the_less_loaded_foot_steps():
    dcm = np.array([0.15, 0.0])
    assert choose_swing_side(dcm, FEET, np.array([500.0, 400.0]), 0.042) == RIGHT
    assert choose_swing_side(dcm, FEET, np.array([400.0, 500.0]), 0.042) == LEFT


def test_a_recovery_walk_with_short_supports_and_the_chosen_foot_first():
    schedule = SupportSchedule(GaitTiming(), 0, 0.1, 16)
    first = int(schedule.sides[0])
    swapped = schedule.append_walk(1.1, 2, 0.05, 0.3, first_side=1 - first)
    assert swapped
    assert schedule.sides.tolist() == [1 - first, first, 1 - first, first]
    assert np.allclose(schedule.lift_times_s, [1.15, 1.15 + 0.3 + 0.1])
    assert np.allclose(schedule.land_times_s[2:], [1.45, 1.85])
    assert schedule.swing_foothold(1.2) == 2 and schedule.swing_foothold(1.5) == -1
    again = SupportSchedule(GaitTiming(), 0, 0.1, 16)
    assert not again.append_walk(1.1, 2, 0.1, first_side=first)  # already that foot
    assert np.allclose(again.land_times_s[2:], [1.2 + 0.7, 1.2 + 0.8 + 0.7])
