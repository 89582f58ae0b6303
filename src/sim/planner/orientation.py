"""The orientation QP (eq. 9 of the paper, docs/model.md), solved before the position QP.

The waist yaw follows a triple integrator like one CoM axis (eq. 2) with its jerk
parametrised by a basis, U_θ = Φ_θ c_θ. A foot takes the waist's yaw at the instant it
lands, so the feet stay aligned with the waist (the β term of eq. 9 is met by
construction) and the only constraint left is the yaw change between consecutive
footholds. The QP is then

    min_c  α/2 ||Θ̇(c) - ω_ref||² + γ/2 ||Φ_θ c||²   s.t.  |θ_i - θ_p| <= Δθ_max

and its Hessian never changes: the unconstrained optimum, and the yaws and rates it
plans, are one matrix product from the state and the command, and proxsuite is called
only when that optimum violates a yaw limit. The limit rows of a layout are condensed
once (``limits``); a solve only shifts their bounds.
"""

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.planner.basis import Basis
from sim.planner.lipm import Lipm
from sim.planner.qp import DenseQpSolver, QpResult
from sim.planner.steps import HorizonLayout


@dataclass(frozen=True)
class YawLimits:
    """The yaw-step limits of one layout, |θ_i - θ_p| <= Δθ_max, condensed.

    With θ the planned waist yaws followed by the run's foothold yaws (the stance feet
    already fixed), row i's step is ``θ[land[i]] - θ[pred[i]]``.

    Attributes:
        rows: (n_free, n) rows of θ_i - θ_p over c_θ, one per free foothold i.
        land: horizon sample at which each free foothold lands.
        pred: where its predecessor p's yaw is: its landing sample if p is free, else
            N_p plus p's foothold index.
    """

    rows: np.ndarray
    land: np.ndarray
    pred: np.ndarray


@dataclass
class YawPlan:
    """Result of the orientation QP (one per solve: not frozen, whose init costs 3x more).

    Attributes:
        coefficients: c_θ.
        jerk: waist yaw jerk over the horizon [rad/s³], (N_p,).
        yaw: waist yaw at the horizon samples [rad], (N_p,).
        yaw_rate: waist yaw rate at the horizon samples [rad/s], (N_p,).
        result: the solver's report (``iterations == 0`` when the unconstrained optimum held).
        build_ms: time to build the QP [ms].
    """

    coefficients: np.ndarray
    jerk: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    result: QpResult
    build_ms: float


