"""Tests of sim.controller.online_steps: a schedule grown from a command not known ahead."""

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.controller.online_steps import OnlineStepping
from sim.planner.basis_choice import BasisChoice
from sim.planner.walker import Walker
from sim.planner.walks import walks_schedule
from sim.runs.lipm import initial_footholds


def drive(segments, duration_s):
    """Walk the LIPM walker online under piecewise-constant v_x segments [(start_s, v_x)]."""
    config = scenarios.load("forward").config
    schedule = walks_schedule(config.timing, [], config.period_s, config.horizon)
    footholds = initial_footholds(schedule, config.hull.stance_width_m)
    walker = Walker(config, BasisChoice().build(16), schedule, footholds, np.zeros((3, 2)))
    online = OnlineStepping(walker)
    for k in range(round(duration_s / config.period_s)):
        t = k * config.period_s
        v_x = [v for start, v in segments if start <= t + 1e-9][-1]
        velocity = np.array([v_x, 0.0, 0.0])
        online.update(t, velocity)
        walker.step(velocity)
    return walker, online


def test_a_command_starts_a_walk_that_stays_ahead_then_a_stop_closes_it():
    walker, _ = drive([(0.0, 0.0), (0.5, 0.2), (3.0, 0.0)], 6.5)
    schedule = walker.schedule
    assert schedule.walk_starts_s.tolist() == pytest.approx([0.5])
    assert schedule.walk_lifts_s[0] == pytest.approx(1.3)  # the gait's initial DS
    # the first step lifting at or after the stop (3.0 s) is the closing one
    closing = int(schedule.walk_first_step[-1] + schedule.walk_steps[-1])
    assert schedule.lift_times_s[closing - 2] == pytest.approx(3.7)
    assert schedule.lift_times_s[closing - 3] < 3.0
    assert closing in schedule.closing_footholds
    assert len(walker.footholds) == schedule.n_footholds
    # it stands: the feet side by side (within the closing step's tolerance), at rest
    feet = walker.footholds[-2:]
    assert abs(feet[0, 0] - feet[1, 0]) <= walker.config.hull.closing_tolerance_m + 1e-9
    assert np.abs(walker.com_state[1]).max() < 0.02


def test_a_command_after_the_closing_step_lifted_waits_until_the_robot_rests():
    walker, _ = drive([(0.0, 0.2), (2.0, 0.0), (2.6, 0.15)], 6.0)
    schedule = walker.schedule
    assert len(schedule.walk_starts_s) == 2
    first_rest_s = schedule.walk_ends_s[0] + schedule.timing.final_transfer_s
    assert schedule.walk_starts_s[1] == pytest.approx(np.ceil(first_rest_s * 10 - 1e-9) / 10)
    # a command before the closing step lifts takes the walk on instead
    joined, _ = drive([(0.0, 0.2), (2.0, 0.0), (2.1, 0.15)], 4.0)
    assert len(joined.schedule.walk_starts_s) == 1
    assert joined.schedule.walk_ends_s[-1] > 4.0 + 1.6


def test_a_walk_it_did_not_start_is_left_as_planned():
    config = scenarios.load("forward").config
    schedule = walks_schedule(config.timing, [], config.period_s, config.horizon)
    footholds = initial_footholds(schedule, config.hull.stance_width_m)
    walker = Walker(config, BasisChoice().build(16), schedule, footholds, np.zeros((3, 2)))
    online = OnlineStepping(walker)
    walker.append_walk(1.0, 4, 0.1)  # recovery steps from standing
    assert not online.update(1.1, np.zeros(3))  # a zero command does not cut it
    assert schedule.walk_steps.tolist() == [4]
    rest_s = schedule.walk_ends_s[-1] + schedule.timing.final_transfer_s
    assert not online.update(rest_s - 0.1, np.array([0.1, 0.0, 0.0]))  # nor extends it
    assert online.update(rest_s, np.array([0.1, 0.0, 0.0]))  # at rest: the command's walk
    assert len(schedule.walk_starts_s) == 2


def test_a_reversal_through_a_zero_command_is_not_a_stop():
    walker, online = drive([(0.0, 0.1)], 2.3)
    steps = walker.schedule.walk_steps.tolist()
    # the ramp passes the command through zero on its way from +0.1 to -0.1
    assert not online.update(2.3, np.zeros(3), np.array([-0.1, 0.0, 0.0]))
    assert walker.schedule.walk_steps.tolist() == steps
    assert online.update(2.3, np.zeros(3), np.zeros(3))  # a zero target: a stop
    assert walker.schedule.walk_steps.tolist() != steps
