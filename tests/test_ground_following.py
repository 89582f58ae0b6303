"""A stance foot's reference follows the ground it stands on when that is not the plan's:
its tilt (measured beyond 2°) and its height (measured more than 5 mm off), at bounded
rates; within those bands the reference stays the plan's, exactly."""

import numpy as np
import pytest

from sim.controller.references import ReferenceInterpolator
from test_walker import make_walker


def start():
    """The references of a "forward" walk, and what walks it."""
    scenario, walker = make_walker("forward")
    return ReferenceInterpolator(walker), (scenario, walker)


def walk(started, measure, seconds=3.0):
    """Walk at 1 kHz, every foot touching; measure(t, ref) -> (soles, tilts)."""
    references, (scenario, walker) = started
    touching = np.ones(2, dtype=bool)
    for k in range(round(seconds / walker.period_s)):
        walker.step(scenario.velocity_at(k * walker.period_s))
        references.on_plan(k * walker.period_s)
        for i in range(1, 101):
            t = k * walker.period_s + i * 1e-3
            soles, tilts = measure(t, references.reference)
            yield t, references.at(t, touching, soles, tilts)


def test_a_foot_landed_on_a_5_degree_slope_gets_its_reference_tilted_to_it():
    slope, right = np.radians(5.0), 1  # the right foot swings first, lands at 1.5 s

    def measure(t, ref):
        soles, tilts = ref.sole_pose.copy(), np.zeros((2, 2))
        if t > 1.2:  # past the apex: over the slope, 2 cm up, pitched with it
            soles[right, 2] = max(soles[right, 2], 0.02)
            tilts[right, 1] = slope
        return soles, tilts

    seen = []
    started = start()
    refs = started[0]
    for t, ref in walk(started, measure, seconds=2.3):
        seen.append((t, ref.sole_tilt[right, 1]))
    times, pitch = np.array(seen).T
    assert np.all(pitch[times <= 1.2] == 0.0)
    rate = np.diff(pitch) / np.diff(times)
    assert rate.max() <= refs.ground.tilt_rate_rad_s + 1e-9  # bounded rate
    assert pitch[-1] == pytest.approx(slope)  # there in 0.44 s at 0.2 rad/s


def test_a_tilted_sole_on_the_planned_ground_is_a_foot_on_its_edge_and_is_not_followed():
    # the stance foot tilted 5°, its centre at the planned ground: rolling on an edge
    def measure(t, ref):
        return ref.sole_pose.copy(), np.array([[0.0, np.radians(5.0)], [0.0, 0.0]])

    for _, ref in walk(start(), measure, seconds=1.5):
        assert not ref.sole_tilt.any() and ref.level


def test_a_sole_within_the_band_leaves_the_reference_level_and_at_the_planned_ground():
    def measure(t, ref):
        soles = ref.sole_pose.copy()
        soles[:, 2] -= 0.004  # 4 mm low: the sole's own compliance
        return soles, np.full((2, 2), np.radians(1.5))

    for _, ref in walk(start(), measure):
        assert not ref.sole_tilt.any()
        assert ref.sole_pose[:, 2].min() >= 0.0  # no stance foot lowered to the sole


def test_a_stance_foot_on_lower_ground_glides_its_height_down_to_it_and_lifts_from_there():
    left = 0

    def measure(t, ref):
        soles = ref.sole_pose.copy()
        if t > 1.0:
            soles[left, 2] = -0.02  # the left foot stands 2 cm lower than planned
        return soles, np.zeros((2, 2))

    heights = {}
    started = start()
    refs = started[0]
    for t, ref in walk(started, measure, seconds=2.4):
        heights[round(t, 3)] = ref.sole_pose[left, 2]
    assert heights[1.0] == 0.0
    assert heights[1.2] == pytest.approx(-refs.glide_m_s * 0.2, abs=1e-9)  # 5 cm/s
    assert heights[1.5] == pytest.approx(-0.02)
    # the left foot's swing (lifting at 1.6 s) leaves from there, blended to the plan's 0
    assert heights[1.601] == pytest.approx(-0.02, abs=1e-4) and abs(heights[2.3]) < 1e-3
