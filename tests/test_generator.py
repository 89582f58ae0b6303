import dataclasses
from functools import cache

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import BadInput
from sim.planner.basis import laguerre, pulse
from sim.planner.basis_choice import BasisChoice
from sim.planner.constraints import SupportPolygon
from sim.planner.generator import PatternGenerator
from sim.planner.plan import Bases
from sim.runs.lipm import simulate_lipm
from sim.runs.results import summarise

SCENARIOS = ("forward", "sidewalk", "turn")
FAMILIES = ("pulse", "haar", "laguerre")
TOL = 1e-6


@cache
def run(name: str, family: str):
    scenario = scenarios.load(name)
    result = simulate_lipm(scenario, BasisChoice(family).build(16), family)
    return result, summarise(result)


def rotation(yaw):
    return np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("family", FAMILIES)
def test_every_plan_keeps_its_cop_in_the_support_polygon(name, family):
    result, _ = run(name, family)
    hx, hy = result.scenario.config.polygon.half_extents_m
    for plan in result.plans:
        layout = result.schedule.layout(plan.k)
        feet = plan.footholds[layout.footholds]
        centre = layout.weights @ feet[:, :2]
        yaw = layout.weights @ feet[:, 2]
        for i in range(len(yaw)):
            local = rotation(yaw[i]).T @ (plan.zmp[i] - centre[i])
            assert abs(local[0]) <= hx + TOL and abs(local[1]) <= hy + TOL, (plan.k, i, local)


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("family", FAMILIES)
def test_every_foothold_lands_inside_the_kinematic_hull(name, family):
    result, _ = run(name, family)
    hull = result.scenario.config.hull
    schedule = result.schedule
    last = schedule.n_footholds - 1
    for plan in result.plans:
        layout = schedule.layout(plan.k)
        for i in layout.footholds[layout.free]:
            p = schedule.predecessor(int(i))
            local = rotation(plan.footholds[p, 2]).T @ (
                plan.footholds[i, :2] - plan.footholds[p, :2]
            )
            lo, hi = hull.bounds(int(schedule.sides[i]), closing=i == last)
            assert np.all(local >= lo - TOL) and np.all(local <= hi + TOL), (plan.k, i, local)
            step_yaw = plan.footholds[i, 2] - plan.footholds[p, 2]
            assert abs(step_yaw) <= hull.max_step_yaw_rad + TOL


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("family", FAMILIES)
def test_walks_at_the_commanded_velocity_and_comes_to_rest(name, family):
    result, summary = run(name, family)
    assert summary["mpc"]["infeasible"] == 0
    errors = [e for e in summary["velocity_error_pct"] if e is not None]
    assert errors, "the scenario commands a velocity"
    for error in errors:
        assert abs(error) < 10.0, summary["velocity_error_pct"]
    if name == "turn":
        assert summary["velocity_error_pct"][2] is not None
    # at rest in double support at the end
    assert summary["final_com_speed_m_s"] < 0.01
    assert result.trajectory["contact"][-1].tolist() == [True, True]
    com = result.trajectory["com"][-1, :2]
    feet = result.trajectory["footsteps"][-2:, 1:3]
    assert np.linalg.norm(com - feet.mean(axis=0)) < 0.03


def test_footholds_alternate_sides_and_follow_the_turn():
    result, _ = run("turn", "pulse")
    steps = result.trajectory["footsteps"]  # t_land, x, y, yaw
    sides = result.trajectory["footstep_side"]
    assert np.all(sides[1:] != sides[:-1])
    yaws = steps[:, 3]
    assert np.all(np.diff(yaws) >= -1e-9) and yaws[-1] > 0.5  # 0.2 rad/s for 4 s
    # each foot lies on its own side of the one before it, in that foot's frame
    for prev, cur, side in zip(steps[1:-1], steps[2:], sides[2:], strict=True):
        lateral = (rotation(prev[3]).T @ (cur[1:3] - prev[1:3]))[1]
        assert lateral > 0 if side == 0 else lateral < 0


def test_laguerre_with_zero_pole_and_n_equal_horizon_plans_like_pulse():
    scenario = scenarios.load("turn")
    as_pulse = Bases(pulse(16), pulse(16), pulse(16))
    as_laguerre = Bases(laguerre(16, 0.0, 16), laguerre(16, 0.0, 16), laguerre(16, 0.0, 16))
    a = simulate_lipm(scenario, as_pulse)
    b = simulate_lipm(scenario, as_laguerre)
    for pa, pb in zip(a.plans, b.plans, strict=True):
        assert np.max(np.abs(pa.com_jerk - pb.com_jerk)) < 1e-9
        assert np.max(np.abs(pa.footholds - pb.footholds)) < 1e-9
    assert np.max(np.abs(a.trajectory["com"] - b.trajectory["com"])) < 1e-9


