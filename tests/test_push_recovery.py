"""Push recovery on Talos with step timing adaptation ([control] step_timing)."""

import dataclasses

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


def test_a_mid_swing_forward_push_the_foothold_adjustment_falls_under_is_caught():
    # 0.45 m/s forward at 45 % of the third step's single support (the push matrix's
    # cell): the location-only adjustment falls; the step answering it may reach further
    # (the recovery hull, a faster swing along the foot) and the walker, once it has
    # landed, plans on from the measured CoM instead of pulling it back
    push = Push(2.715, 0.05, (0.45 * MASS_KG / 0.05, 0.0, 0.0))
    walk = dataclasses.replace(scenarios.load("forward"), duration_s=4.8, pushes=(push,))
    bases = BasisChoice("pulse").build(16)
    assert simulate_full(walk, bases).fell
    recovery = ControlConfig(
        step_timing=True,
        recovery_forward_m=0.13,
        recovery_outward_m=0.07,
        swing_forward_speed_m_s=0.8,
        absorb_push=True,
    )
    result = simulate_full(dataclasses.replace(walk, control=recovery), bases)
    assert not result.fell
    assert result.extra["absorbed_pushes"] >= 1
