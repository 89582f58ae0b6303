"""A pushed swing foot touching down wherever it meets the ground ([control]
landing_on_contact_anywhere, controller/references.py)."""

import dataclasses
import math

import numpy as np

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
PUSH_S = 2.54  # 20 % of the third single support (the push matrix's ss20 row)
#: the lateral keys as they were when these cases were traced (they are on by default now,
#: and with them these pushes take another course)
BEFORE_LATERAL = {"outward_step_timing": False, "hold_edge_cop": False, "landing_load_n": 0.0}


def pushed_forward_outward(control: ControlConfig | None = None):
    """The forward walk pushed forward-outward by 0.45 m/s early in the third single support."""
    force = 0.45 * MASS_KG / 0.05 * np.sqrt(0.5)
    push = Push(PUSH_S, 0.05, (force, -force, 0.0))
    walk = dataclasses.replace(scenarios.load("forward"), duration_s=3.6, pushes=(push,))
    if control is not None:
        walk = dataclasses.replace(walk, control=control)
    return simulate_full(walk, BasisChoice("pulse").build(16))


def landing_window(result):
    """(peak vertical force on the right sole [N], CoM forward velocity 0.15 s after it)."""
    trajectory = result.trajectory
    t = trajectory["t"]
    window = (t > 2.8) & (t < 3.05)
    return (
        float(trajectory["right_force"][window, 2].max()),
        float(trajectory["com_vel"][np.searchsorted(t, 3.0), 0]),
    )


def test_off_by_default():
    assert ControlConfig().landing_on_contact_anywhere is False


def test_a_diagonally_pushed_foot_is_not_pressed_into_the_ground():
    # pushed forward-outward, the swing foot meets the ground short across its target's
    # heading too: by default not a touchdown, the leg is pressed down and dragged on,
    # 2.7 kN, and the CoM's forward velocity turns backward; anywhere, it lands on contact
    anywhere = pushed_forward_outward(
        ControlConfig(landing_on_contact_anywhere=True, **BEFORE_LATERAL)
    )
    peak_n, vx = landing_window(anywhere)
    default_peak_n, default_vx = landing_window(
        pushed_forward_outward(ControlConfig(**BEFORE_LATERAL))
    )
    assert default_peak_n > 2000.0 and default_vx < 0.0
    assert peak_n < 1500.0 and vx > 0.1


def second_step_landing_s(control: ControlConfig) -> float:
    """When the step after a 0.3 m/s backward-inward double-support push lands [s] (inf: not
    by the end of the run)."""
    force = 0.3 * MASS_KG / 0.05 * np.sqrt(0.5)
    push = Push(2.325, 0.05, (-force, force, 0.0))
    walk = dataclasses.replace(
        scenarios.load("forward"), duration_s=3.8, pushes=(push,), control=control
    )
    result = simulate_full(walk, BasisChoice("pulse").build(16))
    footsteps = result.trajectory["footsteps"]  # the landed ones
    return float(footsteps[5, 0]) if len(footsteps) > 5 else math.inf


def test_a_contact_farther_across_than_the_bound_is_not_a_touchdown():
    # the second step meets the ground at 3.53 s some 0.2-0.3 m across its target's
    # heading (the adjustment moved the target outward): anywhere, that is its landing;
    # within 0.1 m, it is not, and the foot lands later (after the run's 3.8 s)
    anywhere = second_step_landing_s(
        ControlConfig(landing_on_contact_anywhere=True, **BEFORE_LATERAL)
    )
    bounded = second_step_landing_s(
        ControlConfig(
            landing_on_contact_anywhere=True, landing_on_contact_across_m=0.1, **BEFORE_LATERAL
        )
    )
    assert anywhere < 3.6
    assert bounded > anywhere + 0.1
