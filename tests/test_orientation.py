"""The orientation QP (eq. 9): the waist yaw plan over one horizon."""

import numpy as np
import pytest

from sim.planner.basis import haar, laguerre, pulse
from sim.planner.lipm import Lipm
from sim.planner.orientation import OrientationQp
from sim.planner.qp import DenseQpSolver
from sim.planner.steps import GaitTiming, SupportSchedule

N_P, T = 16, 0.1
MAX_STEP = 0.4
ALPHA, GAMMA = 1.0, 1e-4
LIPM = Lipm(0.877, T, N_P)
SCHEDULE = SupportSchedule(GaitTiming(), 8, T, N_P)
#: at k = 10 foothold 2 lands at sample 4 (after the fixed foothold 1) and foothold 3 at
#: sample 12 (after foothold 2): two yaw-step limits, one on a fixed predecessor
K = 10
TIMES = T * np.arange(1, N_P + 1)


def qp(basis=None) -> OrientationQp:
    return OrientationQp(LIPM, basis or pulse(N_P), ALPHA, GAMMA, MAX_STEP, DenseQpSolver())


def solve(orientation, state=(0.0, 0.0, 0.0), rate=0.0, foothold_yaw=None):
    limits = orientation.limits(SCHEDULE.layout(K))
    foothold_yaw = np.zeros(SCHEDULE.n_footholds) if foothold_yaw is None else foothold_yaw
    rate_ref = np.broadcast_to(np.asarray(rate, dtype=float), (N_P,)).copy()
    plan = orientation.solve(np.array(state, dtype=float), rate_ref, limits, foothold_yaw, None)
    return plan, limits, rate_ref, foothold_yaw


def steps(plan, foothold_yaw) -> np.ndarray:
    """The yaw change of each free foothold from its predecessor: 2 -> after 1, 3 -> after 2."""
    land_2, land_3 = 4, 12
    return np.array([plan.yaw[land_2] - foothold_yaw[1], plan.yaw[land_3] - plan.yaw[land_2]])


def test_the_layout_is_the_one_the_tests_assume():
    layout = SCHEDULE.layout(K)
    assert layout.footholds.tolist() == [1, 2, 3] and layout.free.tolist() == [False, True, True]
    assert layout.land_sample.tolist() == [-1, 4, 12]
    limits = qp().limits(layout)
    assert limits.land.tolist() == [4, 12] and limits.pred.tolist() == [N_P + 1, 4]


def test_already_turning_at_the_commanded_rate_it_keeps_turning_with_no_jerk():
    plan, *_ = solve(qp(), state=(0.2, 0.3, 0.0), rate=0.3)
    assert plan.result.iterations == 0  # 0.24 rad a step: within the limits
    np.testing.assert_allclose(plan.jerk, 0.0, atol=1e-9)
    np.testing.assert_allclose(plan.yaw_rate, 0.3, atol=1e-9)
    np.testing.assert_allclose(plan.yaw, 0.2 + 0.3 * TIMES, atol=1e-9)


def test_from_rest_it_reaches_a_constant_yaw_rate_and_tracks_it():
    plan, *_ = solve(qp(), rate=0.3)
    assert plan.result.iterations == 0
    assert 0.0 < plan.yaw_rate[0] < 0.3  # it cannot jump there
    np.testing.assert_allclose(plan.yaw_rate[4:], 0.3, atol=0.015)
    np.testing.assert_allclose(plan.yaw_rate[8:], 0.3, atol=0.002)
    # the yaw is the rate's integral: the trapezoids of the samples (jerk-driven, smooth)
    rate = np.concatenate([[0.0], plan.yaw_rate])
    np.testing.assert_allclose(plan.yaw, np.cumsum(T * (rate[1:] + rate[:-1]) / 2), atol=2e-3)
    assert 0.3 * (TIMES[-1] - 0.3) < plan.yaw[-1] < 0.3 * TIMES[-1]  # a little late


@pytest.mark.parametrize("basis", [pulse(N_P), laguerre(N_P, 0.3, 4)], ids=lambda b: b.name)
def test_when_no_limit_binds_the_plan_is_the_qps_unconstrained_optimum(basis):
    orientation = qp(basis)
    state = (0.1, 0.2, -0.3)
    rate = 0.25 + 0.1 * np.sin(TIMES)
    plan, limits, rate_ref, foothold_yaw = solve(orientation, state, rate)
    h, g, c, lower, upper = orientation.problem(np.array(state), rate_ref, limits, foothold_yaw)
    optimum = -np.linalg.solve(h, g)
    np.testing.assert_allclose(plan.coefficients, optimum, rtol=1e-9, atol=1e-12)
    assert np.all(lower + 1e-3 < c @ optimum) and np.all(c @ optimum < upper - 1e-3)
    proxsuite = DenseQpSolver().solve(h, g, c, lower, upper, None)
    assert proxsuite.solved
    np.testing.assert_allclose(proxsuite.x, optimum, atol=1e-5 * np.abs(optimum).max())
    # the plan is the triple integrator driven by the jerk Φ c (eq. 2)
    phi = basis.matrix
    (s_p, p_p), (s_v, p_v) = LIPM.position, LIPM.velocity
    np.testing.assert_allclose(plan.jerk, phi @ optimum, atol=1e-12)
    np.testing.assert_allclose(plan.yaw, s_p @ state + p_p @ phi @ optimum, atol=1e-12)
    np.testing.assert_allclose(plan.yaw_rate, s_v @ state + p_v @ phi @ optimum, atol=1e-12)


