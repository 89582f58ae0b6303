import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.planner.active_set import ActiveSetQp, solve_positive_definite
from sim.planner.basis_choice import BasisChoice
from sim.planner.qp import ACTIVE_SET, DenseQpSolver
from sim.runs.lipm import simulate_lipm

EPS = 1e-8


def random_qp(seed: int, n: int = 12, n_in: int = 16):
    """A strictly convex QP with box rows l <= C z <= u, some of them active."""
    rng = np.random.default_rng(seed)
    m = rng.standard_normal((n, n))
    h = m @ m.T + 0.5 * np.eye(n)
    g = 3.0 * rng.standard_normal(n)
    c = rng.standard_normal((n_in, n))
    centre = 0.2 * rng.standard_normal(n_in)
    return h, g, c, centre - 0.5, centre + 0.5


def kkt_residuals(h, g, c, lower, upper, z, lam):
    """(stationarity, primal violation, complementarity) of a primal-dual pair."""
    cz = c @ z
    stationarity = np.abs(h @ z + g + c.T @ lam).max()
    violation = max(0.0, (cz - upper).max(), (lower - cz).max())
    slack = np.where(lam > 0, upper - cz, np.where(lam < 0, cz - lower, 0.0))
    return stationarity, violation, np.abs(lam * slack).max()


def reference(h, g, c, lower, upper):
    """proxsuite's optimum and its active rows' signs."""
    result = DenseQpSolver().solve(h, g, c, lower, upper)
    assert result.solved
    return result, np.sign(result.z) * (np.abs(result.z) > EPS)


@pytest.mark.parametrize("seed", range(6))
def test_the_right_guess_gives_proxsuites_optimum_in_one_pass(seed):
    h, g, c, lower, upper = random_qp(seed)
    proxsuite, right = reference(h, g, c, lower, upper)
    z, lam, passes = ActiveSetQp(h).solve(g, c, lower, upper, right, EPS)
    assert passes == 1
    assert np.array_equal(np.sign(lam), right)
    stationarity, violation, complementarity = kkt_residuals(h, g, c, lower, upper, z, lam)
    assert stationarity <= 1e-12 and violation <= 1e-12 and complementarity <= 1e-12
    assert np.abs(z - proxsuite.x).max() < 1e-6


def test_whatever_the_guess_an_answer_is_the_optimum():
    """Wrong guesses are corrected by passes or refused (None), never answered wrongly."""
    rng = np.random.default_rng(7)
    corrected = refused = 0
    for seed in range(6):
        h, g, c, lower, upper = random_qp(seed)
        proxsuite, right = reference(h, g, c, lower, upper)
        qp = ActiveSetQp(h)
        for _ in range(10):
            guess = right.copy()
            flip = rng.choice(len(guess), size=rng.integers(1, 3), replace=False)
            guess[flip] = rng.choice([-1.0, 0.0, 1.0], size=flip.size)
            kept = guess.copy()
            answer = qp.solve(g, c, lower, upper, guess, EPS)
            assert np.array_equal(guess, kept)  # the caller's guess is not modified
            if answer is None:
                refused += 1
                continue
            z, lam, passes = answer
            corrected += passes > 1
            stationarity, violation, _ = kkt_residuals(h, g, c, lower, upper, z, lam)
            assert stationarity <= EPS and violation <= EPS
            assert np.array_equal(np.sign(lam), right)
            assert np.abs(z - proxsuite.x).max() < 1e-6
    assert corrected > 0


def test_an_infeasible_qp_is_left_to_proxsuite():
    h, g, c, lower, upper = random_qp(0, n=4, n_in=2)
    c[1] = c[0]  # the same row, with disjoint bounds
    lower[1], upper[1] = upper[0] + 1.0, upper[0] + 2.0
    assert ActiveSetQp(h).solve(g, c, lower, upper, np.zeros(2), EPS) is None
    result = DenseQpSolver().solve(h, g, c, lower, upper, None, None, ActiveSetQp(h), np.zeros(2))
    assert result.status != ACTIVE_SET and not result.solved


def test_the_solver_reports_an_active_set_solve():
    h, g, c, lower, upper = random_qp(3)
    qp = ActiveSetQp(h)
    result = DenseQpSolver().solve(h, g, c, lower, upper, None, None, qp, np.zeros(len(lower)))
    if result.status == ACTIVE_SET:
        assert result.solved and result.iterations >= 1 and result.z.shape == lower.shape


@pytest.mark.parametrize("m", [1, 2, 3, 4, 7])
def test_small_positive_definite_systems(m):
    rng = np.random.default_rng(m)
    a = rng.standard_normal((m, m))
    a = a @ a.T + 0.1 * np.eye(m)
    b = rng.standard_normal(m)
    assert np.allclose(solve_positive_definite(a, b), np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)


def test_a_singular_system_has_no_solution():
    assert solve_positive_definite(np.ones((2, 2)), np.ones(2)) is None
    assert solve_positive_definite(np.zeros((3, 3)), np.ones(3)) is None


def test_a_walk_plans_the_same_with_and_without_the_guess():
    """The LIPM forward walk: the active-set solves give proxsuite's plans to its tolerance."""
    scenario = scenarios.load("forward")
    config = scenario.config
    plain = dataclasses.replace(
        config, solver=dataclasses.replace(config.solver, guess_active_set=False)
    )
    bases = BasisChoice("pulse").build(16)
    guessed = simulate_lipm(scenario, bases, "pulse")
    reference = simulate_lipm(dataclasses.replace(scenario, config=plain), bases, "pulse")
    statuses = [p.stats.status for p in guessed.plans]
    assert statuses.count(ACTIVE_SET) > 0.9 * len(statuses)
    assert ACTIVE_SET not in [p.stats.status for p in reference.plans]
    for a, b in zip(guessed.plans, reference.plans, strict=True):
        assert np.abs(a.com_jerk - b.com_jerk).max() < 1e-4  # [m/s³], of jerks up to ~20
        assert np.abs(a.com - b.com).max() < 1e-6
        assert np.abs(a.footholds - b.footholds).max() < 1e-6
    assert np.abs(guessed.trajectory["com"] - reference.trajectory["com"]).max() < 1e-7


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_an_equality_row_is_held_whichever_side_is_guessed(side):
    """A held foothold's rows have l = u: their multiplier's sign says nothing."""
    h, g, c, lower, upper = random_qp(4)
    held = c[0] @ np.linalg.solve(h, -g) + 0.3  # away from the unconstrained optimum
    lower[0] = upper[0] = held
    proxsuite, right = reference(h, g, c, lower, upper)
    guess = right.copy()
    guess[0] = side
    z, lam, passes = ActiveSetQp(h).solve(g, c, lower, upper, guess, EPS)
    assert passes == 1
    assert abs(c[0] @ z - held) <= EPS
    assert np.abs(z - proxsuite.x).max() < 1e-6
