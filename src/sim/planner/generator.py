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
from sim.planner.condensed import Condenser, HorizonQp, followed_command, guess_map
from sim.planner.config import GeneratorConfig
from sim.planner.constraints import FootHull
from sim.planner.lipm import Lipm
from sim.planner.orientation import OrientationQp, YawPlan
from sim.planner.plan import Bases, Plan, SolveStats
from sim.planner.qp import ACTIVE_SET, DenseQpSolver, QpResult
from sim.planner.soft_rows import SOFT, solve_softened
from sim.planner.steps import SupportSchedule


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
        condenser = Condenser(config, bases, self.lipm, self.orientation, schedule, self.solver)
        self._condenser = condenser
        n_p = config.horizon
        self._phi = condenser.phi
        s_z, p_z = self.lipm.cop
        self._n_x, self._n_c = condenser.n_x, condenser.n_c
        shifts = condenser.shifts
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
        self._command_map = condenser.command_gradient()
        self._previous: Plan | None = None
        self._previous_x: np.ndarray | None = None
        # the signed active rows of the last position QP (the next one's guess)
        self._previous_active: np.ndarray | None = None
        self._previous_qp: HorizonQp | None = None  # the QP they are of
        self._replaced: tuple = (None, None, None, None)
        #: ρ of the terminal-DCM and CoP rows' slacks [1/m²] of the softened QP solved when
        #: the hard one is infeasible (planner/soft_rows.py); 0: none, the previous plan kept
        self.soft_dcm_weight = 0.0
        self.soft_cop_weight = 0.0
        # from this sample on every horizon sample is in the final double support
        end_s = schedule.end_of_walking_s + config.timing.final_transfer_s
        self._last_layout_k = max(0, math.ceil(end_s / config.period_s - 1e-9))
        self._horizons: list[HorizonQp | None] = [
            self._condenser.condense(k) for k in range(self._last_layout_k + 1)
        ]
        if config.solver.guess_active_set:  # the guess maps of consecutive solves, made once
            for previous, qp in zip(self._horizons, self._horizons[1:], strict=False):
                if previous.row_key != qp.row_key:
                    qp.guess_maps[previous.row_key] = guess_map(previous.row_ids, qp.row_ids)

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
            qp = self._horizons[k] = self._condenser.condense(k)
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
        previous_yaw = None if warm is None else self._previous.yaw.coefficients

        def shifted_yaw() -> np.ndarray | None:
            """The previous yaw plan shifted, made only when proxsuite solves the yaw QP."""
            return None if previous_yaw is None else self.bases.yaw.shift.dot(previous_yaw)

        yaw = self.orientation.solve(
            yaw_state, velocity_ref[:, 2], qp.yaw_limits, footholds[:, 2], shifted_yaw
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
        if not result.solved and self.soft_dcm_weight > 0.0 and yaw.result.solved:
            soft = solve_softened(
                self.solver,
                h,
                g,
                rows.c,
                rows.lower,
                rows.upper,
                qp.row_ids,
                qp.n_cop_rows,
                self.soft_dcm_weight,
                self.soft_cop_weight,
                shifted(),
            )
            if soft.solved:
                soft.status = SOFT
                result = soft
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
        matched = qp.guess_maps.get(previous.row_key)
        if matched is None:  # but for consecutive layouts, made at construction
            matched = qp.guess_maps[previous.row_key] = guess_map(previous.row_ids, qp.row_ids)
        at, same = matched
        return np.where(same, active.take(at), 0.0)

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
        if np.count_nonzero(yaw.yaw):
            np.multiply(np.cos(yaw.yaw)[:, None], command, out=self._command[0])
            np.multiply(np.sin(yaw.yaw)[:, None], command, out=self._command[1])
        else:  # walking straight: cos θ = 1, sin θ = 0
            np.copyto(self._command[0], command)
            self._command[1] = 0.0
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
