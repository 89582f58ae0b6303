"""Push recovery on Talos with step timing adaptation ([control] step_timing)."""

import dataclasses

import numpy as np

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

#: the capture walk's defaults before they were turned on: the gait's hull and swing, landed
#: by the clock, an infeasible solve's footholds kept
PREVIOUS_CAPTURE = dict(
    recovery_reach_scale=1.0,
    recovery_backward_scale=0.0,
    recovery_swing_flat_s=-1.0,
    recovery_land_on_contact=False,
    recovery_infeasible_to_dcm=False,
)
#: the previous release's defaults for a pushed step: its foothold moves within the planned
#: hull, and a foot short of its target is dragged on; standing, no step without step timing
#: (and then the step adjustment's recovery walk, not a capture walk)
LOCATION_ONLY = ControlConfig(
    landing_on_contact=False,
    recovery_forward_m=0.0,
    recovery_outward_m=0.0,
    swing_forward_speed_m_s=0.0,
    recovery_from_standing=False,
    recovery_capture=False,
    outward_step_timing=False,
    hold_edge_cop=False,
    landing_load_n=0.0,
    **PREVIOUS_CAPTURE,
)
TIMING = dataclasses.replace(LOCATION_ONLY, step_timing=True)
MASS_KG = 90.27


def replace_control(run, **keys):
    """``run`` with ``keys`` replaced in its ``[control]``."""
    return dataclasses.replace(run, control=dataclasses.replace(run.control, **keys))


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


CAPTURE = dataclasses.replace(
    LOCATION_ONLY, step_timing=True, recovery_capture=True, recovery_steps=2
)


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


def mid_swing_push(dv_m_s: float, forward: float, outward: float, control=None):
    """The forward walk pushed at 45 % of the third step's single support (the push
    matrix's cell, left stance), Δv in the stance foot's (forward, outward) direction."""
    force = dv_m_s * MASS_KG / 0.05
    push = Push(2.715, 0.05, (force * forward, -force * outward, 0.0))
    walk = dataclasses.replace(scenarios.load("forward"), duration_s=4.8, pushes=(push,))
    if control is not None:
        walk = dataclasses.replace(walk, control=control)
    return simulate_full(walk, BasisChoice("pulse").build(16))


def test_a_mid_swing_backward_push_is_caught_without_skimming_the_floor():
    # 0.3 m/s backward: the foothold moves back as the swing descends; landing later there
    # had the slowed foot skim the floor, touch down short and drag the stance foot
    result = mid_swing_push(0.3, -1.0, 0.0, TIMING)
    assert not result.fell
    assert result.extra["max_stance_slip_m"] < 0.01


def test_a_mid_swing_push_the_foothold_adjustment_falls_under_is_caught_by_step_timing():
    d = 0.5**0.5  # forward-outward, 0.45 m/s
    assert mid_swing_push(0.45, d, d, LOCATION_ONLY).fell
    assert not mid_swing_push(0.45, d, d, TIMING).fell


def test_a_fast_recovery_swing_lands_on_its_foothold():
    # 0.525 m/s forward: the capture step reaches 0.37 m in a 0.3 s single support, the
    # foot moving in 0.28 s instead of the gait's 0.2 s (holds of 0.01 s, not 0.05): it
    # lands where the plan put it and the robot comes to rest. With the gait's holds the
    # same push leaves it moving at 0.16 m/s after 3 s (and at 0.45 m/s its foot ends
    # 8 cm past its foothold: docs/benchmarks.md)
    control = dataclasses.replace(CAPTURE, recovery_reach_scale=1.6, recovery_swing_flat_s=0.01)
    push = Push(1.0, 0.05, (0.525 * MASS_KG / 0.05, 0.0, 0.0))
    stand = dataclasses.replace(standing(3.2, [push]), control=control)
    result = simulate_full(stand, BasisChoice("pulse").build(16))
    assert not result.fell and result.extra["recovery_walks"] == 1
    trajectory = result.trajectory
    footsteps, t = trajectory["footsteps"], trajectory["t"]
    assert len(footsteps) == 4 and footsteps[2, 1] > 0.3  # a long step, and the closing one
    sole = trajectory["left_sole" if trajectory["footstep_side"][2] == 0 else "right_sole"]
    landed = sole[np.searchsorted(t, footsteps[2, 0] + 0.05), :2]
    assert np.hypot(*(landed - footsteps[2, 1:3])) < 0.02
    last_s = t > 2.9  # at rest, both feet down
    assert np.abs(trajectory["com_vel"][last_s, :2]).max() < 0.06
    assert trajectory["contact"][last_s].all()