def test_an_impossible_support_polygon_is_counted_as_infeasible_not_a_crash():
    scenario = scenarios.load("forward")
    tiny = SupportPolygon(sole_length_m=0.02, sole_width_m=0.02, margin_m=0.0)
    narrow_hull = dataclasses.replace(scenario.config.hull, forward_max_m=0.01, forward_min_m=-0.01)
    scenario = dataclasses.replace(
        scenario, config=dataclasses.replace(scenario.config, polygon=tiny, hull=narrow_hull)
    )
    result = simulate_lipm(scenario, BasisChoice("pulse").build(16))
    summary = summarise(result)
    assert summary["mpc"]["solves"] == 60
    assert summary["mpc"]["infeasible"] > 0
    assert np.all(np.isfinite(result.trajectory["com"]))


def test_a_long_horizon_walks_at_the_commanded_velocity():
    # a mean over all 32 samples reached past the last step and walked 18 % too fast
    scenario = scenarios.load("forward")
    config = dataclasses.replace(scenario.config, horizon=32)
    scenario = dataclasses.replace(scenario, config=config)
    result = simulate_lipm(scenario, BasisChoice("pulse", ("x", "y")).build(32))
    summary = summarise(result)
    assert summary["mpc"]["infeasible"] == 0
    assert abs(summary["velocity_error_pct"][0]) < 10.0, summary["velocity_error_pct"]


def test_laguerre_10_plans_a_64_sample_horizon_within_the_support_polygon():
    # with CoP rows at all 64 samples, 10 Laguerre functions cannot meet them (infeasible
    # from N_p = 32 on); rows over the first 1.6 s keep every solve feasible
    scenario = scenarios.load("forward")
    config = dataclasses.replace(scenario.config, horizon=64)
    scenario = dataclasses.replace(scenario, config=config)
    bases = BasisChoice("laguerre", ("x", "y"), laguerre_pole=0.5).build(64)
    assert bases.x.n_inputs == 10
    result = simulate_lipm(scenario, bases)
    summary = summarise(result)
    assert summary["mpc"]["infeasible"] == 0
    assert abs(summary["velocity_error_pct"][0]) < 15.0, summary["velocity_error_pct"]
    hx, hy = config.polygon.half_extents_m
    for plan in result.plans:
        layout = result.schedule.layout(plan.k)
        feet = plan.footholds[layout.footholds]
        centre = layout.weights @ feet[:, :2]
        for i in range(config.cop_samples):  # the constrained window
            local = plan.zmp[i] - centre[i]  # walking straight: yaw 0
            assert abs(local[0]) <= hx + TOL and abs(local[1]) <= hy + TOL, (plan.k, i, local)


def test_each_command_segment_gets_its_own_velocity_error():
    # forward then sideways: one window over both means little; each segment has its own
    scenario = scenarios.load("forward")
    two = (
        scenarios.CommandSegment(0.0, 4.0, (0.2, 0.0, 0.0)),
        scenarios.CommandSegment(4.0, 8.0, (0.0, 0.1, 0.0)),
    )
    scenario = dataclasses.replace(scenario, commands=two, duration_s=10.0)
    summary = summarise(simulate_lipm(scenario, BasisChoice("pulse").build(16)))
    forward, sideways = summary["segments"]
    assert forward["window_s"] == pytest.approx([2.4, 4.0])  # one gait cycle, 1.6 s
    assert sideways["window_s"] == pytest.approx([6.4, 8.0])
    assert abs(forward["velocity_error_pct"][0]) < 10.0, forward
    assert forward["velocity_error_pct"][1] is None
    assert abs(sideways["velocity_error_pct"][1]) < 10.0, sideways
    assert sideways["velocity_error_pct"][0] is None


def test_a_late_command_starts_stepping_when_it_comes_not_before():
    scenario = scenarios.load("forward")
    late = (scenarios.CommandSegment(2.0, 6.0, (0.2, 0.0, 0.0)),)
    scenario = dataclasses.replace(scenario, commands=late, duration_s=7.0)
    result = simulate_lipm(scenario, BasisChoice("pulse").build(16))
    timing = scenario.config.timing
    first_landing = result.trajectory["footsteps"][2, 0]
    assert first_landing == pytest.approx(2.0 + timing.initial_double_support_s + 0.7)
    com = result.trajectory["com"]
    t = result.trajectory["t"]
    # still until the horizon (1.6 s) reaches the weight shift at 2 s, then a slow lead-in
    assert np.abs(com[t < 0.4, :2] - com[0, :2]).max() < 1e-9
    assert np.abs(com[t < 1.2, :2] - com[0, :2]).max() < 1e-3
    assert abs(summarise(result)["velocity_error_pct"][0]) < 10.0


