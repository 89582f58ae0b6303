import numpy as np

from sim.planner.steps import LEFT, RIGHT, GaitTiming, SupportSchedule, count_steps


def test_four_seconds_of_walking_take_four_steps_and_a_closing_step():
    assert count_steps(GaitTiming(), 4.0) == 5
    assert count_steps(GaitTiming(), 0.0) == 0


def test_the_right_foot_steps_first_and_feet_alternate():
    schedule = SupportSchedule(GaitTiming(), 5, 0.1, 16)
    assert schedule.sides.tolist() == [RIGHT, LEFT, RIGHT, LEFT, RIGHT, LEFT, RIGHT]
    assert np.allclose(np.diff(schedule.land_times_s[2:]), 0.8)
    assert schedule.land_times_s[2] == 0.8 + 0.7


def test_cop_reference_weights_sum_to_one_and_move_between_feet():
    schedule = SupportSchedule(GaitTiming(), 5, 0.1, 16)
    for t in np.arange(0.0, 6.0, 0.05):
        weights = schedule.centre_weights(t)
        assert abs(sum(weights.values()) - 1.0) < 1e-12
    assert schedule.centre_weights(1.0) == {1: 1.0}  # single support on the first stance foot
    assert schedule.centre_weights(0.0) == {0: 0.5, 1: 0.5}  # standing, between the feet
    assert schedule.centre_weights(10.0) == {5: 0.5, 6: 0.5}  # at rest, between the feet


def test_footholds_freeze_shortly_before_landing():
    schedule = SupportSchedule(GaitTiming(), 5, 0.1, 16)
    # foothold 2 lands at 1.5 s: free at 1.3 s, frozen at 1.4 s
    at_13 = schedule.layout(13)
    at_14 = schedule.layout(14)
    assert at_13.free[at_13.footholds.tolist().index(2)]
    assert not at_14.free[at_14.footholds.tolist().index(2)]


def test_contacts_follow_the_schedule():
    schedule = SupportSchedule(GaitTiming(), 5, 0.1, 16)
    assert schedule.in_contact(0.5) == (True, True)
    assert schedule.in_contact(1.0) == (True, False)  # right foot swinging
    assert schedule.in_contact(1.55) == (True, True)
    assert schedule.in_contact(2.0) == (False, True)
