"""A pushed robot's stance sole followed as it tilts ([control] stance_attitude_gain,
controller/stance_attitude.py)."""

import pytest

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.controller.stance_attitude import StanceAttitude, stance_attitude
from sim.errors import ScenarioError

DT_S = 0.001


def test_off_by_default():
    assert ControlConfig().stance_attitude_gain == 0.0
    assert stance_attitude(ControlConfig(), DT_S) is None


def test_the_stance_sole_is_followed_while_pushed_and_for_the_hold_then_leaks():
    attitude = StanceAttitude(0.5, 0.1, 0.01, 0.25, 0.1, DT_S, roll=False)
    measured = [[0.02, 0.08], [0.0, 0.0]]  # the left stance sole on its toe
    commanded = [[0.0, 0.01], [0.0, 0.0]]
    for _ in range(100):  # the right foot is a pushed swing
        attitude.update(1, (True, False), measured, commanded)
    roll, pitch = attitude.offsets[0]
    assert roll == 0.0  # roll not followed
    assert pitch == pytest.approx(0.5 * 0.07, rel=1e-3)
    assert attitude.offsets[1] == [0.0, 0.0]  # the swing foot is not a stance sole
    for _ in range(50):  # touched down: both feet followed for the hold
        attitude.update(-1, (True, True), measured, commanded)
    assert attitude.offsets[0][1] == pytest.approx(0.035, rel=1e-3)
    for _ in range(150):  # the hold ends 0.1 s after touchdown: e^-1 left 0.1 s later
        attitude.update(-1, (True, True), measured, commanded)
    assert attitude.offsets[0][1] == pytest.approx(0.035 * 0.368, rel=0.02)
    assert attitude.active


def test_a_gain_beyond_one_is_refused():
    walk = {
        "duration_s": 2.0,
        "command": [{"start_s": 0.0, "end_s": 1.0, "velocity": [0.2, 0.0, 0.0]}],
        "control": {"stance_attitude_gain": 1.5},
    }
    with pytest.raises(ScenarioError, match="stance_attitude_gain"):
        scenarios.parse(walk, name="t", source="t.toml")