def test_a_held_swing_foothold_is_planned_where_held_or_at_the_nearest_hull_point():
    scenario = scenarios.load("forward")
    walk = simulate_lipm(scenario, BasisChoice("pulse").build(16))
    k = 29  # mid single support on foothold 3; foothold 4 swings, lands at 3.1 s
    before = walk.plans[k - 1]
    generator = PatternGenerator(scenario.config, BasisChoice("pulse").build(16), walk.schedule)
    command = scenario.horizon_command(k, scenario.config.horizon)
    args = (k, before.com[0], np.zeros(3), before.footholds, command)
    free = generator.solve(*args)
    moved = free.footholds[4, :2] + (0.03, -0.06)
    held = generator.solve(*args, hold=(4, moved))
    assert np.allclose(held.footholds[4, :2], moved, atol=TOL)
    assert np.abs(held.footholds[5, 1] - free.footholds[5, 1]) > 0.01  # the next step follows
    stance = before.footholds[3]
    too_far = generator.solve(*args, hold=(4, stance[:2] + (0.5, -0.2)))
    assert too_far.stats.feasible
    hull = scenario.config.hull
    assert too_far.footholds[4, 0] == pytest.approx(stance[0] + hull.forward_max_m, abs=1e-5)
    assert too_far.footholds[4, 1] == pytest.approx(stance[1] - 0.2, abs=1e-5)


def test_footholds_in_any_memory_order_plan_the_same_and_a_bad_shape_is_refused():
    scenario = scenarios.load("turn")
    bases = BasisChoice("laguerre").build(16)
    walk = simulate_lipm(scenario, bases)
    k = 29
    before = walk.plans[k - 1]
    command = scenario.horizon_command(k, scenario.config.horizon)
    plans = []
    for footholds in (before.footholds, np.asfortranarray(before.footholds)):
        generator = PatternGenerator(scenario.config, bases, walk.schedule)
        plans.append(generator.solve(k, before.com[0], np.zeros(3), footholds, command))
    c_order, f_order = plans
    assert np.array_equal(c_order.footholds, f_order.footholds)
    assert not np.array_equal(c_order.footholds[4], before.footholds[4])  # it was planned
    with pytest.raises(BadInput, match="n_footholds, 3"):
        generator.solve(k, before.com[0], np.zeros(3), before.footholds[:, :2], command)


def test_a_command_past_the_last_landing_is_not_followed():
    scenario = scenarios.load("forward")
    bases = BasisChoice("pulse").build(16)
    walk = simulate_lipm(scenario, bases)
    last_landing = walk.schedule.end_of_walking_s
    k = 38  # the horizon reaches past the last landing (4.7 s)
    assert (k + scenario.config.horizon) * scenario.config.period_s > last_landing + 0.5
    before = walk.plans[k - 1]
    held = scenario.horizon_command(k, scenario.config.horizon)
    assert held[:, 0].min() > 0.1  # the command is still on, held over the horizon
    stopped = held.copy()
    times = (k + 1 + np.arange(len(held))) * scenario.config.period_s
    stopped[times > last_landing + 1e-9] = 0.0
    plans = []
    for command in (held, stopped):
        generator = PatternGenerator(scenario.config, bases, walk.schedule)
        plans.append(generator.solve(k, before.com[0], np.zeros(3), before.footholds, command))
    assert np.array_equal(plans[0].com_jerk, plans[1].com_jerk)
    # and the last step before the stop is not much faster than the command
    x = walk.trajectory["com"][:, 0]
    assert (x[3999] - x[3200]) / 0.8 < 1.09 * 0.2


def test_a_foothold_whose_stance_foot_is_still_free_cannot_be_held():
    scenario = scenarios.load("forward")
    walk = simulate_lipm(scenario, BasisChoice("pulse").build(16))
    k = 29  # foothold 4 swings; foothold 5 steps from it, so 5's stance is free
    before = walk.plans[k - 1]
    generator = PatternGenerator(scenario.config, BasisChoice("pulse").build(16), walk.schedule)
    command = scenario.horizon_command(k, scenario.config.horizon)
    with pytest.raises(ValueError, match="stance foot is not fixed"):
        generator.solve(k, before.com[0], np.zeros(3), before.footholds, command, hold=(5, (1, 0)))


def test_cost_orthonormal_coordinates_plan_the_same_in_fewer_iterations():
    scenario = scenarios.load("forward")
    runs = {}
    # proxsuite's iterations: without the active-set guess, which (with H's Cholesky factor,
    # the C kernel's) settles the long horizon in one pass in either coordinates
    proxsuite_alone = dataclasses.replace(scenario.config.solver, guess_active_set=False)
    for orthonormal in (False, True):
        config = dataclasses.replace(
            scenario.config, horizon=64, cost_orthonormal=orthonormal, solver=proxsuite_alone
        )
        case = dataclasses.replace(scenario, config=config, duration_s=3.0)
        runs[orthonormal] = simulate_lipm(case, BasisChoice("pulse", ("x", "y")).build(64))
    plain, orthonormal = runs[False].plans, runs[True].plans
    pairs = zip(plain, orthonormal, strict=True)
    jerks = [np.abs(a.com_jerk[0] - b.com_jerk[0]).max() for a, b in pairs]
    assert max(jerks) < 1e-4  # m/s³, against jerks up to 18 m/s³: solver tolerance
    iterations = [np.median([p.stats.iterations for p in plans]) for plans in (plain, orthonormal)]
    assert iterations[1] <= iterations[0] / 3, iterations
