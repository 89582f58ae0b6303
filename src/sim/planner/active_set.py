"""A guessed active set, checked against proxsuite's own stopping test, before proxsuite.

The walking QPs ``min ½ zᵀ H z + gᵀ z  s.t.  l <= C z <= u`` of consecutive solves have
nearly the same active rows (mostly the terminal DCM and a closing step's hull, rarely a
CoP sample), and H is fixed per horizon layout. With a guess of the active rows A and
their sides (+1: C_i z = u_i, -1: C_i z = l_i), the KKT conditions restricted to A are
one linear system (the Schur complement of H):

    (C_A H⁻¹ C_Aᵀ) λ_A = C_A z_u - b_A,   z = z_u - H⁻¹ C_Aᵀ λ_A,   z_u = -H⁻¹ g,

with H⁻¹ computed once; λ are the multipliers in proxsuite's sign convention (λ > 0 on an
upper bound). A row violated by more than ``eps_abs`` joins A, a multiplier of the wrong
sign leaves it (but for an equality row, l = u, whose multiplier may take either sign), a
few times (a primal-dual active-set iteration). The point is accepted only when it passes
the test proxsuite stops on at ``eps_rel = 0``: every row within ``eps_abs`` of its
bounds and ``||H z + g + Cᵀ λ||∞ <= eps_abs``; with the multipliers of the right sign,
zero off A and the rows of A exactly at their bounds it is the QP's optimum (H is
positive definite, so the optimum is unique), closer to it than proxsuite's own stopping
point, which leaves some complementarity slack. Otherwise the caller solves with
proxsuite.
"""

import numpy as np

#: active-set changes tried before giving up (most solves need none or one)
MAX_PASSES = 4


class ActiveSetQp:
    """The QPs of one Hessian H: H and its inverse, computed once (per horizon layout).

    Args:
        h: H (n x n), positive definite.
    """

    def __init__(self, h: np.ndarray):
        self.h = h
        self.h_inverse = np.linalg.inv(h)

    def prepare(self) -> None:
        """Nothing to do: H⁻¹ is made at construction."""

    def bind(self, c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Nothing to keep: the rows are read at every solve."""

    def solve(
        self,
        g: np.ndarray,
        c: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        active: np.ndarray,
        eps_abs: float,
    ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """The optimum from a guessed active set, or None if the guess did not converge.

        Args:
            g: gradient (n,).
            c: rows C (n_in x n).
            lower: l (n_in,).
            upper: u (n_in,).
            active: the guess, per row -1 (at its lower bound), 0 or +1 (at its upper
                bound); not modified.
            eps_abs: proxsuite's absolute tolerance on the primal and dual residuals.

        Returns:
            (z, λ (n_in,), passes), λ zero off the active rows; None when the guess
            needed more than ``MAX_PASSES`` changes or its system was singular.
        """
        h_inverse = self.h_inverse
        z_free = -h_inverse.dot(g)
        hi, lo = upper + eps_abs, lower - eps_abs
        equality = lower >= upper  # a held row: its multiplier may take either sign
        any_equality = np.count_nonzero(equality)
        for passes in range(1, MAX_PASSES + 2):
            rows = active.nonzero()[0]
            if rows.shape[0]:
                sides = active.take(rows)
                c_a = c.take(rows, axis=0)
                c_a_t = c_a.T
                g_a = h_inverse.dot(c_a_t)  # H⁻¹ C_Aᵀ
                gap = c_a.dot(z_free)
                gap -= np.where(sides > 0, upper.take(rows), lower.take(rows))
                lam = solve_positive_definite(c_a.dot(g_a), gap)
                if lam is None:
                    return None
                z = z_free - g_a.dot(lam)
                wrong = lam * sides < 0.0
                if any_equality:
                    wrong &= ~equality.take(rows)
                n_wrong = np.count_nonzero(wrong)
            else:
                z, n_wrong = z_free, 0
            cz = c.dot(z)
            above, below = cz > hi, cz < lo
            if not (n_wrong or np.count_nonzero(above) or np.count_nonzero(below)):
                residual = self.h.dot(z)
                residual += g
                multipliers = np.zeros(c.shape[0])
                if rows.shape[0]:
                    residual += c_a_t.dot(lam)
                    multipliers[rows] = lam
                if not np.abs(residual).max() <= eps_abs:  # NaN fails too
                    return None
                return z, multipliers, passes
            active = active.copy()
            if n_wrong:
                active[rows[wrong]] = 0
            active[above] = 1
            active[below] = -1
        return None


def solve_positive_definite(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The solution of a x = b, a small symmetric positive definite; None if a is singular.

    Gaussian elimination without pivoting (a positive definite matrix needs none) on
    Python floats: up to 3 x 3 (most walking QPs have 1-3 active rows) it is cheaper than
    ``np.linalg.solve``'s call; larger systems go to it.
    """
    m = b.shape[0]
    if m > 3:
        try:
            return np.linalg.solve(a, b)
        except np.linalg.LinAlgError:
            return None
    rows, rhs = a.tolist(), b.tolist()
    tiny = 1e-13 * max(rows[i][i] for i in range(m))
    for i in range(m):
        row_i, pivot = rows[i], rows[i][i]
        if not pivot > tiny:  # NaN fails too
            return None
        for j in range(i + 1, m):
            row_j = rows[j]
            f = row_j[i] / pivot
            for q in range(i + 1, m):
                row_j[q] -= f * row_i[q]
            rhs[j] -= f * rhs[i]
    x = [0.0] * m
    for i in range(m - 1, -1, -1):
        row_i, total = rows[i], rhs[i]
        for q in range(i + 1, m):
            total -= row_i[q] * x[q]
        x[i] = total / row_i[i]
    return np.array(x)
