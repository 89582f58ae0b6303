"""Tests of sim.controller.references: the 1 kHz walk reference against the planner's own."""

import numpy as np
import pytest

from sim.controller.references import ReferenceInterpolator
from sim.maths import GRAVITY_M_S2
from sim.planner.lipm import integrate
from test_walker import make_walker


def walk(name, samples):
    """Step a walker and its interpolator at 1 kHz; yield (t, reference, the walker's plan)."""
    scenario, walker = make_walker(name)
    references = ReferenceInterpolator(walker)
    period = walker.period_s
    for k in range(samples):
        walker.step(scenario.velocity_at(k * period))
        references.on_plan(k * period)
        for i in range(1, 101):
            t = k * period + i * 1e-3
            yield t, references.at(t), walker


def test_the_com_reference_is_the_planners_cubic_and_its_zmp_the_lipms():
    h = None
    for t, ref, walker in walk("turn", 30):
        plan = walker.plans[-1]
        tau = t - plan.k * walker.period_s
        expected = integrate(plan.start_com, plan.com_jerk[0], [tau])[0]
        assert np.allclose(ref.com[:, :2], expected, atol=1e-12)
        h = walker.config.com_height_m
        assert ref.com[0, 2] == h
        assert np.allclose(ref.zmp, ref.com[0, :2] - h / GRAVITY_M_S2 * ref.com[2, :2])
        yaw = integrate(plan.start_yaw, plan.yaw.jerk[0], [tau])[0, 0]
        assert ref.waist_yaw == pytest.approx(yaw, abs=1e-12)


def test_a_foot_in_contact_is_flat_on_its_foothold_and_a_swing_foot_lands_on_its_target():
    landed = 0
    for t, ref, walker in walk("forward", 40):
        schedule = walker.schedule
        swinging = schedule.swing_foothold(t)
        for side in (0, 1):
            if ref.in_contact[side]:
                assert ref.sole_pose[side, 2] == 0.0
                assert np.array_equal(ref.sole_velocity[side], np.zeros(4))
                assert any(
                    np.allclose(ref.sole_pose[side, [0, 1, 3]], walker.footholds[i])
                    for i in np.flatnonzero(schedule.sides == side)
                )
            else:
                assert swinging >= 0 and schedule.sides[swinging] == side
                assert ref.sole_pose[side, 2] >= 0.0
        for i in range(2, schedule.n_footholds):
            if abs(schedule.land_times_s[i] - t) < 5e-4:  # at touchdown
                side = int(schedule.sides[i])
                assert np.allclose(ref.sole_pose[side, [0, 1, 3]], walker.footholds[i], atol=1e-6)
                landed += 1
    assert landed >= 3


def test_a_moved_stance_foothold_is_followed_only_in_single_support_and_at_a_bounded_rate():
    """Moving a landed foothold (leg odometry does) must not slide a foot held by friction."""
    scenario, walker = make_walker("forward")
    references = ReferenceInterpolator(walker)
    schedule, period = walker.schedule, walker.period_s
    moved = -1
    held, glided, arrived = 0, 0, False
    for k in range(40):
        walker.step(scenario.velocity_at(k * period))
        references.on_plan(k * period)
        t0 = k * period
        if moved < 0 and t0 > 1.0 and schedule.swing_foothold(t0) < 0:
            # double support after a landing: move the foothold that just landed by 1 cm
            moved = max(i for i in range(2, schedule.n_footholds) if schedule.land_times_s[i] <= t0)
            side = int(schedule.sides[moved])
            before = references.at(t0).sole_pose[side, :2].copy()
            x, y, yaw = walker.footholds[moved]
            walker.set_foothold(moved, x + 0.006, y - 0.008, yaw)
            target = walker.footholds[moved, :2].copy()
            last = before
        for i in range(1, 101):
            t = t0 + i * 1e-3
            ref = references.at(t)
            if moved < 0 or schedule.land_times_s[moved] > t:
                continue
            pose = ref.sole_pose[side, :2]
            if not ref.in_contact[side]:
                break  # its swing has begun
            alone = not ref.in_contact[1 - side]
            step_m = float(np.linalg.norm(pose - last))
            if not alone:
                assert np.array_equal(pose, last)  # both feet down: it stays
                held += np.array_equal(pose, before)
            else:
                assert step_m <= references.glide_m_s * 1e-3 + 1e-12
                glided += step_m > 0.0
                arrived = arrived or np.array_equal(pose, target)
            last = pose.copy()
        if arrived:
            break
    assert held > 0 and glided >= 150 and arrived  # 1 cm at 5 cm/s: 0.2 s of gliding
