"""The walking pattern generator: the yaw QP, then the position QP (eq. 7-11), every T.

Equation numbers are the paper's (docs/model.md).

Variables of the position QP: z = [c_x, c_y, F_x, F_y], the jerk coefficients of both
CoM axes (U_x = Φ_x c_x, U_y = Φ_y c_y) and the free footholds. The generator never
asks which basis it has: everything it needs from one is Φ.

Eq. (7), per axis a, with Z the CoP, V the CoM velocity and W the layout's weights:

    α/2 ||V_a - V_ref,a||² + β/2 ||Z_a - (W_fixed p_a + W_free F_a)||² + γ/2 ||Φ_a c_a||²

is a QP (eq. 8) whose coefficient blocks ``H_cc`` depend on the basis only, and whose
whole Hessian, gradient map and constraint structure depend on the basis and the
horizon's layout only. Both are condensed once, at construction (a ``HorizonQp`` per
layout of the run); a solve fills in the state, the command and the yaws.

A solve is a few whole-array products, because at N_p = 16 a small numpy operation
costs about as much as the arithmetic of the whole QP: the gradient and every
constraint offset come out of one product of a small per-layout map with what the solve
knows (the CoM state and the fixed footholds), plus one product of a map shared by all
layouts with the rotated command; the plan's jerks, states and CoPs come out of one
product per axis with the solved coefficients.
"""

import math
import time

import numpy as np

