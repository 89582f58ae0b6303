"""The orientation QP (eq. 9), solved before the position QP.

The waist yaw follows a triple integrator like one CoM axis (eq. 2) with its jerk
parametrised by a basis, U_θ = Φ_θ c_θ. A foot takes the waist's yaw at the instant it
lands, so the feet stay aligned with the waist (the β term of eq. 9 is met by
construction) and the only constraint left is the yaw change between consecutive
footholds. The QP is then

    min_c  α/2 ||Θ̇(c) - ω_ref||² + γ/2 ||Φ_θ c||²   s.t.  |θ_i - θ_p| <= Δθ_max

and its Hessian never changes: the unconstrained optimum is one matrix product, and
proxsuite is called only when that optimum violates a yaw limit.
"""

import time
from dataclasses import dataclass

import numpy as np

from sim.mpc.basis import Basis
from sim.mpc.lipm import Lipm
from sim.mpc.qp import DenseQpSolver, QpResult
from sim.mpc.steps import HorizonLayout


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

    def solve(
        self,
        state: np.ndarray,
        rate_ref: np.ndarray,
        layout: HorizonLayout,
        fixed_yaw: dict[int, float],
        warm_start: np.ndarray | None,
    ) -> YawPlan:
        """Plan the waist yaw over the horizon.

        Args:
            state: waist (θ, θ̇, θ̈) [rad, rad/s, rad/s²].
            rate_ref: yaw-rate reference at the horizon samples [rad/s], (N_p,).
            layout: which footholds land in the horizon, and which are free.
            fixed_yaw: yaw of the fixed footholds that free ones step from [rad].
            warm_start: previous coefficients shifted, or None.
        """
        start = time.perf_counter()
        g = self._rate_weight * self._pv_phi.T @ (self._s_v @ state - rate_ref)
        yaw0 = self._s_p @ state
        c, lower, upper = self._limit_rows(layout, yaw0, fixed_yaw)
        coefficients = -self._h_inv @ g
        build_ms = (time.perf_counter() - start) * 1e3
        if c.shape[0] == 0 or np.all((c @ coefficients >= lower) & (c @ coefficients <= upper)):
            result = QpResult(coefficients, np.zeros(c.shape[0]), True, "UNCONSTRAINED", 0, 0.0)
        else:
            result = self.solver.solve(self._h, g, c, lower, upper, warm_start)
            coefficients = result.x
        jerk = self.basis.matrix @ coefficients
        return YawPlan(
            coefficients=coefficients,
            jerk=jerk,
            yaw=yaw0 + self._pp_phi @ coefficients,
            yaw_rate=self._s_v @ state + self._pv_phi @ coefficients,
            result=result,
            build_ms=build_ms,
        )

    def _limit_rows(
        self, layout: HorizonLayout, yaw0: np.ndarray, fixed_yaw: dict[int, float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """|θ_i - θ_p| <= Δθ_max for every free foothold i stepping from foothold p."""
        rows, lower, upper = [], [], []
        land = dict(zip(layout.footholds.tolist(), layout.land_sample.tolist(), strict=True))
        free = layout.footholds[layout.free].tolist()
        for i, p in zip(free, layout.predecessor[layout.free].tolist(), strict=True):
            s = land[i]
            row = self._pp_phi[s].copy()
            offset = yaw0[s]
            if p in free:
                row -= self._pp_phi[land[p]]
                offset -= yaw0[land[p]]
            else:
                offset -= fixed_yaw[p]
            rows.append(row)
            lower.append(-self.max_step_yaw_rad - offset)
            upper.append(self.max_step_yaw_rad - offset)
        n = self.basis.n_inputs
        return np.array(rows).reshape(-1, n), np.array(lower), np.array(upper)
