"""Push recovery on Talos with step timing adaptation ([control] step_timing)."""

import dataclasses

import numpy as np

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

TIMING = ControlConfig(step_timing=True)
MASS_KG = 90.27


def standing(duration_s: float, pushes=()):
    return dataclasses.replace(
        scenarios.load("stand"), duration_s=duration_s, control=TIMING, pushes=tuple(pushes)
    )


def test_standing_unpushed_with_step_timing_takes_no_step():
    result = simulate_full(standing(2.0), BasisChoice("pulse").build(16))
    assert not result.fell
    assert result.extra["recovery_walks"] == 0
    assert len(result.trajectory["footsteps"]) == 2  # the two initial feet only


def test_a_standing_robot_pushed_beyond_its_ankles_steps():
    # 0.35 m/s forward in 0.05 s: the DCM jumps 0.1 m ahead of the ankles (the soles'
    # front edges, 2 cm in, are at 0.084 m)
    push = Push(1.0, 0.05, (0.35 * MASS_KG / 0.05, 0.0, 0.0))
    result = simulate_full(standing(2.0, [push]), BasisChoice("pulse").build(16))
    assert result.extra["recovery_walks"] == 1
    footsteps = result.trajectory["footsteps"]
    assert len(footsteps) >= 3 and footsteps[2, 1] > 0.1  # a step forward, landed


CAPTURE = ControlConfig(step_timing=True, recovery_capture=True, recovery_steps=2)


def test_standing_unpushed_with_capture_steps_takes_no_step():
    stand = dataclasses.replace(standing(2.0), control=CAPTURE)
    result = simulate_full(stand, BasisChoice("pulse").build(16))
    assert not result.fell
    assert result.extra["recovery_walks"] == 0
    assert len(result.trajectory["footsteps"]) == 2


def test_a_standing_robot_pushed_forward_outward_steps_and_comes_to_rest():
    # 0.45 m/s forward and to the right (-y): the DCM leaves the soles' front edges by
    # 3 cm; the ankles alone hold 0.3 m/s (docs/benchmarks.md, the standing row)
    dv = 0.45 * MASS_KG / 0.05 / 2**0.5
    push = Push(1.0, 0.05, (dv, -dv, 0.0))
    stand = dataclasses.replace(standing(3.0, [push]), control=CAPTURE)
    result = simulate_full(stand, BasisChoice("pulse").build(16))
    assert not result.fell and result.extra["recovery_walks"] == 1
    trajectory = result.trajectory
    footsteps = trajectory["footsteps"]
    assert len(footsteps) == 4  # a step and the closing step beside it
    assert np.all(footsteps[2:, 1] > 0.15)  # both forward
    assert footsteps[2, 0] < footsteps[3, 0] < 2.3  # landed in turn, soon after the push
    last_s = trajectory["t"] > 2.7  # at rest, both feet down
    assert np.abs(trajectory["com_vel"][last_s, :2]).max() < 0.06
    assert trajectory["contact"][last_s].all()
