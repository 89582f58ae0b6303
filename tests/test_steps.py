import numpy as np
import pytest

from sim.planner.steps import LEFT, RIGHT, GaitTiming, SupportSchedule
from sim.planner.walks import count_steps, walks_schedule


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


# stop and go: walks separated by standing


def stop_and_go_schedule():
    # walk [1, 4) s, stand, walk [7, 10) s: 4 steps each (closing steps included)
    return walks_schedule(GaitTiming(), [(1.0, 4.0), (7.0, 10.0)], 0.1, 16)


def test_each_walk_counts_its_steps_and_numbering_carries_on():
    schedule = stop_and_go_schedule()
    assert schedule.walk_steps.tolist() == [4, 4] and schedule.n_steps == 8
    assert np.allclose(schedule.lift_times_s, [1.8, 2.6, 3.4, 4.2, 7.8, 8.6, 9.4, 10.2])
    assert np.allclose(schedule.land_times_s[2:], schedule.lift_times_s + 0.7)
    # the feet keep alternating: the second walk swings the foot the closing step stood on
    assert schedule.sides.tolist() == [RIGHT, LEFT] * 5
    assert schedule.closing_footholds == {5, 9}
    assert schedule.end_of_walking_s == pytest.approx(10.9)


def test_between_walks_the_cop_reference_stands_between_the_closed_feet():
    schedule = stop_and_go_schedule()
    for t in np.arange(0.0, 12.0, 0.05):
        assert abs(sum(schedule.centre_weights(t).values()) - 1.0) < 1e-12
    # the closing foot just landed
    assert schedule.centre_weights(4.9) == pytest.approx({4: 1.0, 5: 0.0})
    assert schedule.centre_weights(6.0) == {4: 0.5, 5: 0.5}  # standing
    # the next command comes, and the CoP reference moves onto the first stance foot
    assert schedule.centre_weights(7.0) == pytest.approx({4: 0.5, 5: 0.5})
    assert schedule.centre_weights(7.4) == pytest.approx({4: 0.25, 5: 0.75})
    assert schedule.centre_weights(8.0) == {5: 1.0}  # its first step: SS on foothold 5
    assert schedule.centre_weights(11.5) == {8: 0.5, 9: 0.5}


def test_no_foot_swings_while_standing_between_walks():
    schedule = stop_and_go_schedule()
    for t in np.arange(4.9, 7.8, 0.01):
        assert schedule.swing_foothold(t) == -1 and schedule.in_contact(t) == (True, True)
    assert schedule.swing_foothold(7.85) == 6  # the right foot, from foothold 4
    assert schedule.in_contact(7.85) == (True, False)


def test_the_command_is_followed_until_the_walk_under_way_stands():
    schedule = stop_and_go_schedule()
    # at 4.0 s the first walk's closing step lands at 4.9 s: samples 0..8 are before it
    assert schedule.first_standing_sample(40) == 9
    # standing between walks, the next walk's last landing is beyond the horizon
    assert schedule.first_standing_sample(60) == 16
    assert schedule.first_standing_sample(200) == 0


def test_one_walk_is_the_schedule_it_was():
    one = walks_schedule(GaitTiming(), [(1.0, 4.0)], 0.1, 16)
    assert one.n_steps == count_steps(GaitTiming(), 3.0)
    # bit for bit the single-walk formula: lift j at standing + initial DS + (j - 1) step
    step_s = GaitTiming().step_s
    assert np.array_equal(one.lift_times_s, (1.0 + 0.8) + np.arange(one.n_steps) * step_s)
    assert one.closing_footholds == {one.n_footholds - 1}
    assert walks_schedule(GaitTiming(), [], 0.1, 16).n_steps == 0


def test_a_pause_too_short_to_come_to_rest_keeps_stepping():
    # the first walk rests at 4.9 + 0.4 s; a command at 5.0 s joins it
    joined = walks_schedule(GaitTiming(), [(1.0, 4.0), (5.0, 6.0)], 0.1, 16)
    assert joined.walk_steps.tolist() == [count_steps(GaitTiming(), 5.0)]
    apart = walks_schedule(GaitTiming(), [(1.0, 4.0), (5.3, 6.0)], 0.1, 16)
    assert apart.walk_steps.tolist() == [4, 1]


def test_walks_must_not_overlap():
    with pytest.raises(ValueError):
        SupportSchedule(GaitTiming(), [4, 4], 0.1, 16, [1.0, 5.0])


def test_a_walk_grows_and_is_cut_short_keeping_its_timing_and_sides():
    schedule = walks_schedule(GaitTiming(), [(1.0, 4.0)], 0.1, 16)
    lifts, sides = schedule.lift_times_s.copy(), schedule.sides.copy()
    schedule.resize_last_walk(schedule.n_steps + 3, now_s=2.0)
    assert schedule.n_footholds == len(sides) + 3
    assert np.allclose(np.diff(schedule.lift_times_s), 0.8)  # the gait goes on
    assert np.array_equal(schedule.lift_times_s[: len(lifts)], lifts)
    assert np.all(schedule.sides[2:] != schedule.sides[1:-1])  # still alternating
    assert schedule.walk_ends_s[-1] == pytest.approx(schedule.land_times_s[-1])
    schedule.resize_last_walk(2, now_s=2.0)  # the step lifting at 2.6 closes the walk
    assert schedule.n_steps == 2 and schedule.closing_footholds == {3}
    assert np.array_equal(schedule.sides, sides[:4])
    with pytest.raises(ValueError, match="already lifted"):
        schedule.resize_last_walk(1, now_s=2.7)
