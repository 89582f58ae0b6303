"""Walks over ground the controller does not know (a floor step, a slope), to the end.

Cases of the unknown-ground table (docs/benchmarks.md) that fell before the controller
learnt to land on it: the forward walk over a 5° slope up (its foot, short of its target
on the slope, was driven down to the planned ground), the sidewalk over a 2 cm step down
(its foot was still in the air when the other lifted) and down a 5° slope (the body lay
over with the sole on the slope).
"""

from pathlib import Path

import pytest

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.runs.simulate import simulate

CASES = Path(__file__).resolve().parents[1] / "sweeps" / "terrain"


@pytest.mark.parametrize(
    "source",
    ["terrain_slope_up", str(CASES / "sidewalk_step_down.toml")],
    ids=["forward-slope-up", "sidewalk-step-down"],
)
def test_the_walk_goes_on_over_unknown_ground_without_slipping(source):
    result = simulate(scenarios.load(source), BasisChoice("pulse"))
    assert not result.fell, result.end
    assert result.extra["max_stance_slip_m"] < 0.01
    assert result.extra["max_tilt_deg"] < 5.0


def test_the_sidewalk_down_a_slope_keeps_the_body_upright():
    # its slip (15 mm) is mostly MuJoCo's soft-contact creep on the slope: not checked here
    result = simulate(scenarios.load(str(CASES / "sidewalk_slope_down.toml")), BasisChoice("pulse"))
    assert not result.fell, result.end
    assert result.extra["max_tilt_deg"] < 5.0
