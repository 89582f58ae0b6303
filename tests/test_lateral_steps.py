"""Lateral pushes while walking: a lift waits after an inward push; an outward push is timed."""

from types import SimpleNamespace

import numpy as np
import pytest

from sim.controller.lateral_steps import LiftHold, next_lift, pushed_outward
from sim.planner.steps import RIGHT, GaitTiming, SupportSchedule


def test_a_delayed_lift_lengthens_the_double_support_before_it():
    schedule = SupportSchedule(GaitTiming(), 4, 0.1, 16)
    before_lands, before_lifts = schedule.land_times_s.copy(), schedule.lift_times_s.copy()
    # step 2 lands foothold 3 at 2.3 s, step 3 lifts at 2.4 s: lift it 0.2 s later
    assert schedule.delay_lift(3, 0.2) == pytest.approx(0.2)
    assert schedule.land_times_s[:4].tolist() == before_lands[:4].tolist()
    assert np.allclose(schedule.land_times_s[4:], before_lands[4:] + 0.2)
    assert schedule.lift_times_s[:2].tolist() == before_lifts[:2].tolist()
    assert np.allclose(schedule.lift_times_s[2:], before_lifts[2:] + 0.2)
    # the double support lasts 0.3 s: halfway through at 2.45 s, no foot swinging at 2.55 s
    assert schedule.centre_weights(2.45) == pytest.approx({2: 0.5, 3: 0.5})
    assert schedule.swing_foothold(2.55) == -1 and schedule.swing_foothold(2.65) == 4
    assert schedule.walk_ends_s[0] == pytest.approx(before_lands[-1] + 0.2)


def test_the_next_lift_waits_only_for_a_dcm_error_towards_the_lifting_foot():
    schedule = SupportSchedule(GaitTiming(), 4, 0.1, 16)
    footholds = np.zeros((schedule.n_footholds, 3))
    footholds[:, 1] = np.where(schedule.sides == RIGHT, -0.085, 0.085)
    walker = SimpleNamespace(schedule=schedule, footholds=footholds, delay_lift=schedule.delay_lift)
    hold = LiftHold(max_delay_s=0.2, threshold_m=0.03, period_s=0.1)
    assert next_lift(schedule, 2.3) == 3 and schedule.sides[4] == RIGHT  # lifts the right foot
    assert next_lift(schedule, 2.0) == 0  # a foot swings
    # the DCM error towards the left stance foot's side (+y), or within the band: no wait
    beyond = np.array([0.0, -0.09])  # the DCM past the right foot's centre line
    assert not hold.before_solve(walker, 2.3, np.array([0.0, 0.05]), beyond)
    assert not hold.before_solve(walker, 2.3, np.array([0.3, -0.02]), beyond)
    # the error towards the right foot but the DCM between the feet: it lifts and steps
    assert not hold.before_solve(walker, 2.3, np.array([0.0, -0.05]), np.array([0.0, -0.08]))
    # pushed forward too: waiting would let the robot run on, so it steps
    assert not hold.before_solve(walker, 2.3, np.array([0.05, -0.05]), beyond)
    assert schedule.lift_times_s[2] == pytest.approx(2.4)
    # both towards the right foot, the one that lifts (its lift would leave the CoP on the
    # left foot, on the far side of the DCM): each sample waits one period, up to 0.2 s
    for t in (2.3, 2.4, 2.5, 2.6):
        hold.before_solve(walker, t, np.array([0.0, -0.05]), beyond)
    assert schedule.lift_times_s[2] == pytest.approx(2.6)
    assert schedule.lift_delays_s == {3: pytest.approx(0.2)} and hold.delayed_steps == {3}


def test_a_push_counts_as_outward_only_away_from_the_stance_foot_more_than_along_it():
    schedule = SupportSchedule(GaitTiming(), 4, 0.1, 16)
    footholds = np.zeros((schedule.n_footholds, 3))
    footholds[:, 1] = np.where(schedule.sides == RIGHT, -0.085, 0.085)
    swinging = 4  # the right foot swings, the left (foothold 3) stands
    assert schedule.sides[swinging] == RIGHT and schedule.sides[swinging - 1] != RIGHT
    assert pushed_outward(schedule, footholds, swinging, np.array([0.0, -0.05]))  # right
    assert pushed_outward(schedule, footholds, swinging, np.array([0.03, -0.05]))
    assert not pushed_outward(schedule, footholds, swinging, np.array([0.0, 0.05]))  # inward
    assert not pushed_outward(schedule, footholds, swinging, np.array([0.06, -0.05]))  # forward
    assert not pushed_outward(schedule, footholds, swinging, np.array([-0.06, -0.05]))
    # the left foot swinging from a right stance foot: outward is its left
    assert pushed_outward(schedule, footholds, swinging + 1, np.array([0.0, 0.05]))
    assert not pushed_outward(schedule, footholds, swinging + 1, np.array([0.0, -0.05]))
    # the stance foot turned by 90 degrees: its right is +x
    footholds[swinging - 1, 2] = np.pi / 2
    assert pushed_outward(schedule, footholds, swinging, np.array([0.05, 0.0]))
    assert not pushed_outward(schedule, footholds, swinging, np.array([0.0, -0.05]))
