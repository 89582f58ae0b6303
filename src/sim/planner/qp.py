"""A thin layer over proxsuite's dense QP: settings, warm start, timing, status.

Solves ``min ½ zᵀ H z + gᵀ z  s.t.  l <= C z <= u``. A solver object is kept per problem
size, so a walking run (whose size changes with the gait phase) reuses its workspace:
the first problem of a size is set up with ``init`` (which computes proxsuite's Ruiz
equilibration), later ones with ``update``, keeping that equilibration. Any scaling
gives the same optimum, and recomputing it is a large share of the solver's time.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import proxsuite

from sim.errors import BadInput
from sim.planner import active_set_native
from sim.planner.active_set import ActiveSetQp

_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_STATUS_NAMES = {s: s.name for s in proxsuite.proxqp.QPSolverOutput.__members__.values()}
_SOLVED_NAME = _SOLVED.name
#: the status of a solve that the guessed active set settled, without proxsuite
ACTIVE_SET = "ACTIVE_SET"


@dataclass(frozen=True)
class SolverSettings:
    """proxsuite settings that matter for the walking QPs.

    Attributes:
        eps_abs: absolute tolerance on the KKT residuals. 1e-8, not 1e-6: the walking QP
            is flat along some jerk directions (small Hessian eigenvalues), so a looser
            tolerance stops visibly short of the optimum; 1e-8 costs about one more
            iteration.
        eps_infeasible: primal/dual infeasibility tolerances. proxsuite's 1e-4 default
            reports warm-started walking QPs as "primal infeasible" when they are not.
        max_iter: cap on proxsuite's outer (augmented Lagrangian) iterations.
        max_inner_iter: cap on its inner (semi-smooth Newton) iterations per outer one.
            Far below proxsuite's default of 1500, so that an infeasible long-horizon
            solve stops within tens of milliseconds; converged solves never need more.
        warm_start: start from the previous plan shifted by one sample (primal only:
            shifted multipliers save an iteration but make each solve slower).
        mu_in: initial proximal parameter of the inequalities. proxsuite's 1e-1 suits a
            cold start; from a shifted previous solution 1e-4 needs about half the
            iterations.
        reuse_preconditioner: keep the equilibration of the first problem of a size.
        guess_active_set: try the caller's guess of the active rows first
            (``active_set.ActiveSetQp``), proxsuite only when it does not converge.
        active_set_backend: who computes the guessed active set's passes and point:
            ``c`` (``active_set_native.NativeActiveSetQp``, the compiled kernel: it must
            be built), ``python`` (``active_set.ActiveSetQp``), or ``auto``: ``c`` when
            the kernel is built, else ``python``. Both give the optimum to round-off
            (their plans agree to ~1e-9, not to the last bit); the one used is
            ``DenseQpSolver.active_set_backend`` (and a run summary's
            ``mpc.active_set_backend``).
    """

    eps_abs: float = 1e-8
    eps_infeasible: float = 1e-10
    max_iter: int = 200
    max_inner_iter: int = 20
    warm_start: bool = True
    mu_in: float = 1e-4
    reuse_preconditioner: bool = True
    guess_active_set: bool = True
    active_set_backend: str = "auto"


@dataclass
class QpResult:
    """What one solve gave.

    Attributes:
        x: primal solution (or the warm start if the solve failed).
        z: inequality multipliers.
        solved: proxsuite reported PROXQP_SOLVED.
        status: proxsuite's status name, or ``ACTIVE_SET`` when the guessed active set
            gave the optimum without proxsuite.
        iterations: proxsuite's iterations, or the active-set passes.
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
        self._zeros: dict[int, np.ndarray] = {}  # the multipliers' start, per row count
        self._reuse = self.settings.reuse_preconditioner
        self._warm = self.settings.warm_start
        #: ``c`` or ``python``: ``settings.active_set_backend`` resolved
        self.active_set_backend = resolve_backend(self.settings.active_set_backend)
        self._workspace = active_set_native.Workspace() if self.active_set_backend == "c" else None

    def active_set_qp(self, h: np.ndarray) -> ActiveSetQp | active_set_native.NativeActiveSetQp:
        """The guessed-active-set solver of Hessian H, of this solver's backend."""
        if self.active_set_backend == "c":
            return active_set_native.NativeActiveSetQp(h, self._workspace)
        return ActiveSetQp(h)

    def condensed_active_sets(
        self, hessians: dict, c: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> dict:
        """The active-set solvers to make with a layout's Hessians (per key), H factored.

        With the C kernel, H's Cholesky factor (a few µs) is made with the rest of the
        layout, for every Hessian, and bound to the layout's rows (C, l, u, filled in
        place per solve); the Python one's H⁻¹ (about 50 µs each) waits for the first
        solve of its β (``active_set_qp``), and nothing is made with the guess off.
        """
        if not self.settings.guess_active_set or self.active_set_backend != "c":
            return {}
        made = {key: self.active_set_qp(h) for key, h in hessians.items()}
        for qp in made.values():
            qp.prepare()
            qp.bind(c, lower, upper)
        return made

    def _new_solver(self, n: int, n_in: int) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(n, 0, n_in)
        s = qp.settings
        s.eps_abs = self.settings.eps_abs
        s.eps_rel = 0.0
        s.eps_primal_inf = self.settings.eps_infeasible
        s.eps_dual_inf = self.settings.eps_infeasible
        s.max_iter = self.settings.max_iter
        s.max_iter_in = self.settings.max_inner_iter
        s.default_mu_in = self.settings.mu_in
        s.verbose = False
        s.initial_guess = (
            proxsuite.proxqp.InitialGuess.WARM_START
            if self.settings.warm_start
            else proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
        )
        return qp

    def solve(
        self,
        h: np.ndarray,
        g: np.ndarray,
        c: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        x0: np.ndarray | Callable[[], np.ndarray | None] | None = None,
        z0: np.ndarray | None = None,
        active_set: ActiveSetQp | None = None,
        active: np.ndarray | None = None,
    ) -> QpResult:
        """Solve one QP; never raises on an infeasible or failed problem.

        The arrays are handed to proxsuite as they are (Fortran-ordered H and C are not
        faster to update). The first problem of a size is set up with ``init``, later ones
        with ``update`` (positional arguments: proxsuite's keyword parsing costs as much as
        a small product), keeping the equilibration unless ``reuse_preconditioner`` is off.

        Args:
            h: Hessian H (n x n).
            g: gradient g (n,).
            c: inequality rows C (n_in x n).
            lower: l (n_in,).
            upper: u (n_in,).
            x0: primal warm start (used if ``settings.warm_start``), or a function that
                gives it (or None), called only when proxsuite solves.
            z0: inequality multipliers to start from; zeros if None.
            active_set: H's active-set solver; with ``active``, the guessed active set is
                tried first (status ``ACTIVE_SET``, iterations its passes), and proxsuite
                solves only when the guess does not converge.
            active: the guess, per row -1 (lower bound), 0 or +1 (upper bound).
        """
        start = time.perf_counter()
        if active is not None and active_set is not None and self.settings.guess_active_set:
            guessed = active_set.solve(g, c, lower, upper, active, self.settings.eps_abs)
            if guessed is not None:
                x, z, passes = guessed
                solve_ms = (time.perf_counter() - start) * 1e3
                return QpResult(x, z, True, ACTIVE_SET, passes, solve_ms)
        if callable(x0):
            x0 = x0()
        n_in = c.shape[0]
        key = (h.shape[0], n_in)
        qp = self._solvers.get(key)
        if qp is None:
            qp = self._solvers[key] = self._new_solver(*key)
            qp.init(h, g, None, None, c, lower, upper)
        elif self._reuse:
            qp.update(h, g, None, None, c, lower, upper)  # update_preconditioner=False
        else:
            qp.init(h, g, None, None, c, lower, upper)
        if self._warm and x0 is not None:
            if z0 is None:
                z0 = self._zeros.get(n_in)
                if z0 is None:
                    z0 = self._zeros[n_in] = np.zeros(n_in)
            qp.solve(x0, None, z0)
        else:
            qp.solve()
        solve_ms = (time.perf_counter() - start) * 1e3
        results = qp.results
        info = results.info
        status = info.status
        solved = status == _SOLVED
        x = results.x.copy()
        if not (solved and np.isfinite(x).all()):
            solved = False
            x = x0.copy() if x0 is not None else np.zeros(h.shape[0])
        name = _SOLVED_NAME if status == _SOLVED else _STATUS_NAMES[status]  # enums hash slowly
        return QpResult(x, results.z.copy(), solved, name, info.iter, solve_ms)


def resolve_backend(backend: str) -> str:
    """``SolverSettings.active_set_backend`` as the backend to use, ``c`` or ``python``.

    Raises:
        BadInput: for an unknown name, or ``c`` when the kernel is not built.
    """
    if backend == "auto":
        return "c" if active_set_native.available() else "python"
    if backend == "c":
        active_set_native.load()  # says how to build it when it is not
        return "c"
    if backend == "python":
        return "python"
    raise BadInput(f"active_set_backend must be 'auto', 'c' or 'python', got {backend!r}")
