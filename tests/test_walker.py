"""Tests of sim.planner.walker: the reference state the LIPM loop and the controller share."""

import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.planner.config import GeneratorConfig
from sim.planner.lipm import axis_state_at, integrate, state_at
from sim.planner.steps import LEFT, SupportSchedule
from sim.planner.walker import Walker
from sim.planner.walks import walking_schedule
from sim.runs.lipm import initial_footholds, simulate_lipm


def make_walker(name="forward"):
    scenario = scenarios.load(name)
    config = scenario.config
    schedule = walking_schedule(
        config.timing, scenario.walking_from_s, scenario.walking_until_s, config.period_s, 16
    )
    footholds = initial_footholds(schedule, config.hull.stance_width_m)
    walker = Walker(config, BasisChoice().build(16), schedule, footholds, np.zeros((3, 2)))
    return scenario, walker


def test_state_at_is_the_cubic_of_integrate():
    state = np.array([[0.1, -0.2], [0.3, 0.05], [-1.0, 2.0]])
    jerk = np.array([4.0, -3.0])
    out = np.zeros((3, 2))
    for tau in (0.0, 0.013, 0.1):
        assert np.allclose(state_at(state, jerk, tau, out), integrate(state, jerk, [tau])[0])


def test_axis_state_at_is_state_at_bit_for_bit():
    rng = np.random.default_rng(3)
    out = np.zeros((3, 2))
    for _ in range(200):
        state, jerk, tau = rng.normal(size=(3, 2)), rng.normal(size=2) * 10.0, rng.uniform(0, 0.1)
        expected = state_at(state, jerk, tau, out)
        for axis in (0, 1):
            c, v, a = state[:, axis].tolist()
            floats = axis_state_at(c, v, a, float(jerk[axis]), tau)
            assert np.array_equal(floats, expected[:, axis])


def test_com_at_is_the_committed_cubic_bit_for_bit():
    scenario, walker = make_walker()
    out, expected = np.zeros((3, 2)), np.zeros((3, 2))
    for k in range(8):
        plan = walker.step(scenario.velocity_at(k * walker.period_s))
        for i in range(1, 100, 7):
            t = k * walker.period_s + i * 0.001
            tau = t - k * walker.period_s
            state_at(plan.start_com, plan.com_jerk[0], tau, expected)
            assert np.array_equal(walker.com_at(t, out), expected)
            yaw = state_at(plan.start_yaw, plan.yaw.jerk[0], tau, np.zeros(3))[0]
            assert walker.yaw_at(t) == yaw


def test_a_step_follows_the_plans_first_jerk_for_one_sample():
    scenario, walker = make_walker()
    period = walker.period_s
    for k in range(12):
        before = walker.com_state.copy()
        plan = walker.step(scenario.velocity_at(k * period))
        assert walker.k == k + 1
        assert np.array_equal(plan.start_com, before)
        # the next state is the plan's own first predicted state
        assert np.allclose(walker.com_state, plan.com[0], atol=1e-12)
        assert np.allclose(walker.yaw_state[:2], (plan.yaw.yaw[0], plan.yaw.yaw_rate[0]))


def test_the_reference_between_samples_joins_the_samples():
    scenario, walker = make_walker("turn")
    period, out = walker.period_s, np.zeros((3, 2))
    for k in range(20):
        walker.step(scenario.velocity_at(k * period))
        t0 = (walker.k - 1) * period
        assert np.array_equal(walker.com_at(t0, out), walker.plans[-1].start_com)
        assert np.allclose(walker.com_at(t0 + period, out), walker.com_state, atol=1e-12)
        assert walker.yaw_at(t0 + period) == pytest.approx(walker.yaw_state[0], abs=1e-12)


def test_solve_without_commit_leaves_the_state_alone_and_a_resolve_is_the_same_plan():
    scenario, walker = make_walker()
    for k in range(10):
        walker.step(scenario.velocity_at(k * walker.period_s))
    state, footholds = walker.com_state.copy(), walker.footholds.copy()
    first = walker.solve(scenario.velocity_at(1.0))
    again = walker.solve(scenario.velocity_at(1.0))
    assert walker.k == 10
    assert np.array_equal(walker.com_state, state) and np.array_equal(walker.footholds, footholds)
    assert np.allclose(first.com_jerk, again.com_jerk, atol=1e-9)


def test_the_lipm_run_is_the_walker_stepped_on_the_scenarios_command():
    scenario, walker = make_walker()
    result = simulate_lipm(scenario, BasisChoice().build(16))
    for k, plan in enumerate(result.plans[:15]):
        mine = walker.step(scenario.velocity_at(k * walker.period_s))
        assert np.array_equal(mine.com_jerk, plan.com_jerk)


def test_the_dcm_error_is_zero_on_the_reference_and_follows_a_velocity_error():
    scenario, walker = make_walker()
    assert np.array_equal(walker.dcm_error(np.zeros(3), np.zeros(3)), np.zeros(2))  # no plan yet
    walker.step(scenario.velocity_at(0.0))
    com = np.array([*walker.com_state[0], 0.0])
    velocity = np.array([*walker.com_state[1], 0.0])
    assert np.allclose(walker.dcm_error(com, velocity), 0.0)
    velocity[1] += 0.1
    assert np.allclose(walker.dcm_error(com, velocity), (0.0, 0.1 / walker.omega))


def pushed_stand_walker():
    """A walker standing 1.1 s, then restarted at 0.35 m/s forward with a capture walk."""
    config = GeneratorConfig()
    schedule = SupportSchedule(config.timing, 0, config.period_s, config.horizon)
    feet = np.array([[0.0, -0.085, 0.0], [0.0, 0.085, 0.0]])
    walker = Walker(config, BasisChoice("pulse").build(16), schedule, feet, np.zeros((3, 2)))
    for _ in range(11):
        walker.step(np.zeros(3))
    walker.restart_com(np.array([0.03, 0.0]), np.array([0.35, 0.0]))
    walker.append_walk(1.1, 2, 0.1, 0.3, first_side=LEFT)
    return walker


def test_a_further_reaching_hull_catches_what_the_gaits_cannot():
    walker = pushed_stand_walker()
    hull = walker.config.hull
    assert not walker.solve(np.zeros(3)).stats.feasible  # 0.22 m forward is too short
    walker.use_hull(dataclasses.replace(hull, forward_max_m=0.35, forward_min_m=-0.24))
    plan = walker.solve(np.zeros(3))
    assert plan.stats.feasible
    assert hull.forward_max_m < plan.footholds[2, 0] <= 0.35 + 1e-9  # the left foot, further
    walker.use_hull(hull)  # back to the gait's generator
    assert not walker.solve(np.zeros(3)).stats.feasible
