"""Pushed backward-outward early in the swing: the swing foot the robot rolls onto has
landed ([control] landing_load_n)."""

import dataclasses

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
#: the default (outward step timing, the CoP held on the stance sole's edge) without the key
EDGE = ControlConfig(landing_load_n=0.0)


def _backward_outward_push_at_20_percent(control: ControlConfig):
    """The forward walk pushed backward-outward by 0.525 m/s at 20 % of the third single
    support (the push matrix's cell: the left foot the stance foot, outward its right)."""
    impulse = 0.525 * MASS_KG / 2**0.5
    push = Push(2.54, 0.05, (-impulse / 0.05, -impulse / 0.05, 0.0))
    walk = dataclasses.replace(
        scenarios.load("forward"), duration_s=4.6, pushes=(push,), control=control
    )
    return simulate_full(walk, BasisChoice("pulse").build(16))


def test_a_loaded_swing_foot_across_its_target_lands_only_with_the_key():
    defaults = ControlConfig()
    assert defaults.landing_load_n == 300.0
    assert defaults.outward_step_timing and defaults.hold_edge_cop
    # the right foot meets the ground at 2.88 s 3 cm inside its target and takes the
    # robot's weight (the stance foot lifts at 2.92 s): without the key it is still a
    # swing, driven on outward under load until its retimed landing, and the robot falls
    dragged = _backward_outward_push_at_20_percent(EDGE)
    assert dragged.fell
    assert dragged.trajectory["footsteps"][4, 0] > 2.95
    landed = _backward_outward_push_at_20_percent(dataclasses.replace(EDGE, landing_load_n=300.0))
    assert not landed.fell
    assert landed.trajectory["footsteps"][4, 0] < 2.93  # once the stance foot bears nothing
