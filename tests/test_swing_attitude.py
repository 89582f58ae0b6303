"""A pushed swing sole held level and at its height in the world ([control]
swing_attitude_gain, controller/swing_attitude.py)."""

import dataclasses

import pytest

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.controller.swing_attitude import SwingAttitude, swing_attitude
from sim.errors import ScenarioError
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
DT_S = 0.001


def pushed_at_mid_swing(dv_m_s: float, control: ControlConfig | None = None):
    """The forward walk pushed along x by ``dv_m_s`` at 45 % of the third single support."""
    push = Push(2.715, 0.05, (dv_m_s * MASS_KG / 0.05, 0.0, 0.0))
    walk = dataclasses.replace(scenarios.load("forward"), duration_s=4.8, pushes=(push,))
    if control is not None:
        walk = dataclasses.replace(walk, control=control)
    return simulate_full(walk, BasisChoice("pulse").build(16))


def swing_pitch_before_landing(result) -> float:
    """The right (pushed) sole's largest |pitch| from the push to its landing [rad]."""
    trajectory = result.trajectory
    t, (w, x, y, z) = trajectory["t"], trajectory["right_sole_quat"].T
    pitch = abs(2.0 * (w * y - z * x))  # sin(pitch), about the sole's y axis
    landed_s = trajectory["footsteps"][4, 0]
    return float(pitch[(t > 2.715) & (t < landed_s - 0.005)].max())


def test_off_by_default():
    assert ControlConfig().swing_attitude_gain == 0.0
    assert swing_attitude(ControlConfig(), DT_S) is None


#: the default before the lateral round's keys (measured with it: the default now walks on
#: after this push, docs/benchmarks.md)
BEFORE_LATERAL = ControlConfig(outward_step_timing=False, hold_edge_cop=False, landing_load_n=0.0)


def test_a_backward_push_the_default_falls_under_is_caught_with_the_sole_held_level():
    # pushed back by 0.6 m/s, the robot rotates over its stance heel and the swing foot
    # turns with it, heel down by 0.14 rad, meets the ground early and the robot falls;
    # with the correction the sole stays within 0.03 rad of level until it lands
    default = pushed_at_mid_swing(-0.6, BEFORE_LATERAL)
    assert default.fell
    assert swing_pitch_before_landing(default) > 0.1
    result = pushed_at_mid_swing(-0.6, dataclasses.replace(BEFORE_LATERAL, swing_attitude_gain=1.0))
    assert not result.fell
    assert swing_pitch_before_landing(result) < 0.03


def test_the_offsets_take_the_frame_error_off_and_leak_back_after_touchdown():
    attitude = SwingAttitude(0.5, 0.01, 0.3, 0.04, 0.1, DT_S, roll=False)
    frame = (0.02, 0.1, -0.01)  # the IK's frame turned and lowered against the world
    for _ in range(200):  # the sole follows its command at once
        left, _ = attitude.offsets
        measured = tuple(f + o for f, o in zip(frame, left, strict=True))
        attitude.update(0, measured, (0.0, 0.0, 0.0))
    roll, pitch, height = attitude.offsets[0]
    assert roll == 0.0  # roll not corrected
    assert pitch == pytest.approx(-0.05, abs=1e-6)
    assert height == pytest.approx(0.005, abs=1e-6)
    assert attitude.offsets[1] == [0.0, 0.0, 0.0]
    for _ in range(100):  # touched down: 0.1 s later about e^-1 of it is left
        attitude.update(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert attitude.offsets[0][1] == pytest.approx(-0.05 * 0.368, rel=0.01)
    assert attitude.active


def test_a_gain_beyond_one_is_refused():
    walk = {
        "duration_s": 2.0,
        "command": [{"start_s": 0.0, "end_s": 1.0, "velocity": [0.2, 0.0, 0.0]}],
        "control": {"swing_attitude_gain": 1.5},
    }
    with pytest.raises(ScenarioError, match="swing_attitude_gain"):
        scenarios.parse(walk, name="t", source="t.toml")


def test_sagittal_only_leaves_a_lateral_push_alone():
    attitude = SwingAttitude(1.0, 0.01, 0.3, 0.04, 0.1, DT_S, sagittal_only=True)
    for _ in range(50):
        attitude.update(1, (0.0, 0.1, 0.0), (0.0, 0.0, 0.0), sagittal=False)
    assert attitude.offsets == [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    assert not attitude.active
    attitude.update(0, (0.0, 0.1, 0.0), (0.0, 0.0, 0.0), sagittal=True)  # the next swing
    assert attitude.offsets[0][1] < 0.0
