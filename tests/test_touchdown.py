"""Tests of landing on contact: the detector, the swing foot and the references with a fake
contact signal (early: the foot stops and is stance; late: it keeps descending to a bound;
never during the lift)."""

import numpy as np
import pytest

from sim.controller.contact import ContactConfig, ContactDetector
from sim.controller.references import ReferenceInterpolator
from sim.controller.swing import SwingConfig, SwingFoot
from test_walker import make_walker


def test_the_detector_needs_several_ticks_above_the_threshold():
    detector = ContactDetector(ContactConfig(force_n=30.0, ticks=3))
    seen = [bool(detector.update(np.array([f, 0.0]))[0]) for f in (40, 40, 0, 40, 40, 40, 40)]
    assert seen == [False, False, False, False, False, True, True]


def test_the_detector_ignores_sensor_noise_on_an_unloaded_foot():
    rng = np.random.default_rng(0)
    detector = ContactDetector()
    assert not any(detector.update(rng.normal(0.0, 5.0, 2)).any() for _ in range(20000))


def test_a_swing_foot_that_touches_down_stops_where_it_is():
    swing = SwingFoot(SwingConfig(), 0.0, 0.7, np.zeros(3))
    swing.retarget(0.0, np.array([0.2, 0.0, 0.0]))
    swing.touch_down(0.65)
    pose, z = swing.horizontal(0.65)[0], swing.height(0.65)[0]
    swing.retarget(0.66, np.array([0.3, 0.1, 0.0]))  # the plan moving the target: no effect
    for t in (0.66, 0.7, 0.9):
        assert np.allclose(swing.horizontal(t)[0], pose)
    # stopped a few mm up (the landing speed), then blended down to the planned ground
    assert 0.002 < z < 0.01 and swing.height(0.65) == (z, 0.0)
    heights = [swing.height(t)[0] for t in np.arange(0.65, 0.7, 1e-3)]
    assert np.all(np.diff(heights) <= 0.0)
    assert swing.height(0.7) == pytest.approx((0.0, 0.0)) and swing.height(0.9) == (0.0, 0.0)


