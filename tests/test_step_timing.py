"""Step timing adaptation: the schedule, the swing and the decision of when to land."""

import dataclasses

import numpy as np
import pytest

from sim.controller.step_timing import TimingLimits, decide_landing
from sim.controller.swing import SwingConfig, SwingFoot
from sim.planner.constraints import FootHull
from sim.planner.steps import RIGHT, GaitTiming, SupportSchedule

OMEGA = np.sqrt(9.81 / 0.87)


def test_a_retimed_landing_moves_the_rest_of_the_walk_and_keeps_its_durations():
    schedule = SupportSchedule(GaitTiming(), 5, 0.1, 16)
    before = schedule.land_times_s.copy()
    layout = schedule.layout(22)  # cached, then dropped by the retime
    # step 2 lifts at 1.6 s and lands foothold 3 at 2.3 s: land it 0.2 s sooner
    assert schedule.retime_landing(3, 2.1) == pytest.approx(-0.2)
    assert schedule.land_times_s[:3].tolist() == before[:3].tolist()
    assert np.allclose(schedule.land_times_s[3:], before[3:] - 0.2)
    assert schedule.lift_times_s[1] == pytest.approx(1.6)  # its own lift stays
    assert np.allclose(np.diff(schedule.lift_times_s[1:]), [0.6, 0.8, 0.8])
    assert schedule.swing_foothold(2.05) == 3 and schedule.swing_foothold(2.15) == -1
    assert schedule.centre_weights(2.15) == pytest.approx({2: 0.5, 3: 0.5})  # DS of 0.1 s
    assert schedule.centre_weights(2.25) == {3: 1.0}  # the next step's single support
    assert schedule.layout(22) is not layout
    assert schedule.walk_ends_s[0] == pytest.approx(before[-1] - 0.2)


def test_a_landing_is_not_delayed_into_the_next_walk():
    # walks at 0 s (2 steps) and 5 s; the first comes to rest at 2.3 + 0.4 s
    schedule = SupportSchedule(GaitTiming(), [2, 1], 0.1, 16, [0.0, 5.0])
    assert schedule.retime_landing(3, 9.0) == pytest.approx(5.0 - 2.7)


def test_a_retimed_swing_stays_continuous_and_lands_at_its_new_time():
    cfg = SwingConfig()
    swing = SwingFoot(cfg, 1.0, 1.7, np.array([0.0, -0.1, 0.0]))
    swing.retarget(1.0, np.array([0.2, -0.1, 0.0]))
    z0, _ = swing.height(1.3)
    pose0, vel0, _ = swing.horizontal(1.3)
    swing.retime(1.3, 1.5)
    assert swing.land_s == 1.5
    z1, _ = swing.height(1.3)
    pose1, vel1, _ = swing.horizontal(1.3)
    assert z1 == pytest.approx(z0) and np.allclose(pose0, pose1) and np.allclose(vel0, vel1)
    z, dz = swing.height(1.5)
    assert abs(z) < 1e-9 and dz < 0.0  # on the ground at the new land time, descending
    pose, vel, _ = swing.horizontal(1.5 - cfg.flat_s)
    assert np.allclose(pose, [0.2, -0.1, 0.0]) and np.allclose(vel, 0.0)
    assert swing.phase(1.5) == pytest.approx(1.0)


def decide(excess, stance=(0.4, 0.085, 0.0), side=RIGHT, remaining_s=0.35):
    stance = np.array(stance)
    planned = np.array([0.55, -0.065, 0.0]) if side == RIGHT else np.array([0.55, 0.235, 0.0])
    return decide_landing(
        TimingLimits(),
        OMEGA,
        2.0,
        np.array(excess, dtype=float),
        np.array([0.42, 0.04]),
        stance,
        planned,
        side,
        FootHull(),
        np.array([0.45, planned[1]]),
        0.05,
        remaining_s,
        0.7 - remaining_s,
    )


def test_without_a_dcm_error_beyond_the_band_the_plan_is_kept():
    decision = decide([0.0, 0.0])
    assert decision.remaining_s == pytest.approx(0.35)
    assert np.allclose(decision.target_xy, [0.55, -0.065]) and decision.unreachable_m < 1e-12


def test_an_inward_push_lands_the_swing_foot_at_once_without_crossing_the_stance_foot():
    # standing on the left foot, pushed towards it (+y): the right foot cannot follow
    decision = decide([0.0, 0.08])
    limits = TimingLimits()
    assert decision.remaining_s == pytest.approx(
        max(limits.min_remaining_s, limits.min_single_support_s - 0.35)
    )
    # the right foot stays the hull's inner width to the right of the left one
    assert 0.085 - decision.target_xy[1] >= FootHull().width_min_m - 1e-9
    assert decision.unreachable_m > 0.0


def test_a_forward_push_beyond_reach_lands_sooner_and_shorter():
    decision = decide([0.15, 0.0])
    assert decision.remaining_s < 0.35
    lo, hi = FootHull().bounds(RIGHT, closing=False)
    assert decision.target_xy[0] - 0.4 <= hi[0] + 1e-9  # within the hull
    assert lo[1] - 1e-9 <= decision.target_xy[1] - 0.085 <= hi[1] + 1e-9


def test_a_descending_swing_is_never_landed_later():
    # 0.1 s before touchdown (past the apex), pushed backward beyond what the foot can
    # still reach: a later landing would reach further, but the foot would skim the floor
    late = decide([-0.06, 0.0], remaining_s=0.1)
    assert late.remaining_s <= 0.1 + 1e-9
    # the same push before the apex may be answered later
    early = decide([-0.06, 0.0], remaining_s=0.45)
    assert early.remaining_s >= 0.45 - 1e-9


def test_the_swing_reaches_further_along_the_stance_foot_than_across_it():
    forward = dataclasses.replace(TimingLimits(), swing_forward_speed_m_s=1.0)
    stance, swing = np.array([0.4, 0.085, 0.0]), np.array([0.45, -0.065])
    kwargs = dict(omega=OMEGA, gain=2.0, xi_ref=np.array([0.42, 0.04]), stance=stance)
    target = np.array([0.55, -0.065, 0.0])
    for excess, axis in (([0.2, 0.0], 0), ([0.0, -0.2], 1)):
        reach = {}
        for name, limits in (("same", TimingLimits()), ("forward", forward)):
            decision = decide_landing(
                limits,
                excess_m=np.array(excess),
                planned=target,
                side=RIGHT,
                hull=FootHull(),
                swing_xy=swing,
                flat_s=0.05,
                remaining_s=0.2,
                elapsed_s=0.5,
                **kwargs,
            )
            reach[name] = abs(decision.target_xy[axis] - swing[axis])  # travelled
        if axis == 0:
            assert reach["forward"] > reach["same"] + 0.04  # 0.5 m/s more for 0.1 s
        else:
            assert reach["forward"] == pytest.approx(reach["same"])  # across: unchanged