from sim.errors import BadInput
from sim.planner.basis import shift_operator
from sim.planner.condensed import (
    HorizonQp,
    coefficient_hessian,
    followed_command,
    orthonormalising,
)
from sim.planner.config import GeneratorConfig, mean_window_samples
from sim.planner.constraints import FootHull, RotatedRows, StateColumns, cop_rows, foot_rows
from sim.planner.lipm import Lipm
from sim.planner.orientation import OrientationQp, YawPlan
from sim.planner.plan import Bases, Plan, SolveStats
from sim.planner.qp import ACTIVE_SET, DenseQpSolver, QpResult
from sim.planner.steps import HorizonLayout, SupportSchedule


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
        self._phi, shifts = [], []  # per axis, in the QP's coordinates
        for basis in (bases.x, bases.y):
            phi = basis.matrix
            if config.cost_orthonormal:
                phi = phi @ orthonormalising(
                    coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, w.cop)
                )
            self._phi.append(phi)
            shifts.append(shift_operator(phi))
            pv_phi, pz_phi = p_v @ phi, p_z @ phi
            mean_phi = p_mean @ phi
            h_cc = {
                cop: coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, cop)
                for cop in (w.cop, w.cop_at_rest)
            }
            pz_con = pz_phi[self._cop_samples]
            if config.terminal_dcm:
                pz_con = np.vstack([pz_con, p_dcm_end @ phi])
            self._axes.append((phi, pv_phi, pz_phi, h_cc, mean_phi, pz_con))
        self._n_x = bases.x.n_inputs
        self._n_c = self._n_x + bases.y.n_inputs
        self._shift = np.zeros((self._n_c, self._n_c))  # both axes' shift_operator
        self._shift[: self._n_x, : self._n_x] = shifts[0]
        self._shift[self._n_x :, self._n_x :] = shifts[1]
        # the plan, [jerk; (c, ċ, c̈) per sample; CoP] (5 N_p rows, an axis per column),
        # is traj_state @ x̂ plus, per axis, traj_coefficients @ c (eq. 2)
        s, p = self.lipm.state_maps
        s_states, p_states = s.reshape(-1, 3), p.reshape(-1, n_p)
        self._traj_state = np.vstack([np.zeros((n_p, 3)), s_states, s_z])
        self._traj_coefficients = [np.vstack([phi, p_states @ phi, p_z @ phi]) for phi in self._phi]
        # the command rotated by the planned yaws, [cos θ v; sin θ v], and its share of g
        self._command = np.zeros((2, n_p, 2))
        self._command_map = self._command_gradient()
        self._previous: Plan | None = None
        self._previous_x: np.ndarray | None = None
        # the signed active rows of the last position QP (the next one's guess)
        self._previous_active: np.ndarray | None = None
        self._previous_qp: HorizonQp | None = None  # the QP they are of
        self._replaced: tuple = (None, None, None, None)
        # from this sample on every horizon sample is in the final double support
        end_s = schedule.end_of_walking_s + config.timing.final_transfer_s
        self._last_layout_k = max(0, math.ceil(end_s / config.period_s - 1e-9))
        self._horizons: list[HorizonQp | None] = [
            self._condense(k) for k in range(self._last_layout_k + 1)
        ]

    def rescheduled(self, k: int) -> None:
        """The schedule's times changed from sample k on (a retimed step): re-condense.

        The horizons from k on are condensed again when first solved.
        """
        schedule = self.schedule
        end_s = schedule.end_of_walking_s + self.config.timing.final_transfer_s
        self._last_layout_k = max(0, math.ceil(end_s / self.config.period_s - 1e-9))
        kept = self._horizons[: max(0, min(k, self._last_layout_k))]
        self._horizons = kept + [None] * max(0, self._last_layout_k + 1 - len(kept))

    def _horizon(self, k: int) -> HorizonQp:
        """The condensed QP of the horizon at sample k (the last one past the walk)."""
        k = min(k, self._last_layout_k)
        qp = self._horizons[k]
        if qp is None:
            qp = self._horizons[k] = self._condense(k)
        return qp

    def solve(
        self,
        k: int,
        com: np.ndarray,
        yaw_state: np.ndarray,
        footholds: np.ndarray,
        velocity_ref: np.ndarray,
        hold: tuple[int, np.ndarray] | None = None,
        hold_hull: FootHull | None = None,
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
                robot's heading frame [m/s, m/s, rad/s]. It is taken as zero at the samples
                after the schedule's last landing, where the plan stands (see
                ``HorizonQp.stand_from``).
            hold: (foothold, x y): keep that free foothold at this world position, or at
                the point of its kinematic hull nearest to it [m]. Its stance foot must
                have landed (a swing foot's target).
            hold_hull: a larger hull the held foothold may use beyond the generator's
                (a recovery step), its inner bound the generator's; None: the generator's.
        """
        start = time.perf_counter()
        if footholds.ndim != 2 or footholds.shape[1] != 3:
            raise BadInput(f"footholds must be (n_footholds, 3) x, y, yaw; got {footholds.shape}")
        if self._previous is not None and self._previous.k == k:
            (self._previous, self._previous_x, self._previous_active, self._previous_qp) = (
                self._replaced
            )
        self._replaced = (
            self._previous,
            self._previous_x,
            self._previous_active,
            self._previous_qp,
        )
        qp = self._horizon(k)
        layout = qp.layout
        velocity_ref = followed_command(velocity_ref, qp.stand_from)
        warm = self._warm_start(k)
        yaw = self.orientation.solve(
            yaw_state,
            velocity_ref[:, 2],
            qp.yaw_limits,
            footholds[:, 2],
            None if warm is None else self.bases.yaw.shift.dot(self._previous.yaw.coefficients),
        )
        # a free foothold takes the waist yaw at its landing
        yaw_involved = np.where(layout.free, yaw.yaw.take(qp.land), footholds.take(qp.involved_yaw))
        h_key, h, g = self._position_qp(
            qp, com, yaw, yaw_involved, footholds, velocity_ref, hold, hold_hull
        )
        rows = qp.rows
        active_set = qp.active_sets.get(h_key)
        if active_set is None and self.solver.settings.guess_active_set:
            active_set = qp.active_sets[h_key] = self.solver.active_set_qp(h)  # once per β used

        def shifted() -> np.ndarray | None:
            """The previous plan shifted by one sample, made only when proxsuite needs it.

            Primal only: shifted multipliers cost more than they saved.
            """
            if warm is None:
                return None
            return np.concatenate((self._shift.dot(warm), footholds.take(qp.free_xy)))

        result = self.solver.solve(
            h,
            g,
            rows.c,
            rows.lower,
            rows.upper,
            shifted,
            None,
            active_set,
            self._guess(qp),
        )
        feasible = result.solved and yaw.result.solved
        if not feasible and self._previous_x is not None:
            x0 = shifted()
            if x0 is not None:
                result.x = x0  # keep the previous plan, shifted by one sample
        plan = self._plan(
            k, com, yaw_state, yaw, qp, yaw_involved, footholds, result, start, feasible
        )
        self._previous = plan
        self._previous_x = result.x
        active = np.sign(result.z)  # the active-set solver's z is 0 off its rows
        if result.status != ACTIVE_SET:
            active[np.abs(result.z) <= self.config.solver.eps_abs] = 0.0
        self._previous_active = active
        self._previous_qp = qp
        return plan

    def _guess(self, qp: HorizonQp) -> np.ndarray:
        """The last solve's active rows as a guess for this QP's: each row by what it holds.

        A CoP row takes the previous solve's row of the same instant (one sample further
        in that horizon), a foot row its foothold's; a row the last QP did not have starts
        inactive.
        """
        active, previous = self._previous_active, self._previous_qp
        if active is None:
            return qp.no_active
        if previous is qp or previous.row_key == qp.row_key:
            return active
        ids = previous.row_ids
        at = np.minimum(np.searchsorted(ids, qp.row_ids), ids.shape[0] - 1)
        return np.where(ids.take(at) == qp.row_ids, active.take(at), 0.0)

    def _condense(self, k: int) -> HorizonQp:
        """Everything of the position QP at sample k that the state does not change."""
        layout = self.schedule.layout(k)
        n_fixed = len(layout.fixed_positions)
        columns = StateColumns(n=6 + 2 * n_fixed, fixed_start=6)
        weights = layout.weights[self._cop_samples]
        if self.config.terminal_dcm:  # the last DCM is held in the last support region
            weights = np.vstack([weights, layout.weights[-1]])
        (*_, pz_x), (*_, pz_y) = self._axes
        cop = cop_rows(weights, layout.free, pz_x, pz_y, self._s_con, self.config.polygon, columns)
        closing = self.schedule.closing_footholds
        feet = foot_rows(layout, self.schedule.sides, self._n_c, self.config.hull, closing, columns)
        rows = RotatedRows([cop, feet], inner_width=self.config.hull.inner_width_m)
        hessian, affine = {}, {}
        for beta in (self.config.weights.cop, self.config.weights.cop_at_rest):
            hessian[beta], gradient_map = self._cost(layout, beta)
            affine[beta] = np.vstack([gradient_map, rows.offset_map])

        def flat(footholds: np.ndarray, column: int) -> np.ndarray:
            return 3 * np.asarray(footholds, dtype=int) + column

        free = layout.footholds[layout.free]
        fixed = layout.footholds[~layout.free]
        n_cop = cop.x.shape[0]
        row_ids = self._row_ids(k, n_cop // 2, free)
        return HorizonQp(
            layout=layout,
            n_variables=self._n_c + 2 * len(layout.free_positions),
            hessian=hessian,
            active_sets={},
            affine=affine,
            known=np.zeros(columns.n),
            rows=rows,
            no_active=np.zeros(rows.n_rows),
            row_ids=row_ids,
            row_key=row_ids.tobytes(),
            n_cop_rows=n_cop,
            yaw_limits=self.orientation.limits(layout),
            land=np.clip(layout.land_sample, 0, None),
            free=free,
            fixed_xy=np.column_stack([flat(fixed, 0), flat(fixed, 1)]).ravel(),
            free_xy=np.concatenate([flat(free, 0), flat(free, 1)]),
            involved_yaw=flat(layout.footholds, 2),
            stand_from=self.schedule.first_standing_sample(k),
        )

    def _row_ids(self, k: int, n_block: int, free: np.ndarray) -> np.ndarray:
        """What each row of the QP at sample k holds, ascending: the guess is matched on it.

        A CoP row (along, then across) its absolute sample k + i, the terminal DCM rows
        their own ids, a foot row its foothold and axis; so the guess of a CoP row is the
        previous solve's row of the same instant, one sample further in its horizon.
        """
        samples = k + self._cop_samples
        big = 1 << 40
        along, across = [samples], [2 * big + samples]
        if n_block > len(samples):  # the terminal DCM rows
            along.append([big])
            across.append([3 * big])
        feet = 4 * big + np.column_stack((2 * free, 2 * free + 1)).ravel()
        return np.concatenate([*along, *across, feet]).astype(np.int64)

    def _cost(self, layout: HorizonLayout, beta: float) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (7)-(8) at one layout: the Hessian H and the gradient's known-vector map K.

        g = K [com.ravel(); fixed footholds xy, row-major] plus the command's share,
        ``_command_gradient`` (which no layout changes).
        """
        wts, n_mean = self.config.weights, self._n_mean
        w_free = layout.weights[:, layout.free]
        w_fixed = layout.weights[:, ~layout.free]
        m, n_fixed = w_free.shape[1], w_fixed.shape[1]
        n = self._n_c + 2 * m
        h = np.zeros((n, n))
        k_map = np.zeros((n, 6 + 2 * n_fixed))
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
            fixed = slice(6 + a, None, 2)  # the fixed footholds' a, row-major
            k_map[cs, fixed] = -beta * pz_phi.T @ w_fixed
            k_map[fs, fixed] = beta * w_free.T @ w_fixed
            col += phi.shape[1]
        return h, k_map

    def _command_gradient(self) -> np.ndarray:
        """The command's share of g's coefficient rows, a map from [cos θ v; sin θ v].

        Over the world-frame command it is -α Vᵀ v_ref - α_mean n mean(v_ref) mean(V)
        (eq. 7 and the horizon-mean velocity term, over the window's n samples: n mean =
        sum); the columns are then spread over cos θ v and sin θ v ((N_p, 2) each,
        row-major), as v_world,x = cos θ v_x - sin θ v_y, v_world,y = sin θ v_x + cos θ v_y.
        """
        wts, n_p, n_mean = self.config.weights, self.config.horizon, self._n_mean
        world = np.zeros((self._n_c, 2 * n_p))  # over [v_world,x; v_world,y]
        col = 0
        for a, (phi, pv_phi, _, _, mean_phi, _) in enumerate(self._axes):
            cs = slice(col, col + phi.shape[1])
            world[cs, a * n_p : (a + 1) * n_p] = -wts.velocity * pv_phi.T
            world[cs, a * n_p : a * n_p + n_mean] -= wts.mean_velocity * mean_phi[:, None]
            col += phi.shape[1]
        world_x, world_y = world[:, :n_p], world[:, n_p:]
        spread = np.zeros((self._n_c, 2, n_p, 2))
        spread[:, 0, :, 0], spread[:, 0, :, 1] = world_x, world_y
        spread[:, 1, :, 0], spread[:, 1, :, 1] = world_y, -world_x
        return spread.reshape(self._n_c, 4 * n_p)

    def _position_qp(
        self,
        qp: HorizonQp,
        com,
        yaw: YawPlan,
        yaw_involved,
        footholds,
        velocity_ref,
        hold,
        hold_hull=None,
    ):
        """Fill the gradient and the constraint rows of this solve; (β, H, g)."""
        wts = self.config.weights
        beta = wts.cop if np.count_nonzero(velocity_ref) else wts.cop_at_rest
        known = qp.known
        known[:6] = com.ravel()
        footholds.take(qp.fixed_xy, out=known[6:])
        g_and_offsets = qp.affine[beta].dot(known)
        n = qp.n_variables
        # the heading-frame command, to be rotated into the world by the planned waist yaw
        command = velocity_ref[:, :2]
        np.multiply(np.cos(yaw.yaw)[:, None], command, out=self._command[0])
        np.multiply(np.sin(yaw.yaw)[:, None], command, out=self._command[1])
        g_and_offsets[: self._n_c] += self._command_map.dot(self._command.ravel())
        qp.rows.update(yaw_involved, g_and_offsets[n:])
        if hold is not None:
            foothold, xy = hold
            j = np.flatnonzero(qp.free == foothold)
            if j.size:
                j = int(j[0])
                stance = int(qp.layout.predecessor[qp.layout.free_positions[j]])
                if stance in qp.free:
                    raise ValueError(f"foothold {foothold}'s stance foot is not fixed yet")
                wider = None
                if hold_hull is not None:
                    wider = hold_hull.bounds(int(self.schedule.sides[foothold]), closing=False)
                qp.rows.hold(qp.n_cop_rows + 2 * j, footholds[stance, :2], xy, wider)
        return beta, qp.hessian[beta], g_and_offsets[:n]

    def _warm_start(self, k: int) -> np.ndarray | None:
        """The previous position coefficients, if the last solve was k - 1 (to be shifted)."""
        prev = self._previous
        if prev is None or prev.k != k - 1 or not self.config.solver.warm_start:
            return None
        return self._previous_x[: self._n_c]

    def _plan(
        self,
        k,
        com,
        yaw_state,
        yaw,
        qp: HorizonQp,
        yaw_involved,
        footholds,
        result: QpResult,
        start,
        ok,
    ):
        x, n_x, n_c, n_p = result.x, self._n_x, self._n_c, self.config.horizon
        trajectory = self._traj_state.dot(com)
        trajectory[:, 0] += self._traj_coefficients[0].dot(x[:n_x])
        trajectory[:, 1] += self._traj_coefficients[1].dot(x[n_x:n_c])
        jerk = trajectory[:n_p]
        states = trajectory[n_p : 4 * n_p].reshape(n_p, 3, 2)
        zmp = trajectory[4 * n_p :]
        planned = np.array(footholds, dtype=float, order="C")  # put indexes it flat
        planned.put(qp.free_xy, x[n_c:])
        planned.put(qp.involved_yaw, yaw_involved)
        yaw_result = yaw.result
        # positional: the cycle's own objects, made with as few calls as possible
        stats = SolveStats(
            0.0,
            result.solve_ms + yaw_result.solve_ms,
            result.iterations,
            yaw_result.iterations,
            x.shape[0],
            result.z.shape[0],
            result.status,
            ok,
        )
        plan = Plan(
            k,
            jerk,
            states,
            zmp,
            yaw,
            planned,
            stats,
            np.array(com, dtype=float),
            np.array(yaw_state, dtype=float),
        )
        stats.cycle_ms = (time.perf_counter() - start) * 1e3
        return plan
