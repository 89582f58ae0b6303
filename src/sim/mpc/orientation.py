"""The orientation QP (eq. 9), solved before the position QP.

The waist yaw follows a triple integrator like one CoM axis (eq. 2) with its jerk
parametrised by a basis, U_θ = Φ_θ c_θ. A foot takes the waist's yaw at the instant it
lands, so the feet stay aligned with the waist (the β term of eq. 9 is met by
construction) and the only constraint left is the yaw change between consecutive
footholds. The QP is then

    min_c  α/2 ||Θ̇(c) - ω_ref||² + γ/2 ||Φ_θ c||²   s.t.  |θ_i - θ_p| <= Δθ_max

and its Hessian never changes: the unconstrained optimum is one matrix product, and
proxsuite is called only when that optimum violates a yaw limit. The limit rows of a
layout are condensed once (``limits``); a solve only shifts their bounds.
"""

import time
from dataclasses import dataclass

import numpy as np

from sim.mpc.basis import Basis
from sim.mpc.lipm import Lipm
from sim.mpc.qp import DenseQpSolver, QpResult
from sim.mpc.steps import HorizonLayout


@dataclass(frozen=True)
class YawLimits:
    """The yaw-step limits of one layout, |θ_i - θ_p| <= Δθ_max, condensed.

    Attributes:
        rows: (n_free, n) rows of θ_i - θ_p over c_θ, one per free foothold i.
        land: horizon sample at which each free foothold lands.
        pred_land: the sample its predecessor p lands at, where p is free.
        free_pred: bool per row: p is free too (else its yaw is fixed).
        fixed_pred: the foothold index of each fixed p.
    """

    rows: np.ndarray
    land: np.ndarray
    pred_land: np.ndarray
    free_pred: np.ndarray
    fixed_pred: np.ndarray


@dataclass(frozen=True)
class YawPlan:
    """Result of the orientation QP.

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
        self._h_inv = np.linalg.inv(self._h)

    def limits(self, layout: HorizonLayout) -> YawLimits:
        """Condense the limit rows of a layout (once per layout)."""
        land = dict(zip(layout.footholds.tolist(), layout.land_sample.tolist(), strict=True))
        free = layout.footholds[layout.free].tolist()
        pred = layout.predecessor[layout.free].tolist()
        free_pred = np.array([p in free for p in pred], dtype=bool)
        land_i = np.array([land[i] for i in free], dtype=int)
        pred_land = np.array([land[p] for p in pred if p in free], dtype=int)
        rows = self._pp_phi[land_i].reshape(-1, self.basis.n_inputs).copy()
        rows[free_pred] -= self._pp_phi[pred_land]
        fixed_pred = np.array([p for p in pred if p not in free], dtype=int)
        return YawLimits(rows, land_i, pred_land, free_pred, fixed_pred)

    def solve(
        self,
        state: np.ndarray,
        rate_ref: np.ndarray,
        limits: YawLimits,
        foothold_yaw: np.ndarray,
        warm_start: np.ndarray | None,
    ) -> YawPlan:
        """Plan the waist yaw over the horizon.

        Args:
            state: waist (θ, θ̇, θ̈) [rad, rad/s, rad/s²].
            rate_ref: yaw-rate reference at the horizon samples [rad/s], (N_p,).
            limits: the layout's limit rows, from ``limits``.
            foothold_yaw: yaw of every foothold of the run; the fixed stance feet of free
                footholds are read from it [rad].
            warm_start: previous coefficients shifted, or None.
        """
        start = time.perf_counter()
        rate0 = self._s_v @ state
        g = self._rate_weight * self._pv_phi.T @ (rate0 - rate_ref)
        yaw0 = self._s_p @ state
        c, lower, upper = self._limit_rows(limits, yaw0, foothold_yaw)
        coefficients = -self._h_inv @ g
        build_ms = (time.perf_counter() - start) * 1e3
        step = c @ coefficients
        if c.shape[0] == 0 or ((step >= lower) & (step <= upper)).all():
            result = QpResult(coefficients, np.zeros(c.shape[0]), True, "UNCONSTRAINED", 0, 0.0)
        else:
            result = self.solver.solve(self._h, g, c, lower, upper, warm_start)
            coefficients = result.x
        return YawPlan(
            coefficients=coefficients,
            jerk=self.basis.matrix @ coefficients,
            yaw=yaw0 + self._pp_phi @ coefficients,
            yaw_rate=rate0 + self._pv_phi @ coefficients,
            result=result,
            build_ms=build_ms,
        )

    def _limit_rows(
        self, limits: YawLimits, yaw0: np.ndarray, foothold_yaw: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """|θ_i - θ_p| <= Δθ_max for every free foothold i stepping from foothold p."""
        offset = yaw0[limits.land]
        offset[limits.free_pred] -= yaw0[limits.pred_land]
        offset[~limits.free_pred] -= foothold_yaw[limits.fixed_pred]
        return limits.rows, -self.max_step_yaw_rad - offset, self.max_step_yaw_rad - offset
