"""Stop and go: a zero command between walks stands, the next command walks within a step."""

import numpy as np

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.runs.lipm import simulate_lipm

STEP_S = 0.8


def lifts_s(trajectory: dict, key: str) -> np.ndarray:
    """Times a foot leaves the ground in ``trajectory[key]`` ((n, 2) left, right), sorted."""
    contact = np.asarray(trajectory[key], dtype=bool)
    t = trajectory["t"]
    lifted = contact[:-1] & ~contact[1:]
    return np.sort(t[1:][lifted.any(axis=1)])


def check_stop_and_go(trajectory: dict, key: str, stands_s, goes_s) -> None:
    """No lift while standing but the closing step's; the next walk lifts within a step."""
    lifts = lifts_s(trajectory, key)
    for start_s, end_s in stands_s:
        # the step in progress lifted before the command stopped; the closing step lifts
        # within a step of it, and nothing else until the next walk
        assert len(lifts[(lifts >= start_s) & (lifts < end_s)]) <= 1, lifts
        assert not np.any((lifts >= start_s + STEP_S) & (lifts < end_s)), lifts
    for go_s in goes_s:
        first = lifts[lifts >= go_s][0]
        assert first - go_s <= STEP_S + 1e-9, (go_s, first)


def test_lipm_stands_between_walks_and_walks_again():
    scenario = scenarios.load("stop_and_go")
    result = simulate_lipm(scenario, BasisChoice("pulse").build(16))
    assert result.end == "completed"
    check_stop_and_go(result.trajectory, "contact", [(4.0, 7.0), (10.0, 12.0)], [1.0, 7.0])
    landed = result.trajectory["footsteps"][:, 0]
    assert not np.any((landed > 4.9 + 1e-9) & (landed < 7.0))
    # back after the second walk: the last footholds are behind the first walk's
    x = result.trajectory["footsteps"][:, 1]
    assert x[-1] < x[5] - 0.15


def test_talos_stops_and_goes_without_falling():
    result = simulate_full(scenarios.load("stop_and_go"), BasisChoice("pulse").build(16), "pulse")
    assert not result.fell and result.end == "completed"
    check_stop_and_go(result.trajectory, "contact_ref", [(4.0, 7.0), (10.0, 12.0)], [1.0, 7.0])
    # the measured contacts: the feet stay down between walks (but for the closing foot's
    # touchdown settling, a few hundredths of a second after it lands)
    lifts = lifts_s(result.trajectory, "contact")
    assert not np.any((lifts > 5.3) & (lifts < 7.0)), lifts
