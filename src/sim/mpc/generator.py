"""The walking pattern generator: the yaw QP, then the position QP (eq. 7-11), every T.

Variables of the position QP: z = [c_x, c_y, F_x, F_y], the jerk coefficients of both
CoM axes (U_x = Φ_x c_x, U_y = Φ_y c_y) and the free footholds. The generator never
asks which basis it has: everything it needs from one is Φ.

Eq. (7), per axis a, with Z the CoP, V the CoM velocity and W the layout's weights:

    α/2 ||V_a - V_ref,a||² + β/2 ||Z_a - (W_fixed p_a + W_free F_a)||² + γ/2 ||Φ_a c_a||²

is a QP (eq. 8) whose coefficient blocks ``H_cc`` depend on the basis only, and whose
whole Hessian, gradient map and constraint structure depend on the basis and the
horizon's layout only. Both are condensed once, at construction (a ``_HorizonQp`` per
layout of the run); a solve fills in the state, the command and the yaws.
"""

import math
import time
from dataclasses import dataclass

import numpy as np

from sim.mpc.basis import shift_operator
from sim.mpc.config import GeneratorConfig, MpcWeights, mean_window_samples
from sim.mpc.constraints import CopRows, FootRows
from sim.mpc.lipm import Lipm
from sim.mpc.orientation import OrientationQp, YawLimits, YawPlan
from sim.mpc.plan import Bases, Plan, SolveStats
from sim.mpc.qp import DenseQpSolver, QpResult
from sim.mpc.steps import HorizonLayout, SupportSchedule


@dataclass
class _HorizonQp:
    """The position QP at one layout, condensed: everything but the state's share.

    ``g = K q`` with q = [com (row-major), world v_ref x then y, fixed footholds xy
    (row-major)], so a solve fills q and the rotated constraint rows in place.
    """

    layout: HorizonLayout
    hessian: dict[float, np.ndarray]  # per CoP weight β
    gradient_map: dict[float, np.ndarray]  # K per β
    q: np.ndarray
    g: np.ndarray
    c: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    cop: CopRows
    feet: FootRows
    yaw_limits: YawLimits
    land: np.ndarray  # per involved foothold, its landing sample clipped at 0
    free: np.ndarray  # foothold indices of the free footholds
    fixed: np.ndarray  # foothold indices of the fixed involved footholds


def _coefficient_hessian(phi, p_v, p_z, p_mean, n_mean: int, w: MpcWeights, beta: float):
    """Eq. (8)'s coefficient block of one axis, Φᵀ M Φ, at CoP weight β.

    Eq. (7)'s velocity, jerk and CoP terms plus the horizon-mean velocity term; P_v, P_z
    map the jerks to the sampled velocities and CoPs, ``p_mean`` to the mean velocity.
    """
    pv_phi, pz_phi, mean_phi = p_v @ phi, p_z @ phi, p_mean @ phi
    return (
        w.velocity * pv_phi.T @ pv_phi
        + w.mean_velocity * n_mean * np.outer(mean_phi, mean_phi)
        + w.jerk * phi.T @ phi
        + beta * pz_phi.T @ pz_phi
    )


def _orthonormalising(h_cc: np.ndarray) -> np.ndarray:
    """T such that Tᵀ H_cc T = I: Φ T has an identity coefficient Hessian.

    ``H_cc = L Lᵀ`` (eq. 8's coefficient block at the walking CoP weight), T = L⁻ᵀ: the
    QP in d = T⁻¹ c plans the same jerks U = Φ c = (Φ T) d. The condensed LIPM makes
    H_cc badly conditioned, more so the longer the horizon (2.8e4 at N_p = 16, 2.8e7 at
    64), and proxsuite's iterations grow with it: forward walking at N_p = 64 took 16
    (pulse) and 34 (Laguerre) a solve, and at 128 both hit the iteration cap in 9 solves
    of 10. In these coordinates it takes 3 to 5 at any horizon, with the same plans.
    """
    return np.linalg.inv(np.linalg.cholesky(h_cc)).T


