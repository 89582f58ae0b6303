"""The hip strategy across the feet: the trunk rolls towards a sideways fall ([control]
hip_roll_max_rad)."""

import dataclasses
import math

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.controller.hip_strategy import TrunkRoll, lateral_support
from sim.errors import ScenarioError
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
HALF_SOLE = (0.1, 0.065)
#: the left sole alone on the ground at y = 0.085, facing +x
LEFT_ALONE = (np.array([[0.0, 0.085, 0.0, 0.0], [0.0, -0.085, 0.05, 0.0]]), np.array([True, False]))


def roll(max_rad=0.3):
    return TrunkRoll(max_rad, 0.03, 0.01, 3.0, MASS_KG * 9.81, 0.001, HALF_SOLE)


def test_the_soles_lateral_span_is_that_of_the_feet_on_the_ground():
    soles, contact = LEFT_ALONE
    lo, hi, _, _ = lateral_support(soles, contact, 0.0, HALF_SOLE)
    assert (lo, hi) == pytest.approx((0.02, 0.15))
    lo, hi, _, _ = lateral_support(soles, np.array([True, True]), 0.0, HALF_SOLE)
    assert (lo, hi) == pytest.approx((-0.15, 0.15))


def test_off_the_trunk_stays_upright():
    trunk = roll(0.0)
    soles, contact = LEFT_ALONE
    assert trunk.update(np.array([0.0, 0.2]), soles, contact, 0.0) == 0.0


def test_a_dcm_at_the_outer_edge_leans_the_trunk_towards_it_up_to_the_limit_then_back():
    trunk = roll(0.3)
    soles, contact = LEFT_ALONE
    leans = [trunk.update(np.array([0.0, 0.145]), soles, contact, 0.0) for _ in range(1000)]
    assert leans[10] > 0.0  # towards the left, where the DCM is
    assert max(leans) <= 0.3 + 1e-12
    assert leans[-1] == pytest.approx(0.3, abs=1e-3)  # braked to a stop at the limit
    for _ in range(3000):  # the DCM back inside: critically damped return upright
        lean = trunk.update(np.array([0.0, 0.085]), soles, contact, 0.0)
    assert abs(lean) < 1e-3
    # on one foot the DCM beyond its inner edge (walking on to the next foothold) is no fall
    trunk = roll(0.3)
    assert trunk.update(np.array([0.0, 0.0]), soles, contact, 0.0) == 0.0


def test_the_hip_strategy_needs_the_python_ik(tmp_path):
    path = tmp_path / "hip.toml"
    path.write_text("duration_s = 1.0\n[control]\nhip_roll_max_rad = 0.3\nik_backend = 'cpp'\n")
    with pytest.raises(ScenarioError, match="hip_roll_max_rad needs ik_backend"):
        scenarios.load(str(path))


def _inward_push_at_mid_swing(control: ControlConfig):
    """The forward walk pushed inward by 0.375 m/s at 45 % of the third single support."""
    push = Push(2.715, 0.05, (0.0, 0.375 * MASS_KG / 0.05, 0.0))
    walk = dataclasses.replace(
        scenarios.load("forward"), duration_s=3.2, pushes=(push,), control=control
    )
    return simulate_full(walk, BasisChoice("pulse").build(16))


def _base_roll_deg(trajectory) -> np.ndarray:
    w, x, y, z = trajectory["base_quat"].T
    return np.degrees(np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)))


def test_pushed_inward_the_trunk_rolls_towards_the_push_only_with_the_key():
    assert ControlConfig().hip_roll_max_rad == 0.0
    off = _inward_push_at_mid_swing(ControlConfig(ik_backend="python"))
    on = _inward_push_at_mid_swing(ControlConfig(hip_roll_max_rad=0.3))
    assert on.summary["ik"]["backend"] == "python"
    t = on.trajectory["t"]
    window = (t > 2.8) & (t < 3.2)
    # leaning left (towards the push, +y) is a negative roll of the waist about x
    assert (
        _base_roll_deg(on.trajectory)[window].min()
        < _base_roll_deg(off.trajectory)[window].min() - 3.0
    )
    assert math.isfinite(on.summary["velocity_error_pct"][0])


def test_with_an_inner_reach_a_dcm_far_past_the_inner_edge_leans_the_trunk_towards_it():
    soles, contact = LEFT_ALONE  # the inner edge at y = 0.02
    inner = TrunkRoll(0.3, 0.03, 0.01, 3.0, MASS_KG * 9.81, 0.001, HALF_SOLE, inner_m=0.03)
    assert inner.update(np.array([0.0, 0.0]), soles, contact, 0.0) == 0.0  # 2 cm past: walking
    leans = [inner.update(np.array([0.0, -0.05]), soles, contact, 0.0) for _ in range(50)]
    assert leans[-1] < 0.0  # 7 cm past: towards the right, where the DCM goes
