"""Pushed inward in mid swing: the stance ankle leaves its CoP on the sole's outer edge
([control] hold_edge_cop)."""

import dataclasses

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27


def _inward_push_at_mid_swing(control: ControlConfig):
    """The forward walk pushed inward by 0.375 m/s at 45 % of the third single support."""
    push = Push(2.715, 0.05, (0.0, 0.375 * MASS_KG / 0.05, 0.0))
    walk = dataclasses.replace(
        scenarios.load("forward"), duration_s=3.3, pushes=(push,), control=control
    )
    return simulate_full(walk, BasisChoice("pulse").build(16))


def test_the_stance_ankle_rolls_the_cop_back_from_the_edge_only_without_the_key():
    assert ControlConfig().hold_edge_cop is True  # the default since issue 14's lateral round
    pulled = _inward_push_at_mid_swing(ControlConfig(hold_edge_cop=False))
    held = _inward_push_at_mid_swing(ControlConfig())
    t = pulled.trajectory["t"]
    window = (t > 3.05) & (t < 3.25)
    # the left (stance) sole's roll offset: the DCM feedback wants the CoP past the outer
    # edge, the target is the margin inside it, and pulled there the ankle rolls on
    assert pulled.trajectory["foot_tilt"][window, 0].max() > 0.05
    assert held.trajectory["foot_tilt"][window, 0].max() < 0.02
