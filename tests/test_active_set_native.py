"""The active-set kernel in C against the Python passes, and the fallback without it."""

import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import BadInput, ScenarioError
from sim.planner import active_set_native
from sim.planner.active_set import ActiveSetQp
from sim.planner.basis_choice import BasisChoice
from sim.planner.qp import ACTIVE_SET, DenseQpSolver, SolverSettings, resolve_backend
from sim.runs.lipm import simulate_lipm
from sim.scenario.parse import parse

EPS = 1e-8

needs_kernel = pytest.mark.skipif(
    not active_set_native.available(), reason="the active-set kernel is not built"
)


def random_qp(seed: int, n: int = 12, n_in: int = 16):
    """A strictly convex QP with box rows l <= C z <= u, some of them active."""
    rng = np.random.default_rng(seed)
    m = rng.standard_normal((n, n))
    h = m @ m.T + 0.5 * np.eye(n)
    g = 3.0 * rng.standard_normal(n)
    c = rng.standard_normal((n_in, n))
    centre = 0.2 * rng.standard_normal(n_in)
    return h, g, c, centre - 0.5, centre + 0.5


def active_rows(h, g, c, lower, upper):
    result = DenseQpSolver(SolverSettings(active_set_backend="python")).solve(h, g, c, lower, upper)
    assert result.solved
    return np.sign(result.z) * (np.abs(result.z) > EPS)


@needs_kernel
@pytest.mark.parametrize("seed", range(8))
def test_the_kernel_answers_as_the_python_passes_whatever_the_guess(seed):
    """The same answer (or the same refusal) for the right guess and for wrong ones."""
    h, g, c, lower, upper = random_qp(seed, n=10 + seed, n_in=14 + 2 * seed)
    right = active_rows(h, g, c, lower, upper)
    python, native = ActiveSetQp(h), active_set_native.NativeActiveSetQp(h)
    rng = np.random.default_rng(seed)
    guesses = [right, np.zeros_like(right)]
    for _ in range(12):
        guess = right.copy()
        flip = rng.choice(len(guess), size=rng.integers(1, 4), replace=False)
        guess[flip] = rng.choice([-1.0, 0.0, 1.0], size=flip.size)
        guesses.append(guess)
    answered = 0
    for guess in guesses:
        kept = guess.copy()
        a = python.solve(g, c, lower, upper, guess, EPS)
        b = native.solve(g, c, lower, upper, guess, EPS)
        assert np.array_equal(guess, kept)  # the caller's guess is not modified
        assert (a is None) == (b is None)
        if a is None:
            continue
        answered += 1
        (z_a, lam_a, passes_a), (z_b, lam_b, passes_b) = a, b
        assert passes_a == passes_b
        assert np.array_equal(np.sign(lam_a), np.sign(lam_b))
        assert np.abs(z_a - z_b).max() < 1e-10
        assert np.abs(lam_a - lam_b).max() < 1e-9
        assert np.abs(h @ z_b + g + c.T @ lam_b).max() <= EPS
    assert answered >= 2


@needs_kernel
def test_the_kernel_refuses_an_infeasible_qp_and_an_indefinite_hessian():
    h, g, c, lower, upper = random_qp(0, n=4, n_in=2)
    c[1] = c[0]  # the same row, with disjoint bounds
    lower[1], upper[1] = upper[0] + 1.0, upper[0] + 2.0
    qp = active_set_native.NativeActiveSetQp(h)
    assert qp.solve(g, c, lower, upper, np.zeros(2), EPS) is None
    indefinite = np.diag([1.0, -1.0, 1.0, 1.0])
    qp = active_set_native.NativeActiveSetQp(indefinite)
    assert qp.solve(g, c, lower, upper, np.zeros(2), EPS) is None


@needs_kernel
def test_the_kernel_holds_an_equality_row_and_reuses_its_factor():
    h, g, c, lower, upper = random_qp(4)
    held = c[0] @ np.linalg.solve(h, -g) + 0.3
    lower[0] = upper[0] = held
    right = active_rows(h, g, c, lower, upper)
    qp = active_set_native.NativeActiveSetQp(h)
    for side in (-1.0, 1.0, -1.0):  # the second and third solves use the kept factor
        guess = right.copy()
        guess[0] = side
        z, lam, passes = qp.solve(g, c, lower, upper, guess, EPS)
        assert passes == 1 and abs(c[0] @ z - held) <= EPS
        z_python, *_ = ActiveSetQp(h).solve(g, c, lower, upper, guess, EPS)
        assert np.abs(z - z_python).max() < 1e-10


