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
