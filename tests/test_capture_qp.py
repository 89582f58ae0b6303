"""The capture walk's QP: softened when infeasible, and its own weights ([control] keys)."""

import dataclasses

import numpy as np

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
from sim.planner.qp import DenseQpSolver, SolverSettings
from sim.planner.soft_rows import SOFT, solve_softened
from sim.runs.full import simulate_full
from sim.world.perturbations import Push

MASS_KG = 90.27
#: one CoP row (x0 in [-1, 1]), one terminal-DCM row (x0 + x1 in [5, 6]), one foot row
#: (x1 in [-1, 1]): the three cannot hold together
H = np.eye(2)
G = np.zeros(2)
C = np.array([[1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
LOWER, UPPER = np.array([-1.0, 5.0, -1.0]), np.array([1.0, 6.0, 1.0])
ROW_IDS = np.array([0, 1 << 40, 1 << 42], dtype=np.int64)


def solver():
    return DenseQpSolver(SolverSettings(guess_active_set=False))


def test_an_infeasible_qp_softened_on_its_dcm_row_keeps_its_cop_and_foot_rows():
    assert not solver().solve(H, G, C, LOWER, UPPER).solved
    result = solve_softened(solver(), H, G, C, LOWER, UPPER, ROW_IDS, 2, 1e4, 0.0, None)
    assert result.solved and result.x.shape == (2,)
    assert np.all(C[[0, 2]] @ result.x <= 1.0 + 1e-6)  # the CoP and foot rows hold
    assert C[1] @ result.x > 1.99  # the DCM row as near its bound as they allow


def test_a_softened_cop_row_gives_too():
    result = solve_softened(solver(), H, G, C, LOWER, UPPER, ROW_IDS, 2, 1e4, 1e4, None)
    assert result.solved
    assert result.x[0] > 1.5  # the CoP row gives with the DCM row
    assert result.x[1] <= 1.0 + 1e-6  # the foot row does not


def test_the_capture_qp_keys_are_off_by_default():
    control = ControlConfig()
    assert control.recovery_soft_dcm_weight == 0.0
    assert control.recovery_cop_weight == 0.0
    assert control.recovery_velocity_weight_scale == 1.0


def pushed_stand(dv_xy, duration_s, **keys):
    force = np.array(dv_xy) * MASS_KG / 0.05
    stand = dataclasses.replace(
        scenarios.load("stand"),
        duration_s=duration_s,
        pushes=(Push(1.0, 0.05, (force[0], force[1], 0.0)),),
        control=ControlConfig(**keys),
    )
    return simulate_full(stand, BasisChoice("pulse").build(16))


def test_a_softened_capture_walk_plans_where_the_hard_qp_is_infeasible():
    # 0.525 m/s outward: the default's first capture solves are infeasible (their plan the
    # previous one, shifted); softened on the terminal DCM, every solve gives a plan
    default = pushed_stand((0.0, -0.525), 1.5)
    assert sum(not p.stats.feasible for p in default.plans) > 0
    soft = pushed_stand((0.0, -0.525), 1.5, recovery_soft_dcm_weight=1e4)
    assert all(p.stats.feasible for p in soft.plans)
    assert any(p.stats.status == SOFT for p in soft.plans)


def test_a_lower_cop_weight_shortens_the_first_capture_step():
    # 0.45 m/s forward: with the gait's β at rest (100) the first step lunges to the
    # walk's hull's 0.44 m; with β = 10 it lands shorter
    def first_step_m(result):
        return max(p.footholds[2, 0] for p in result.plans if p.footholds.shape[0] > 2)

    default = pushed_stand((0.45, 0.0), 1.3)
    lower = pushed_stand((0.45, 0.0), 1.3, recovery_cop_weight=10.0)
    assert first_step_m(default) > 0.43
    assert first_step_m(lower) < first_step_m(default) - 0.05
