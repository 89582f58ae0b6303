import numpy as np
import pytest

from sim.errors import BasisError
from sim.planner.basis import from_matrix, haar, haar_matrix, laguerre, laguerre_functions, pulse


def test_laguerre_rows_are_orthonormal_over_a_long_horizon():
    rows = laguerre_functions(pole=0.3, n_functions=10, n_samples=400)
    assert np.max(np.abs(rows.T @ rows - np.eye(10))) < 1e-12


def test_laguerre_as_printed_in_eq16_would_not_be_orthonormal():
    # eq. (16) prints sqrt(1 - a²) below the diagonal; our recursion uses (1 - a²).
    a, n = 0.5, 3
    beta = np.sqrt(1 - a * a)
    a_printed = np.array([[a, 0, 0], [beta, a, 0], [-a * beta, beta, a]])
    l_k = beta * np.array([1.0, -a, a * a])
    rows = []
    for _ in range(400):
        rows.append(l_k)
        l_k = a_printed @ l_k
    rows = np.array(rows)
    assert np.max(np.abs(rows.T @ rows - np.eye(n))) > 0.1
    ours = laguerre_functions(a, n, 400)
    assert np.max(np.abs(ours.T @ ours - np.eye(n))) < 1e-12


def test_laguerre_first_function_is_eq14():
    a = 0.3
    rows = laguerre_functions(a, 4, 3)
    assert np.allclose(rows[0], np.sqrt(1 - a * a) * np.array([1, -a, a * a, -(a**3)]))


def test_laguerre_with_zero_pole_and_full_size_is_the_pulse_basis():
    assert np.array_equal(laguerre(16, 0.0, 16).matrix, pulse(16).matrix)


@pytest.mark.parametrize("n", [2, 4, 8, 16, 64])
def test_haar_is_orthonormal(n):
    h = haar_matrix(n)
    assert np.allclose(h @ h.T, np.eye(n), atol=1e-14)
    assert np.allclose(h.T @ h, np.eye(n), atol=1e-14)


def test_haar_matches_the_papers_four_sample_example_eq27():
    r = 1 / np.sqrt(2)
    expected = np.array(
        [[0.5, 0.5, 0.5, 0.5], [0.5, 0.5, -0.5, -0.5], [r, -r, 0, 0], [0, 0, r, -r]]
    )
    assert np.allclose(haar_matrix(4), expected)


def test_haar_blocking_keeps_the_requested_coefficients():
    basis = haar(16, keep=13)
    assert basis.matrix.shape == (16, 13)
    # blocked columns are orthonormal, and the near future keeps full resolution
    assert np.allclose(basis.matrix.T @ basis.matrix, np.eye(13))
    assert np.allclose(haar(16).matrix @ haar(16).matrix.T, np.eye(16))


def test_shift_of_the_pulse_basis_is_the_exact_shift():
    u = np.arange(16.0)
    shifted = pulse(16).matrix @ (pulse(16).shift @ u)
    assert np.allclose(shifted, np.append(u[1:], u[-1]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: laguerre(16, 1.0, 10),
        lambda: laguerre(16, -0.1, 10),
        lambda: laguerre(16, 0.3, 0),
        lambda: laguerre(16, 0.3, 17),
        lambda: haar(12),
        lambda: haar(16, keep=0),
        lambda: from_matrix(np.ones((16, 3))),  # rank 1
        lambda: from_matrix(np.ones(16)),  # 1-D
        lambda: from_matrix(np.eye(16)[:, :0]),  # no columns
        lambda: from_matrix(np.full((16, 2), np.nan)),
    ],
)
def test_bad_bases_are_refused_with_a_basis_error(make):
    with pytest.raises(BasisError):
        make()


def test_a_user_basis_is_just_a_matrix():
    rng = np.random.default_rng(0)
    basis = from_matrix(rng.normal(size=(16, 5)), "random")
    assert basis.n_inputs == 5 and basis.horizon == 16 and basis.name == "random"