def test_recovery_from_standing_steps_without_step_timing():
    # the same forward-outward push as above: with recovery_from_standing the capture
    # steps come without step_timing, which the walking pushes would use; without
    # recovery_from_standing (nor step_timing) the robot does not step
    dv = 0.45 * MASS_KG / 0.05 / 2**0.5
    push = Push(1.0, 0.05, (dv, -dv, 0.0))
    control = dataclasses.replace(ControlConfig(), recovery_steps=2, **PREVIOUS_CAPTURE)
    stand = dataclasses.replace(standing(3.0, [push]), control=control)
    result = simulate_full(stand, BasisChoice("pulse").build(16))
    assert not result.fell and result.extra["recovery_walks"] == 1
    assert result.extra["retimed_steps"] == 0
    trajectory = result.trajectory
    assert len(trajectory["footsteps"]) == 4
    last_s = trajectory["t"] > 2.7
    assert np.abs(trajectory["com_vel"][last_s, :2]).max() < 0.06
    off = dataclasses.replace(stand, control=ControlConfig(recovery_from_standing=False))
    assert simulate_full(off, BasisChoice("pulse").build(16)).extra["recovery_walks"] == 0


#: the default standing recovery (docs/benchmarks.md, "Standing pushes without step timing")
STAND_CAPTURE = ControlConfig()


def test_the_default_steps_from_standing_but_not_after_a_walk():
    # a stand pushed forward at 0.45 m/s steps (its ankles hold 0.3 m/s); a walk pushed
    # forward at 0.6 m/s at mid swing comes to rest early (at 4.39 s, its DCM then beyond
    # the feet) and is left as without recovery_from_standing: no standing recovery walk
    push = Push(1.0, 0.05, (0.45 * MASS_KG / 0.05, 0.0, 0.0))
    stand = dataclasses.replace(standing(3.0, [push]), control=ControlConfig())
    result = simulate_full(stand, BasisChoice("pulse").build(16))
    assert not result.fell and result.extra["recovery_walks"] == 1
    assert len(result.trajectory["footsteps"]) > 2
    walked = mid_swing_push(0.6, 1.0, 0.0, ControlConfig())
    assert walked.extra["recovery_walks"] == 0
    off = mid_swing_push(0.6, 1.0, 0.0, ControlConfig(recovery_from_standing=False))
    assert walked.extra["max_stance_slip_m"] == off.extra["max_stance_slip_m"]


def test_an_infeasible_capture_solve_aims_the_step_at_the_dcm():
    # 0.525 m/s outward (-y): every capture solve of the first 0.6 s is infeasible; their
    # footholds, the iterate's (0, 0), swing the right foot to the middle and the robot
    # falls; aimed at the DCM at its landing, the foot steps out and the robot comes to rest
    assert STAND_CAPTURE.recovery_infeasible_to_dcm  # on by default
    push = Push(1.0, 0.05, (0.0, -0.525 * MASS_KG / 0.05, 0.0))
    aimed = dataclasses.replace(standing(3.5, [push]), control=STAND_CAPTURE)
    kept = replace_control(aimed, recovery_infeasible_to_dcm=False)
    assert simulate_full(kept, BasisChoice("pulse").build(16)).fell
    result = simulate_full(aimed, BasisChoice("pulse").build(16))
    assert not result.fell and result.extra["recovery_walks"] == 1
    trajectory = result.trajectory
    footsteps = trajectory["footsteps"]
    assert footsteps[2, 2] < -0.3  # the right foot, 0.28 m further out
    last_s = trajectory["t"] > 3.2
    assert np.abs(trajectory["com_vel"][last_s, :2]).max() < 0.06
    assert trajectory["contact"][last_s].all()
