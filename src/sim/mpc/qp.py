"""A thin layer over proxsuite's dense QP: settings, warm start, timing, status.

Solves ``min ½ zᵀ H z + gᵀ z  s.t.  l <= C z <= u``. A solver object is kept per problem
size, so a walking run (whose size changes with the gait phase) reuses its
factorisation workspace.
"""

import time
from dataclasses import dataclass

import numpy as np
import proxsuite

_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


@dataclass(frozen=True)
class SolverSettings:
    """proxsuite settings that matter for the walking QPs.

    Attributes:
        eps_abs: absolute tolerance on the KKT residuals.
        eps_infeasible: primal/dual infeasibility tolerances. proxsuite's 1e-4 default
            reports warm-started walking QPs as "primal infeasible" when they are not.
        max_iter: iteration cap.
        warm_start: start from the previous plan shifted by one sample.
    """

    eps_abs: float = 1e-6
    eps_infeasible: float = 1e-10
    max_iter: int = 200
    warm_start: bool = True


@dataclass
class QpResult:
    """What one solve gave.

    Attributes:
        x: primal solution (or the warm start if the solve failed).
        z: inequality multipliers.
        solved: proxsuite reported PROXQP_SOLVED.
        status: proxsuite's status name.
        iterations: solver iterations.
        solve_ms: wall time of the solver call alone [ms].
    """

    x: np.ndarray
    z: np.ndarray
    solved: bool
    status: str
    iterations: int
    solve_ms: float


class DenseQpSolver:
    """Reusable proxsuite dense solvers, one per (n_variables, n_inequalities)."""

    def __init__(self, settings: SolverSettings | None = None):
        self.settings = settings or SolverSettings()
        self._solvers: dict[tuple[int, int], proxsuite.proxqp.dense.QP] = {}

    def _solver(self, n: int, n_in: int) -> proxsuite.proxqp.dense.QP:
        qp = self._solvers.get((n, n_in))
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(n, 0, n_in)
            s = qp.settings
            s.eps_abs = self.settings.eps_abs
            s.eps_rel = 0.0
            s.eps_primal_inf = self.settings.eps_infeasible
            s.eps_dual_inf = self.settings.eps_infeasible
            s.max_iter = self.settings.max_iter
            s.verbose = False
            s.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START
                if self.settings.warm_start
                else proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
            )
            self._solvers[(n, n_in)] = qp
        return qp

    def solve(
        self,
        h: np.ndarray,
        g: np.ndarray,
        c: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        x0: np.ndarray | None = None,
        z0: np.ndarray | None = None,
    ) -> QpResult:
        """Solve one QP; never raises on an infeasible or failed problem."""
        n, n_in = h.shape[0], c.shape[0]
        qp = self._solver(n, n_in)
        start = time.perf_counter()
        qp.init(h, g, None, None, c, lower, upper)
        if self.settings.warm_start and x0 is not None:
            qp.solve(x0, None, z0 if z0 is not None else np.zeros(n_in))
        else:
            qp.solve()
        solve_ms = (time.perf_counter() - start) * 1e3
        info = qp.results.info
        solved = info.status == _SOLVED
        x = qp.results.x.copy()
        if not (solved and np.all(np.isfinite(x))):
            solved = False
            x = x0.copy() if x0 is not None else np.zeros(n)
        return QpResult(
            x=x,
            z=qp.results.z.copy(),
            solved=solved,
            status=info.status.name,
            iterations=int(info.iter),
            solve_ms=solve_ms,
        )
