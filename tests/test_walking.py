"""Full-body walking in MuJoCo: the robot must walk, not only the LIPM."""

import dataclasses
from functools import cache

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.controller.stabiliser import StabiliserConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.runs.results import summarise


@cache
def walk(name: str, family: str = "pulse", stabilised: bool = True):
    result = simulate_full(
        scenarios.load(name),
        BasisChoice(family).build(16),
        family,
        StabiliserConfig(enabled=stabilised),
    )
    return result, summarise(result)


@pytest.mark.parametrize("name", ["forward", "sidewalk"])
def test_talos_walks_the_scenario_without_falling(name):
    result, summary = walk(name)
    assert not summary["fell"] and summary["sim_time_s"] == pytest.approx(6.0)
    for error in summary["velocity_error_pct"]:
        if error is not None:
            assert abs(error) < 15.0, summary["velocity_error_pct"]
    low, high = summary["base_height_m"]
    assert 0.95 < low and high < 1.10
    assert summary["max_tilt_deg"] < 5.0
    assert summary["max_stance_slip_m"] < 0.01
    # the measured ZMP stays in the support polygon (1 mm of numerical slack)
    assert summary["worst_zmp_margin_m"] > -0.001
    assert summary["mpc"]["infeasible"] == 0


def test_sidewalking_the_landing_foot_takes_its_load_in_double_support():
    # the stance ankle's roll lifted the landing foot off the ground for 0.15 s of a
    # planned double support; the ZMP rode the stance sole's edge (-0.1 mm) and the base
    # tilted 3.3 degrees. The stabiliser now lowers a landing foot that bears nothing.
    _, summary = walk("sidewalk")
    assert summary["worst_zmp_margin_m"] > 0.003
    assert summary["max_tilt_deg"] < 2.5


def test_the_feet_land_where_the_plan_put_them():
    result, _ = walk("forward")
    traj = result.trajectory
    for (t_land, x, y, _), side in zip(
        traj["footsteps"][2:], traj["footstep_side"][2:], strict=True
    ):
        i = int(round((t_land + 0.2) * 1000))  # settled, 0.2 s after touchdown
        sole = traj["left_sole" if side == 0 else "right_sole"][i, :2]
        assert np.linalg.norm(sole - (x, y)) < 0.03, (t_land, sole, (x, y))


def test_without_the_stabiliser_the_same_walk_does_worse():
    _, on = walk("forward")
    off_result, off = walk("forward", stabilised=False)
    worse = off["fell"] or off["max_stance_slip_m"] > 2 * on["max_stance_slip_m"]
    assert worse, (on, off)


def test_ground_truth_and_odometry_estimation_walk_alike():
    scenario = dataclasses.replace(
        scenarios.load("forward"), control=ControlConfig(estimation="ground_truth")
    )
    truth = summarise(simulate_full(scenario, BasisChoice("pulse").build(16)))
    _, odometry = walk("forward")
    assert not truth["fell"]
    assert abs(truth["velocity_error_pct"][0] - odometry["velocity_error_pct"][0]) < 2.0


def test_a_long_turn_past_pi_keeps_walking_where_the_feet_really_land(tmp_path):
    """12 s at 0.3 rad/s: the heading passes pi, and 15 landings' errors would add up."""
    scenario = dataclasses.replace(
        scenarios.load("turn"),
        duration_s=12.0,
        commands=(scenarios.CommandSegment(0.0, 12.0, (0.1, 0.0, 0.3)),),
    )
    result = simulate_full(scenario, BasisChoice("pulse").build(16))
    summary = summarise(result)
    assert not result.fell and result.trajectory["waist_yaw"][-1] > np.pi
    assert summary["max_stance_slip_m"] < 0.01
    assert abs(summary["velocity_error_pct"][2]) < 5.0


def test_turning_in_place_at_the_limit_the_soles_stay_a_centimetre_apart():
    from sim.runs.clearance import sole_distance_m

    limit = scenarios.velocity_limits(scenarios.load("turn").config)[2]
    scenario = dataclasses.replace(
        scenarios.load("turn"),
        duration_s=4.0,
        commands=(scenarios.CommandSegment(0.0, 3.0, (0.0, 0.0, -limit)),),
    )
    result = simulate_full(scenario, BasisChoice("pulse").build(16))
    assert not result.fell
    assert sole_distance_m(result.trajectory).min() >= 0.01
