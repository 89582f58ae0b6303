"""Walks over ground the controller does not know (a floor step, a slope), to the end.

The cases of the unknown-ground table (docs/benchmarks.md) that fell before the landing
fixes: the forward walk over a 5° slope up, the sidewalk over a 2 cm step down.
"""

from pathlib import Path

import pytest

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.runs.simulate import simulate

CASES = Path(__file__).resolve().parents[1] / "sweeps" / "terrain"


@pytest.mark.parametrize(
    "source", ["terrain_slope_up", str(CASES / "sidewalk_step_down.toml")], ids=["up", "down"]
)
def test_the_walk_goes_on_over_unknown_ground_without_slipping(source):
    result = simulate(scenarios.load(source), BasisChoice("pulse"))
    assert not result.fell, result.end
    assert result.extra["max_stance_slip_m"] < 0.01
    assert result.extra["max_tilt_deg"] < 5.0