class PatternGenerator:
    """Basis-function linear MPC for walking (the paper's WPG).

    Args:
        config: model, gait, constraint, weight and solver parameters.
        bases: Φ for the x, y and yaw jerks; each must span N_p samples.
        schedule: the run's support sequence.
    """

    def __init__(self, config: GeneratorConfig, bases: Bases, schedule: SupportSchedule):
        for axis in ("x", "y", "yaw"):
            basis = getattr(bases, axis)
            if basis.horizon != config.horizon:
                from sim.errors import BasisError

                raise BasisError(
                    f"the {axis} basis spans {basis.horizon} samples; the horizon has "
                    f"{config.horizon}"
                )
        self.config = config
        self.bases = bases
        self.schedule = schedule
        self.lipm = Lipm(config.com_height_m, config.period_s, config.horizon)
        self.solver = DenseQpSolver(config.solver)
        w = config.weights
        self.orientation = OrientationQp(
            self.lipm, bases.yaw, w.yaw_rate, w.yaw_jerk, config.hull.max_step_yaw_rad, self.solver
        )
        s_v, p_v = self.lipm.velocity
        s_z, p_z = self.lipm.cop
        self._s_v, self._s_z = s_v, s_z
        # DCM ξ = c + ċ / ω at the end of the horizon (terminal constraint)
        s_p, p_p = self.lipm.position
        omega = self.lipm.omega
        s_dcm_end = s_p[-1] + s_v[-1] / omega
        p_dcm_end = p_p[-1] + p_v[-1] / omega
        # the constrained CoP samples (and the terminal DCM): Z0 = S_con x̂
        self._cop_samples = np.arange(min(config.horizon, config.cop_samples))
        s_con = s_z[self._cop_samples]
        self._s_con = np.vstack([s_con, s_dcm_end]) if config.terminal_dcm else s_con
        # mean CoM velocity over the window's samples: a row over the state and over U
        n_p = config.horizon
        self._n_mean = n_mean = mean_window_samples(config)
        self._s_mean = s_v[:n_mean].mean(axis=0)
        p_mean = p_v[:n_mean].mean(axis=0)
        self._axes = []
        self._phi, self._shift = [], []  # per axis, in the QP's coordinates
        for basis in (bases.x, bases.y):
            phi = basis.matrix
            if config.cost_orthonormal:
                phi = phi @ _orthonormalising(
                    _coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, w.cop)
                )
            self._phi.append(phi)
            self._shift.append(shift_operator(phi))
            pv_phi, pz_phi = p_v @ phi, p_z @ phi
            mean_phi = p_mean @ phi
            h_cc = {
                cop: _coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, cop)
                for cop in (w.cop, w.cop_at_rest)
            }
            pz_con = pz_phi[self._cop_samples]
            if config.terminal_dcm:
                pz_con = np.vstack([pz_con, p_dcm_end @ phi])
            self._axes.append((phi, pv_phi, pz_phi, h_cc, mean_phi, pz_con))
        self._n_c = bases.x.n_inputs + bases.y.n_inputs
        s, p = self.lipm.state_maps  # eq. (2), flattened to one matrix product
        self._s_states, self._p_states = s.reshape(-1, 3), p.reshape(-1, n_p)
        self._s_zmp, self._p_zmp = s_z, p_z
        self._previous: Plan | None = None
        self._previous_x: np.ndarray | None = None
        self._replaced: tuple[Plan | None, np.ndarray | None] = (None, None)
        # from this sample on every horizon sample is in the final double support
        end_s = schedule.end_of_walking_s + config.timing.final_transfer_s
        self._last_layout_k = max(0, math.ceil(end_s / config.period_s - 1e-9))
        self._horizons = [self._condense(k) for k in range(self._last_layout_k + 1)]

    def solve(
        self,
        k: int,
        com: np.ndarray,
        yaw_state: np.ndarray,
        footholds: np.ndarray,
        velocity_ref: np.ndarray,
        hold: tuple[int, np.ndarray] | None = None,
    ) -> Plan:
        """Plan from the state at sample k.

        Solving again at the same sample (e.g. with a foothold held) warm-starts from the
        same previous plan as the first solve did.

        Args:
            k: sample index (t = k T).
            com: (3, 2) CoM position/velocity/acceleration, x and y columns.
            yaw_state: waist (θ, θ̇, θ̈).
            footholds: (n_footholds, 3) x, y, yaw of every foothold; the landed and frozen
                ones are used as given, the free ones only as a warm start.
            velocity_ref: (N_p, 3) reference (v_x, v_y, ω_z) at the horizon samples, in the
                robot's heading frame [m/s, m/s, rad/s].
            hold: (foothold, x y): keep that free foothold at this world position, or at
                the point of its kinematic hull nearest to it [m]. Its stance foot must
                have landed (a swing foot's target).
        """
        start = time.perf_counter()
        if self._previous is not None and self._previous.k == k:
            self._previous, self._previous_x = self._replaced
        self._replaced = (self._previous, self._previous_x)
        qp = self._horizons[min(k, self._last_layout_k)]
        layout = qp.layout
        warm = self._warm_start(k)
        yaw = self.orientation.solve(
            yaw_state,
            velocity_ref[:, 2],
            qp.yaw_limits,
            footholds[:, 2],
            None if warm is None else warm[0],
        )
        # a free foothold takes the waist yaw at its landing
        yaw_involved = np.where(layout.free, yaw.yaw[qp.land], footholds[layout.footholds, 2])
        h, g = self._position_qp(qp, com, yaw, yaw_involved, footholds, velocity_ref, hold)
        x0 = None
        if warm is not None:  # primal only: shifted multipliers cost more than they saved
            x0 = np.concatenate([warm[1], warm[2], footholds[qp.free, 0], footholds[qp.free, 1]])
        result = self.solver.solve(h, g, qp.c, qp.lower, qp.upper, x0)
        feasible = result.solved and yaw.result.solved
        if not feasible and self._previous_x is not None and x0 is not None:
            result.x = x0  # keep the previous plan, shifted by one sample
        plan = self._plan(k, com, yaw, layout, yaw_involved, footholds, result, start, feasible)
        self._previous = plan
        self._previous_x = result.x
        return plan

    def _condense(self, k: int) -> _HorizonQp:
        """Everything of the position QP at sample k that the state does not change."""
        layout = self.schedule.layout(k)
        m = len(layout.free_positions)
        n = self._n_c + 2 * m
        betas = (self.config.weights.cop, self.config.weights.cop_at_rest)
        costs = {beta: self._cost(layout, beta) for beta in betas}
        n_cop = 2 * self._s_con.shape[0]
        c = np.zeros((n_cop + 2 * m, n))
        lower, upper = np.empty(c.shape[0]), np.empty(c.shape[0])
        weights = layout.weights[self._cop_samples]
        if self.config.terminal_dcm:  # the last DCM is held in the last support region
            weights = np.vstack([weights, layout.weights[-1]])
        (*_, pz_x), (*_, pz_y) = self._axes
        cop_out, foot_out = zip(*((a[:n_cop], a[n_cop:]) for a in (c, lower, upper)), strict=True)
        cop = CopRows(weights, layout.free, pz_x, pz_y, self.config.polygon, cop_out)
        closing = self.schedule.n_footholds - 1 if self.schedule.n_steps else -1
        feet = FootRows(layout, self.schedule.sides, self._n_c, self.config.hull, closing, foot_out)
        return _HorizonQp(
            layout=layout,
            hessian={beta: cost[0] for beta, cost in costs.items()},
            gradient_map={beta: cost[1] for beta, cost in costs.items()},
            q=np.empty(costs[betas[0]][1].shape[1]),
            g=np.empty(n),
            c=c,
            lower=lower,
            upper=upper,
            cop=cop,
            feet=feet,
            yaw_limits=self.orientation.limits(layout),
            land=np.clip(layout.land_sample, 0, None),
            free=layout.footholds[layout.free],
            fixed=layout.footholds[~layout.free],
        )

    def _cost(self, layout: HorizonLayout, beta: float) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (7)-(8) at one layout: the Hessian H and the gradient map K (g = K q)."""
        wts, n_p, n_mean = self.config.weights, self.config.horizon, self._n_mean
        w_free = layout.weights[:, layout.free]
        w_fixed = layout.weights[:, ~layout.free]
        m, n_fixed = w_free.shape[1], w_fixed.shape[1]
        n = self._n_c + 2 * m
        h = np.zeros((n, n))
        k_map = np.zeros((n, 6 + 2 * n_p + 2 * n_fixed))
        h_ff = beta * w_free.T @ w_free + 1e-9 * np.eye(m)
        col = 0
        for a, (phi, pv_phi, pz_phi, h_cc, mean_phi, _) in enumerate(self._axes):
            cs = slice(col, col + phi.shape[1])
            fs = slice(self._n_c + a * m, self._n_c + (a + 1) * m)
            h[cs, cs] = h_cc[beta]
            h_cf = -beta * pz_phi.T @ w_free
            h[cs, fs], h[fs, cs], h[fs, fs] = h_cf, h_cf.T, h_ff
            state = slice(a, 6, 2)  # x̂ of axis a in com.ravel()
            k_map[cs, state] = (
                wts.velocity * pv_phi.T @ self._s_v
                + wts.mean_velocity * n_mean * np.outer(mean_phi, self._s_mean)
                + beta * pz_phi.T @ self._s_z
            )
            k_map[fs, state] = -beta * w_free.T @ self._s_z
            # -α Vᵀ v_ref - α_mean n mean(v_ref) mean(V) over the window's n samples,
            # and n mean = sum
            v_ref = slice(6 + a * n_p, 6 + (a + 1) * n_p)
            k_map[cs, v_ref] = -wts.velocity * pv_phi.T
            window = slice(6 + a * n_p, 6 + a * n_p + n_mean)
            k_map[cs, window] -= wts.mean_velocity * mean_phi[:, None]
            fixed = slice(6 + 2 * n_p + a, None, 2)  # the fixed footholds' a, row-major
            k_map[cs, fixed] = -beta * pz_phi.T @ w_fixed
            k_map[fs, fixed] = beta * w_free.T @ w_fixed
            col += phi.shape[1]
        return h, k_map

    def _position_qp(
        self, qp: _HorizonQp, com, yaw: YawPlan, yaw_involved, footholds, velocity_ref, hold
    ):
        """Fill the gradient and the constraint rows of this solve; (H, g)."""
        wts, n_p = self.config.weights, self.config.horizon
        beta = wts.cop_at_rest if not velocity_ref.any() else wts.cop
        q = qp.q
        q[:6] = com.ravel()
        # the heading-frame command rotated into the world by the planned waist yaw
        cos, sin = np.cos(yaw.yaw), np.sin(yaw.yaw)
        v_x, v_y = velocity_ref[:, 0], velocity_ref[:, 1]
        q[6 : 6 + n_p] = cos * v_x - sin * v_y
        q[6 + n_p : 6 + 2 * n_p] = sin * v_x + cos * v_y
        fixed_xy = footholds[qp.fixed, :2]
        q[6 + 2 * n_p :] = fixed_xy.ravel()
        np.dot(qp.gradient_map[beta], q, out=qp.g)
        qp.cop.update(yaw_involved, self._s_con @ com, fixed_xy)
        qp.feet.update(yaw_involved, footholds[qp.feet.fixed_predecessors, :2])
        if hold is not None:
            foothold, xy = hold
            j = np.flatnonzero(qp.free == foothold)
            if j.size:
                qp.feet.hold(int(j[0]), footholds[qp.feet.predecessors[j[0]], :2], xy)
        return qp.hessian[beta], qp.g

    def _warm_start(self, k: int):
        """The previous coefficients shifted by one sample, if the last solve was k - 1."""
        prev = self._previous
        if prev is None or prev.k != k - 1 or not self.config.solver.warm_start:
            return None
        n_x = self.bases.x.n_inputs
        x_prev = self._previous_x
        return (
            self.bases.yaw.shift @ prev.yaw.coefficients,
            self._shift[0] @ x_prev[:n_x],
            self._shift[1] @ x_prev[n_x : self._n_c],
        )

    def _plan(
        self, k, com, yaw, layout, yaw_involved, footholds, result: QpResult, start, feasible
    ):
        n_x = self.bases.x.n_inputs
        c_x, c_y = result.x[:n_x], result.x[n_x : self._n_c]
        free = layout.footholds[layout.free]
        m = len(free)
        planned = footholds.copy()
        planned[free, 0] = result.x[self._n_c : self._n_c + m]
        planned[free, 1] = result.x[self._n_c + m :]
        planned[layout.footholds, 2] = yaw_involved
        n_p = self.config.horizon
        jerk = np.empty((n_p, 2))
        jerk[:, 0] = self._phi[0] @ c_x
        jerk[:, 1] = self._phi[1] @ c_y
        states = (self._s_states @ com + self._p_states @ jerk).reshape(n_p, 3, 2)
        zmp = self._s_zmp @ com + self._p_zmp @ jerk
        cycle_ms = (time.perf_counter() - start) * 1e3
        n_var = result.x.shape[0]
        return Plan(
            k=k,
            com_jerk=jerk,
            com=states,
            zmp=zmp,
            yaw=yaw,
            footholds=planned,
            stats=SolveStats(
                cycle_ms=cycle_ms,
                solver_ms=result.solve_ms + yaw.result.solve_ms,
                iterations=result.iterations,
                yaw_iterations=yaw.result.iterations,
                n_variables=n_var,
                n_constraints=result.z.shape[0],
                status=result.status,
                feasible=feasible,
            ),
        )