class OrientationQp:
    """Eq. (9) over one horizon, with a fixed basis on the yaw jerk.

    Args:
        lipm: the prediction model (only its T and N_p matter here).
        basis: Φ_θ.
        rate_weight: α, on the yaw-rate error [1/(rad/s)²].
        jerk_weight: γ, on the yaw jerk [1/(rad/s³)²].
        max_step_yaw_rad: largest yaw change between consecutive footholds [rad].
        solver: the QP solver to use when a limit is active.
    """

    def __init__(
        self,
        lipm: Lipm,
        basis: Basis,
        rate_weight: float,
        jerk_weight: float,
        max_step_yaw_rad: float,
        solver: DenseQpSolver,
    ):
        self.basis = basis
        self.max_step_yaw_rad = max_step_yaw_rad
        self.solver = solver
        phi = basis.matrix
        s_p, p_p = lipm.position
        s_v, p_v = lipm.velocity
        self._s_p, self._s_v = s_p, s_v
        self._pp_phi = p_p @ phi
        self._pv_phi = p_v @ phi
        self._rate_weight = rate_weight
        self._h = rate_weight * self._pv_phi.T @ self._pv_phi + jerk_weight * phi.T @ phi
        n, n_p = basis.n_inputs, basis.horizon
        self._n, self._n_p = n, n_p
        # the unconstrained optimum c = -H⁻¹ g, g = α (P_vΦ)ᵀ (S_v x̂ - ω_ref), and what
        # it plans, as one map from [x̂; ω_ref]: rows [c; θ; θ̇; jerk]
        to_gradient = rate_weight * self._pv_phi.T @ np.hstack([s_v, -np.eye(n_p)])
        coefficients = -np.linalg.solve(self._h, to_gradient)
        #: [c; θ; θ̇; jerk] per unit change of c
        self._per_coefficient = np.vstack([np.eye(n), self._pp_phi, self._pv_phi, phi])
        self._response = self._per_coefficient @ coefficients
        self._response[n : n + n_p, :3] += s_p  # the state's own share of θ and θ̇
        self._response[n + n_p : n + 2 * n_p, :3] += s_v
        self._no_multipliers: dict[int, np.ndarray] = {}  # per limit row count, read-only

    def limits(self, layout: HorizonLayout) -> YawLimits:
        """Condense the limit rows of a layout (once per layout)."""
        land = dict(zip(layout.footholds.tolist(), layout.land_sample.tolist(), strict=True))
        free = layout.footholds[layout.free].tolist()
        pred = layout.predecessor[layout.free].tolist()
        land_i = np.array([land[i] for i in free], dtype=int)
        pred_i = np.array([land[p] if p in free else self._n_p + p for p in pred], dtype=int)
        rows = self._pp_phi[land_i].reshape(-1, self._n).copy()
        for row, p in zip(rows, pred, strict=True):
            if p in free:
                row -= self._pp_phi[land[p]]
        return YawLimits(rows, land_i, pred_i)

    def problem(
        self, state: np.ndarray, rate_ref: np.ndarray, limits: YawLimits, foothold_yaw: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Eq. (9) as a QP: (H, g, C, l, u), ``min ½ cᵀ H c + gᵀ c  s.t.  l <= C c <= u``.

        Args: as for ``solve``.
        """
        g = self._rate_weight * self._pv_phi.T @ (self._s_v @ state - rate_ref)
        yaws = np.concatenate((self._s_p @ state, foothold_yaw))  # the yaws at c = 0
        offset = yaws[limits.land] - yaws[limits.pred]
        limit = self.max_step_yaw_rad
        return self._h, g, limits.rows, -limit - offset, limit - offset

    def solve(
        self,
        state: np.ndarray,
        rate_ref: np.ndarray,
        limits: YawLimits,
        foothold_yaw: np.ndarray,
        warm_start: np.ndarray | Callable[[], np.ndarray | None] | None,
    ) -> YawPlan:
        """Plan the waist yaw over the horizon.

        Args:
            state: waist (θ, θ̇, θ̈) [rad, rad/s, rad/s²].
            rate_ref: yaw-rate reference at the horizon samples [rad/s], (N_p,).
            limits: the layout's limit rows, from ``limits``.
            foothold_yaw: yaw of every foothold of the run; the fixed stance feet of free
                footholds are read from it [rad].
            warm_start: previous coefficients shifted, or None, or a function that gives
                them (called only when proxsuite solves).
        """
        start = time.perf_counter()
        plan = self._response.dot(np.concatenate((state, rate_ref)))
        n, n_p = self._n, self._n_p
        build_ms = (time.perf_counter() - start) * 1e3
        result = None
        if limits.rows.shape[0]:
            yaws = np.concatenate((plan[n : n + n_p], foothold_yaw))
            step = yaws.take(limits.land) - yaws.take(limits.pred)
            if not np.abs(step).max() <= self.max_step_yaw_rad:  # NaN fails too
                result = self.solver.solve(
                    *self.problem(state, rate_ref, limits, foothold_yaw), warm_start
                )
                plan = plan + self._per_coefficient.dot(result.x - plan[:n])
        if result is None:
            n_rows = limits.rows.shape[0]
            no_multipliers = self._no_multipliers.get(n_rows)
            if no_multipliers is None:
                no_multipliers = self._no_multipliers[n_rows] = np.zeros(n_rows)
            result = QpResult(plan[:n], no_multipliers, True, "UNCONSTRAINED", 0, 0.0)
        return YawPlan(
            plan[:n],
            plan[n + 2 * n_p :],
            plan[n : n + n_p],
            plan[n + n_p : n + 2 * n_p],
            result,
            build_ms,
        )