@needs_kernel
def test_one_workspace_serves_problems_of_several_sizes():
    solver = DenseQpSolver(SolverSettings(active_set_backend="c"))
    assert solver.active_set_backend == "c"
    for seed, (n, n_in) in enumerate([(8, 10), (14, 20), (6, 4), (14, 20)]):
        h, g, c, lower, upper = random_qp(seed, n, n_in)
        right = active_rows(h, g, c, lower, upper)
        result = solver.solve(h, g, c, lower, upper, None, None, solver.active_set_qp(h), right)
        assert result.status == ACTIVE_SET
        assert result.x.shape == (n,) and result.z.shape == (n_in,)
        reference = ActiveSetQp(h).solve(g, c, lower, upper, right, EPS)
        assert np.abs(result.x - reference[0]).max() < 1e-10


@needs_kernel
@pytest.mark.parametrize("name", ["forward", "turn"])
def test_a_walk_plans_the_same_to_round_off_with_either_backend(name):
    scenario = scenarios.load(name)
    bases = BasisChoice("pulse").build(16)
    runs = {}
    for backend in ("python", "c"):
        solver = dataclasses.replace(scenario.config.solver, active_set_backend=backend)
        config = dataclasses.replace(scenario.config, solver=solver)
        runs[backend] = simulate_lipm(dataclasses.replace(scenario, config=config), bases, "pulse")
    python, native = runs["python"], runs["c"]
    statuses = [p.stats.status for p in native.plans]
    assert statuses == [p.stats.status for p in python.plans]
    assert statuses.count(ACTIVE_SET) > 0.9 * len(statuses)
    for a, b in zip(python.plans, native.plans, strict=True):
        assert np.abs(a.com_jerk - b.com_jerk).max() < 1e-8  # [m/s³], of jerks up to ~20
        assert np.abs(a.footholds - b.footholds).max() < 1e-10
    assert np.abs(python.trajectory["com"] - native.trajectory["com"]).max() < 1e-10


def test_without_the_kernel_auto_is_python_and_c_is_refused(monkeypatch):
    monkeypatch.setattr(active_set_native, "library_path", lambda: None)
    active_set_native.load.cache_clear()
    try:
        assert not active_set_native.available()
        assert resolve_backend("auto") == "python"
        assert DenseQpSolver().active_set_backend == "python"
        assert isinstance(DenseQpSolver().active_set_qp(np.eye(2)), ActiveSetQp)
        with pytest.raises(BadInput, match="native/qp/build.sh"):
            resolve_backend("c")
        run = simulate_lipm(scenarios.load("forward"), BasisChoice("pulse").build(16), "pulse")
        assert all(p.stats.feasible for p in run.plans)
    finally:
        active_set_native.load.cache_clear()


def test_an_unknown_backend_is_refused():
    with pytest.raises(BadInput):
        resolve_backend("fortran")
    data = {"duration_s": 2.0, "solver": {"active_set_backend": "fortran"}}
    with pytest.raises(ScenarioError, match="active_set_backend"):
        parse(data, "bad")


def test_a_scenario_chooses_the_backend_in_its_solver_table():
    scenario = parse({"duration_s": 2.0, "solver": {"active_set_backend": "python"}}, "s")
    assert scenario.config.solver.active_set_backend == "python"
    assert parse({"duration_s": 2.0}, "s").config.solver.active_set_backend == "auto"


@pytest.mark.parametrize(
    "table", [{"eps_abs": 0.0}, {"mu_in": -1.0}, {"max_iter": 0}, {"max_inner_iter": 0}]
)
def test_a_solver_table_refuses_settings_proxsuite_cannot_use(table):
    with pytest.raises(ScenarioError, match=r"\[solver\]"):
        parse({"duration_s": 2.0, "solver": table}, "bad")
