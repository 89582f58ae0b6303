"""The position QP with its CoP and terminal-DCM rows softened: a plan for any state.

A capture walk starts from the measured state of a pushed robot. Pushed sideways or
diagonally beyond what one step can catch, no plan keeps the CoP in the support polygons
and the horizon's last DCM in the last support region together: the QP is infeasible and
its iterate is not a plan. Softened, each CoP and terminal-DCM row gets a slack s_i,

    min ½ zᵀ H z + gᵀ z + ½ Σ ρ_i s_i²   s.t.  l_i <= C_i z + s_i <= u_i  (CoP, DCM rows),
                                                l_j <= C_j z <= u_j         (foot rows),

which is feasible for every state (the foot hull alone always is, and with a jerk
free at every sample so are the CoP rows: they may stay hard): the plan nearest to the
infeasible one's constraints in the weighted sense. The terminal DCM's slack is
weighted less than the CoP's, so a push that cannot be caught within the horizon leaves
the horizon's end DCM outside the last foot (the robot takes more steps after it) rather
than a CoP off the soles, which the robot cannot make.
"""

import numpy as np

from sim.planner.qp import DenseQpSolver, QpResult

#: the status of a plan solved softened (its hard QP was infeasible)
SOFT = "SOFT"
#: ``HorizonQp.row_ids`` of the terminal DCM rows (along, across): 1 << 40 and 3 << 40
_DCM_IDS = (1 << 40, 3 << 40)


def solve_softened(
    solver: DenseQpSolver,
    h: np.ndarray,
    g: np.ndarray,
    c: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    row_ids: np.ndarray,
    n_cop_rows: int,
    dcm_weight: float,
    cop_weight: float,
    x0: np.ndarray | None,
) -> QpResult:
    """Solve the QP with slacks on its first ``n_cop_rows`` rows; the result without them.

    Args:
        solver: the generator's solver (a workspace per size is kept).
        h: the hard QP's Hessian (n x n).
        g: its gradient (n,).
        c: its inequality rows (n_in x n), as handed to :meth:`DenseQpSolver.solve`.
        lower: their lower bounds (n_in,).
        upper: their upper bounds (n_in,).
        row_ids: what each row holds (``HorizonQp.row_ids``): the terminal DCM rows are told
            apart from the CoP rows by it.
        n_cop_rows: the CoP and terminal-DCM rows, the first rows of ``c``.
        dcm_weight: ρ of the terminal-DCM rows' slacks [1/m²].
        cop_weight: ρ of the CoP rows' slacks [1/m²]; 0: the CoP rows stay hard (with a
            jerk free at every sample, as the pulse basis's, they can always be met).
        x0: the hard QP's warm start, or None.

    Returns:
        The solve, its ``x`` and ``z`` cut to the hard QP's variables and rows.
    """
    n = h.shape[0]
    dcm = np.isin(row_ids[:n_cop_rows], _DCM_IDS)
    soft = np.flatnonzero(dcm | (cop_weight > 0.0))  # the rows with a slack
    rho = np.where(dcm[soft], dcm_weight, cop_weight)
    m = len(soft)
    hs = np.zeros((n + m, n + m))
    hs[:n, :n] = h
    hs[n:, n:] = np.diag(rho)
    gs = np.concatenate([g, np.zeros(m)])
    cs = np.zeros((c.shape[0], n + m))
    cs[:, :n] = c
    cs[soft, n + np.arange(m)] = 1.0
    start = None
    if x0 is not None:
        start = np.concatenate([x0, np.zeros(m)])
    result = solver.solve(hs, gs, cs, lower, upper, start)
    result.x = result.x[:n]
    return result