def test_the_qp_is_eq_9s_cost():
    """½ cᵀHc + gᵀc differs from α/2 ||Θ̇ - ω_ref||² + γ/2 ||Φ c||² by a constant."""
    orientation = qp(laguerre(N_P, 0.3, 6))
    state, rate_ref = np.array([0.1, 0.2, -0.3]), 0.3 + 0.1 * np.cos(TIMES)
    limits = orientation.limits(SCHEDULE.layout(K))
    h, g, *_ = orientation.problem(state, rate_ref, limits, np.zeros(SCHEDULE.n_footholds))
    (s_v, p_v), phi = LIPM.velocity, orientation.basis.matrix

    def eq_9(c):
        error = s_v @ state + p_v @ phi @ c - rate_ref
        return ALPHA / 2 * error @ error + GAMMA / 2 * (phi @ c) @ (phi @ c)

    rng = np.random.default_rng(3)
    cs = rng.normal(0.0, 0.5, (5, 6))
    qp_costs = [0.5 * c @ h @ c + g @ c for c in cs]
    costs = [eq_9(c) for c in cs]
    np.testing.assert_allclose(np.diff(qp_costs), np.diff(costs), rtol=1e-9, atol=1e-12)


def test_turning_too_fast_the_yaw_step_limit_binds():
    orientation = qp()
    plan, limits, rate_ref, foothold_yaw = solve(orientation, rate=1.0)
    assert plan.result.solved and plan.result.iterations > 0
    taken = steps(plan, foothold_yaw)
    assert np.all(np.abs(taken) <= MAX_STEP + 1e-6)
    assert taken.max() == pytest.approx(MAX_STEP, abs=1e-5)  # the limit is active
    assert plan.yaw_rate[6:10].max() < 0.6  # slowed down to keep the step within it
    unconstrained = -np.linalg.solve(
        *orientation.problem(np.zeros(3), rate_ref, limits, foothold_yaw)[:2]
    )
    assert np.max(np.abs(limits.rows @ unconstrained)) > MAX_STEP + 0.1  # it would have broken it


def test_the_limit_is_taken_from_a_fixed_stance_foots_own_yaw():
    """The stance foot (foothold 1) is down at +0.3 rad, the waist at 0: turning right,
    foothold 2 lands at no less than 0.3 - 0.4 rad."""
    foothold_yaw = np.zeros(SCHEDULE.n_footholds)
    foothold_yaw[1] = 0.3
    plan, *_ = solve(qp(), rate=-1.0, foothold_yaw=foothold_yaw)
    assert plan.result.iterations > 0
    taken = steps(plan, foothold_yaw)
    assert taken[0] == pytest.approx(-MAX_STEP, abs=1e-5)
    assert np.all(np.abs(taken) <= MAX_STEP + 1e-6)
    # with the stance foot at 0 the same command is already within reach at sample 4
    foothold_yaw[1] = 0.0
    plan, *_ = solve(qp(), rate=-1.0, foothold_yaw=foothold_yaw)
    assert steps(plan, foothold_yaw)[0] > -MAX_STEP + 0.05


@pytest.mark.parametrize("rate", [0.3, 1.0])
def test_turning_everything_by_a_constant_yaw_turns_the_plan_by_it(rate):
    """Waist and footholds at 0.8 rad plan as at 0, 0.8 rad on: within the limits or at them."""
    at_zero, *_ = solve(qp(), rate=rate)
    turned, *_ = solve(qp(), (0.8, 0.0, 0.0), rate, np.full(SCHEDULE.n_footholds, 0.8))
    assert turned.result.iterations == at_zero.result.iterations
    assert (turned.result.iterations > 0) == (rate > 0.5)
    np.testing.assert_allclose(turned.yaw, at_zero.yaw + 0.8, atol=1e-6)
    np.testing.assert_allclose(turned.yaw_rate, at_zero.yaw_rate, atol=1e-6)


@pytest.mark.parametrize("basis", [laguerre(N_P, 0.3, 4), haar(N_P, 8)], ids=lambda b: b.name)
def test_a_basis_with_fewer_functions_still_tracks_the_rate(basis):
    plan, *_ = solve(qp(basis), rate=0.3)
    assert plan.coefficients.shape == (basis.n_inputs,) and basis.n_inputs < N_P
    assert plan.result.iterations == 0
    np.testing.assert_allclose(plan.yaw_rate[6:], 0.3, atol=0.01)
    full, *_ = solve(qp(), rate=0.3)
    np.testing.assert_allclose(plan.yaw, full.yaw, atol=0.01)  # about the pulse basis's plan
    # and it keeps the limits too
    plan, _, _, foothold_yaw = solve(qp(basis), rate=1.0)
    assert plan.result.solved and np.all(np.abs(steps(plan, foothold_yaw)) <= MAX_STEP + 1e-6)
