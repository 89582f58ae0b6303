"""Pushed forward in mid swing: the swing foot lands where it meets the ground ([control]
landing_on_contact)."""

import dataclasses

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
#: the third step's landing as planned [s] (the push matrix's pushed step)
PLANNED_LANDING_S = 3.1


def forward_push_at_mid_swing(control: ControlConfig | None = None):
    """The forward walk pushed forward by 0.45 m/s at 45 % of the third single support."""
    push = Push(2.715, 0.05, (0.45 * MASS_KG / 0.05, 0.0, 0.0))
    walk = dataclasses.replace(scenarios.load("forward"), duration_s=4.8, pushes=(push,))
    if control is not None:
        walk = dataclasses.replace(walk, control=control)
    return simulate_full(walk, BasisChoice("pulse").build(16))


#: the previous release's defaults: a foot short of its target is dragged on to it, within
#: the planned hull
DRAGGED_ON = ControlConfig(
    landing_on_contact=False,
    recovery_forward_m=0.0,
    recovery_outward_m=0.0,
    swing_forward_speed_m_s=0.0,
    outward_step_timing=False,
    hold_edge_cop=False,
    landing_load_n=0.0,
)


def test_a_forward_push_the_dragged_on_foot_falls_under_is_caught_by_landing_on_contact():
    # pitched over its stance toe, the swing foot meets the ground 0.15 s early and 2 cm
    # short of its target: dragged on and pressed down, it lifts the stance foot and the
    # robot falls; landed there (the default), the walk goes on
    assert forward_push_at_mid_swing(DRAGGED_ON).fell
    result = forward_push_at_mid_swing(dataclasses.replace(DRAGGED_ON, landing_on_contact=True))
    assert not result.fell
    footsteps = result.trajectory["footsteps"]
    assert footsteps[4, 0] < PLANNED_LANDING_S - 0.1  # the pushed step landed early
    assert footsteps[4, 1] > 0.55  # and ahead of the plan's 0.57 - 2 cm


def test_the_default_controller_lands_a_pushed_foot_on_contact():
    result = forward_push_at_mid_swing()
    assert not result.fell
    assert result.trajectory["footsteps"][4, 0] < PLANNED_LANDING_S - 0.1