def test_the_swing_meets_the_ground_at_its_land_time_at_the_landing_speed():
    cfg = SwingConfig()
    swing = SwingFoot(cfg, 0.0, 0.7, np.zeros(3))
    assert swing.height(0.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert swing.height(0.7) == pytest.approx((0.0, -cfg.late_speed_m_s))
    # no longer skimming the floor: 4.6 mm up 50 ms before the land time (the bell: 0.4 mm)
    assert swing.height(0.65)[0] > 0.004
    times = np.arange(0.0, 0.7, 1e-3)
    z = np.array([swing.height(t)[0] for t in times])
    assert z.max() < cfg.apex_m + 0.006 and np.all(z[times > 0.36] > 0.0)


def test_a_late_foot_keeps_descending_smoothly_to_its_bound():
    cfg = SwingConfig(late_speed_m_s=0.1, late_cruise_m_s=0.1, late_ramp_s=0.02, late_depth_m=0.02)
    swing = SwingFoot(cfg, 0.0, 0.7, np.zeros(3))
    times = np.arange(0.69, 1.2, 1e-3)
    z, dz = np.array([swing.height(t) for t in times]).T
    assert np.all(np.diff(z[times > 0.7]) <= 0.0) and z.min() == pytest.approx(-0.02)
    assert np.abs(dz).max() <= 0.1 + 1e-9 and np.abs(np.diff(dz)).max() < 0.01  # no jump
    assert swing.height(0.7 + 0.02 / 0.1 + 0.05) == pytest.approx((-0.02, 0.0))


def test_a_late_foot_speeds_up_to_find_lower_ground_before_the_other_foot_lifts():
    cfg = SwingConfig()
    swing = SwingFoot(cfg, 0.0, 0.7, np.zeros(3))
    times = np.arange(0.7, 1.0, 1e-3)
    z, dz = np.array([swing.height(t) for t in times]).T
    # 2 cm below the planned ground (a floor step down) within the 0.1 s double support
    assert swing.height(0.7 + 0.08)[0] < -0.02
    assert z.min() == pytest.approx(-cfg.late_depth_m) and np.all(np.diff(z) <= 0.0)
    assert np.abs(dz).max() <= cfg.late_cruise_m_s + 1e-9
    assert np.abs(np.diff(z) / 1e-3 - dz[:-1]).max() < 0.02  # the velocity is the slope
    assert np.abs(np.diff(dz)).max() <= 1e-3 * cfg.late_cruise_m_s / cfg.late_ramp_s + 1e-9


def test_a_swing_leaving_from_below_the_ground_blends_back_to_the_planned_ground():
    swing = SwingFoot(SwingConfig(), 0.0, 0.7, np.zeros(3), start_height_m=-0.01)
    assert swing.height(0.0) == pytest.approx((-0.01, 0.0))
    assert swing.height(0.7) == pytest.approx((0.0, -SwingConfig().late_speed_m_s), abs=1e-12)


def walk_with_contacts(touching_at):
    """Walk "forward" at 1 kHz; touching_at(t, reference) gives the fake (2,) contacts."""
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    period = walker.period_s
    for k in range(40):
        walker.step(scenario.velocity_at(k * period))
        references.on_plan(k * period)
        for i in range(1, 101):
            t = k * period + i * 1e-3
            ref = references.reference
            yield t, references.at(t, touching_at(t, ref)), walker.schedule


def first_swing(schedule):
    foothold = 2
    side = int(schedule.sides[foothold])
    return side, float(schedule.lift_times_s[0]), float(schedule.land_times_s[foothold])


def test_an_early_touchdown_makes_the_foot_stance_and_freezes_it():
    _, walker = make_walker("forward")
    side, lift, land = first_swing(walker.schedule)
    early = land - 0.06
    frozen = None
    for t, ref, _ in walk_with_contacts(lambda t, ref: np.array([t >= early] * 2)):
        if early + 2e-3 <= t < land - 1e-6:
            assert ref.in_contact[side]  # stance before its planned land time
            if frozen is None:
                frozen = ref.sole_pose[side].copy()
            assert np.array_equal(ref.sole_pose[side, [0, 1, 3]], frozen[[0, 1, 3]])
            assert 0.0 <= ref.sole_pose[side, 2] <= frozen[2]  # blended down to the ground
            assert np.allclose(ref.sole_velocity[side, [0, 1, 3]], 0.0)
        if t >= land + 0.01:
            break
    assert frozen is not None and 0.0 <= frozen[2] < 0.01


def test_a_late_foot_descends_to_the_bound_and_lands_when_it_feels_the_ground():
    _, walker = make_walker("forward")
    cfg = SwingConfig()
    side, lift, land = first_swing(walker.schedule)
    contact_at = land + 0.06  # before the other foot lifts: 4 mm down by then
    lowest, landed_z = 0.0, None
    for t, ref, _ in walk_with_contacts(
        lambda t, ref: np.array([t >= contact_at or s != side for s in (0, 1)])
    ):
        if land + 1e-3 < t < contact_at:
            assert not ref.in_contact[side]
            lowest = min(lowest, ref.sole_pose[side, 2])
        if t >= contact_at + 2e-3 and landed_z is None:
            assert ref.in_contact[side]
            landed_z = ref.sole_pose[side, 2]
        if t >= contact_at + 0.05:
            break
    assert -cfg.late_depth_m < lowest < -0.003
    # stance where it stopped (the descent covers late_cruise_m_s x 1 ms a tick)
    assert landed_z == pytest.approx(lowest, abs=1.5e-3 * cfg.late_cruise_m_s)


def test_contact_during_the_lift_is_not_a_touchdown():
    _, walker = make_walker("forward")
    side, lift, land = first_swing(walker.schedule)
    apex = 0.5 * (lift + land)
    for t, ref, _ in walk_with_contacts(lambda t, ref: np.ones(2, dtype=bool)):
        if lift + 2e-3 < t < apex - 2e-3:
            assert not ref.in_contact[side]
            assert ref.sole_pose[side, 2] > 0.0  # still lifting, on the bell
        if t > apex:
            break


def test_an_early_touchdown_puts_the_foothold_in_the_plan_where_the_foot_stopped():
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    side, lift, land = first_swing(walker.schedule)
    early = land - 0.03
    for k in range(int(land / walker.period_s) + 1):
        walker.step(scenario.velocity_at(k * walker.period_s))
        references.on_plan(k * walker.period_s)
        for i in range(1, 101):
            t = k * walker.period_s + i * 1e-3
            references.at(t, np.array([t >= early] * 2))
            if early + 2e-3 <= t < land:
                sole = references.reference.sole_pose[side]
                assert np.array_equal(walker.footholds[2], sole[[0, 1, 3]])
                assert references.landed_early()[0] == 2


def test_a_contact_far_from_the_target_before_the_land_time_is_no_touchdown():
    """A foot put down short of a step moved outward after a push goes on by the clock."""
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    side, lift, land = first_swing(walker.schedule)
    soles = np.zeros((2, 4))
    soles[:, 1] = 1.0  # measured 1 m off: far from any target
    for k in range(int(land / walker.period_s) + 1):
        walker.step(scenario.velocity_at(k * walker.period_s))
        references.on_plan(k * walker.period_s)
        for i in range(1, 101):
            t = k * walker.period_s + i * 1e-3
            ref = references.at(t, np.ones(2, dtype=bool), soles)
            if 0.5 * (lift + land) < t < land - 1e-6:
                assert not ref.in_contact[side]
            if land + 1e-3 < t < land + 0.05:
                assert ref.in_contact[side]  # by the clock, it lands


def test_a_foot_that_touches_down_well_above_the_planned_ground_stands_there():
    """A floor step up: the foot stops 2 cm up and stays there, past its planned land time."""
    _, walker = make_walker("forward")
    side, lift, land = first_swing(walker.schedule)
    step_m = 0.02
    assert SwingConfig().higher_ground_m < step_m

    def on_the_step(t, ref):
        touching = np.ones(2, dtype=bool)
        touching[side] = t > 0.5 * (lift + land) and ref.sole_pose[side, 2] <= step_m
        return touching

    heights = []
    for t, ref, _ in walk_with_contacts(on_the_step):
        if t > 0.5 * (lift + land):
            heights.append((t, ref.sole_pose[side, 2], bool(ref.in_contact[side])))
        if t >= land + 0.09:  # the double support's end: the next swing of this foot
            break
    down = [(t, z) for t, z, contact in heights if contact]
    assert down and down[0][0] < land  # an early touchdown, on the step
    assert all(z == pytest.approx(step_m, abs=1e-3) for _, z in down)
    assert down[-1][0] > land  # still up there as a stance foot, not pressed to 0


@pytest.mark.parametrize(("sole_height_m", "held"), [(0.0, False), (0.003, False), (0.02, True)])
def test_only_a_sole_measured_well_above_the_planned_ground_is_on_higher_ground(
    sole_height_m, held
):
    swing = SwingFoot(SwingConfig(), 0.0, 0.7, np.zeros(3))
    swing.retarget(0.0, np.array([0.2, 0.0, 0.0]))
    z = swing.height(0.62)[0]
    assert z > SwingConfig().higher_ground_m  # the reference alone would say higher ground
    swing.touch_down(0.62, sole_height_m)
    assert swing.on_higher_ground == held
    assert swing.height(0.7)[0] == pytest.approx(z if held else 0.0)


def test_a_foot_that_feels_higher_ground_short_of_its_target_stops_there():
    """A contact 2 cm above the planned ground is a touchdown even 3 cm short of the target.

    Near the target only, the foot on a floor step went on down to the planned ground and
    pressed the stance foot off it (the forward walk over a +2 cm step fell).
    """
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    side, lift, land = first_swing(walker.schedule)
    feel_at = land - 0.15
    frozen = None
    for k in range(40):
        walker.step(scenario.velocity_at(k * walker.period_s))
        references.on_plan(k * walker.period_s)
        for i in range(1, 101):
            t = k * walker.period_s + i * 1e-3
            soles = references.reference.sole_pose.copy()
            soles[side, 0] -= 0.03  # the measured sole: short of its reference
            high = soles.copy()
            high[side, 2] = 0.02  # on a step 2 cm up
            touching = np.array([t >= feel_at or s != side for s in (0, 1)])
            ref = references.at(t, touching, high if t >= feel_at else soles)
            if feel_at + 2e-3 <= t < land:
                assert ref.in_contact[side]
                frozen = ref.sole_pose[side].copy() if frozen is None else frozen
                assert np.array_equal(ref.sole_pose[side], frozen)  # not lowered
        if k * walker.period_s > land:
            break
    assert frozen is not None and frozen[2] > 0.01


def test_a_contact_short_of_the_target_on_the_planned_ground_is_not_a_touchdown():
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    side, lift, land = first_swing(walker.schedule)
    feel_at = land - 0.15
    for k in range(40):
        walker.step(scenario.velocity_at(k * walker.period_s))
        references.on_plan(k * walker.period_s)
        for i in range(1, 101):
            t = k * walker.period_s + i * 1e-3
            soles = references.reference.sole_pose.copy()
            soles[side, 0] -= 0.03
            soles[side, 2] = 0.001  # at the planned ground, a few mm of compliance
            touching = np.array([t >= feel_at or s != side for s in (0, 1)])
            ref = references.at(t, touching, soles)
            if feel_at <= t < land - 1e-6:
                assert not ref.in_contact[side]  # dragged on to its target by the clock
        if k * walker.period_s > land:
            break
