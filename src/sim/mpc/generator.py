"""The walking pattern generator: the yaw QP, then the position QP (eq. 7-11), every T.

Variables of the position QP: z = [c_x, c_y, F_x, F_y], the jerk coefficients of both
CoM axes (U_x = Φ_x c_x, U_y = Φ_y c_y) and the free footholds. The generator never
asks which basis it has: everything it needs from one is Φ.

Eq. (7), per axis a, with Z the CoP, V the CoM velocity and W the layout's weights:

    α/2 ||V_a - V_ref,a||² + β/2 ||Z_a - (W_fixed p_a + W_free F_a)||² + γ/2 ||Φ_a c_a||²

is a QP (eq. 8) whose coefficient blocks ``H_cc`` depend on the basis only: they are
condensed once, at construction.
"""

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from sim.mpc.basis import Basis
from sim.mpc.constraints import FootHull, SupportPolygon, cop_rows, foot_rows
from sim.mpc.lipm import Lipm
from sim.mpc.orientation import OrientationQp, YawPlan
from sim.mpc.qp import DenseQpSolver, QpResult, SolverSettings
from sim.mpc.steps import GaitTiming, SupportSchedule


@dataclass(frozen=True)
class MpcWeights:
    """Weights of eq. (7) and eq. (9).

    Herdt et al.'s velocity / CoP / jerk weights (1, 1e-6, 1e-5) plus a term on the
    horizon-mean velocity; with a terminal DCM constraint (GeneratorConfig.terminal_dcm)
    that term cannot be met by a CoM running away at the horizon's end. Measured in the
    LIPM (forward / sidewalk / turn, pulse): +7 / +2 / +4 % velocity error, against
    -2 / -54 / -1 % without the mean term. A CoP weight of 1e-2 instead of 1e-6 changes
    the plans by < 0.1 % and conditions the QP better.

    Attributes:
        velocity: α, CoM velocity tracking, sample by sample [1/(m/s)²].
        mean_velocity: weight on the error of the CoM velocity averaged over the horizon,
            per sample [1/(m/s)²]. The sample-by-sample term alone makes the optimum walk
            too slowly when the gait needs a large sway (sidewalking at 0.2 m/s came out
            57-83 % slow): the sway costs it more than the lost mean speed.
        cop: β, CoP centring on the footholds [1/m²].
        cop_at_rest: β when the command is zero over the horizon, so the robot stops with
            its CoM between the feet (with β = 1e-2 it stopped 9 cm behind them).
        jerk: γ, CoM jerk [1/(m/s³)²].
        yaw_rate: α of eq. (9) [1/(rad/s)²].
        yaw_jerk: jerk regularisation of eq. (9) [1/(rad/s³)²].
    """

    velocity: float = 1.0
    mean_velocity: float = 10.0
    cop: float = 1e-2
    cop_at_rest: float = 10.0
    jerk: float = 1e-5
    yaw_rate: float = 1.0
    yaw_jerk: float = 1e-4


@dataclass(frozen=True)
class GeneratorConfig:
    """Everything the pattern generator is parametrised by (defaults: the paper's).

    Attributes:
        com_height_m: LIPM height h [m].
        period_s: sampling period T [s].
        horizon: N_p.
        timing: step durations.
        polygon: CoP region around a foot.
        hull: kinematic hull of the footholds.
        weights: cost weights.
        solver: proxsuite settings.
    """

    com_height_m: float = 0.877
    period_s: float = 0.1
    horizon: int = 16
    timing: GaitTiming = field(default_factory=GaitTiming)
    polygon: SupportPolygon = field(default_factory=SupportPolygon)
    hull: FootHull = field(default_factory=FootHull)
    weights: MpcWeights = field(default_factory=MpcWeights)
    solver: SolverSettings = field(default_factory=SolverSettings)
    terminal_dcm: bool = True


@dataclass(frozen=True)
class Bases:
    """One basis per input channel: x jerk, y jerk, yaw jerk."""

    x: Basis
    y: Basis
    yaw: Basis


@dataclass(frozen=True)
class SolveStats:
    """Cost and outcome of one MPC cycle (both QPs).

    Attributes:
        cycle_ms: build + solve of both QPs [ms].
        solver_ms: proxsuite calls alone, both QPs [ms].
        iterations: proxsuite iterations, position QP.
        yaw_iterations: proxsuite iterations, yaw QP (0: its unconstrained optimum held).
        n_variables: size of the position QP.
        n_constraints: inequality rows of the position QP.
        status: proxsuite's status of the position QP.
        feasible: both QPs solved; otherwise the previous plan, shifted, was kept.
    """

    cycle_ms: float
    solver_ms: float
    iterations: int
    yaw_iterations: int
    n_variables: int
    n_constraints: int
    status: str
    feasible: bool


@dataclass(frozen=True)
class Plan:
    """One solve's plan over the horizon (world frame, SI units).

    Attributes:
        k: sample index of the solve (t = k T).
        com_jerk: (N_p, 2) CoM jerk [m/s³]; row 0 is applied over [t, t + T).
        com: (N_p, 3, 2) CoM (position, velocity, acceleration) x/y at t + (i + 1) T.
        zmp: (N_p, 2) CoP/ZMP of the LIPM at the samples [m].
        yaw: the waist-yaw plan.
        footholds: (n_footholds, 3) x, y, yaw of every foothold of the run, planned or landed.
        stats: cost and outcome.
    """

    k: int
    com_jerk: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    yaw: YawPlan
    footholds: np.ndarray
    stats: SolveStats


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
        self._s_dcm_end = s_p[-1] + s_v[-1] / omega
        p_dcm_end = p_p[-1] + p_v[-1] / omega
        # mean CoM velocity over the horizon: a row over the state and over U
        self._s_mean = s_v.mean(axis=0)
        p_mean = p_v.mean(axis=0)
        n_p = config.horizon
        self._axes = []
        for basis in (bases.x, bases.y):
            phi = basis.matrix
            pv_phi, pz_phi = p_v @ phi, p_z @ phi
            mean_phi = p_mean @ phi
            h_no_cop = (
                w.velocity * pv_phi.T @ pv_phi
                + w.mean_velocity * n_p * np.outer(mean_phi, mean_phi)
                + w.jerk * phi.T @ phi
            )
            h_cc = {cop: h_no_cop + cop * pz_phi.T @ pz_phi for cop in (w.cop, w.cop_at_rest)}
            self._axes.append((phi, pv_phi, pz_phi, h_cc, mean_phi, p_dcm_end @ phi))
        self._n_c = bases.x.n_inputs + bases.y.n_inputs
        self._previous: Plan | None = None
        self._previous_x: np.ndarray | None = None

    def solve(
        self,
        k: int,
        com: np.ndarray,
        yaw_state: np.ndarray,
        footholds: np.ndarray,
        velocity_ref: np.ndarray,
    ) -> Plan:
        """Plan from the state at sample k.

        Args:
            k: sample index (t = k T).
            com: (3, 2) CoM position/velocity/acceleration, x and y columns.
            yaw_state: waist (θ, θ̇, θ̈).
            footholds: (n_footholds, 3) x, y, yaw of every foothold; the landed and frozen
                ones are used as given, the free ones only as a warm start.
            velocity_ref: (N_p, 3) reference (v_x, v_y, ω_z) at the horizon samples, in the
                robot's heading frame [m/s, m/s, rad/s].
        """
        start = time.perf_counter()
        layout = self.schedule.layout(k)
        warm = self._warm_start(k)
        fixed_yaw = {int(i): float(footholds[i, 2]) for i in layout.footholds}
        yaw = self.orientation.solve(
            yaw_state, velocity_ref[:, 2], layout, fixed_yaw, None if warm is None else warm[0]
        )
        # a free foothold takes the waist yaw at its landing
        yaw_involved = np.where(
            layout.free,
            yaw.yaw[np.clip(layout.land_sample, 0, None)],
            footholds[layout.footholds, 2],
        )
        h, g, c, lower, upper = self._position_qp(
            com, yaw, layout, yaw_involved, footholds, velocity_ref
        )
        x0 = None if warm is None else self._warm_position(warm, layout, footholds)
        result = self.solver.solve(h, g, c, lower, upper, x0)
        feasible = result.solved and yaw.result.solved
        if not feasible and self._previous_x is not None and x0 is not None:
            result.x = x0  # keep the previous plan, shifted by one sample
        plan = self._plan(k, com, yaw, layout, yaw_involved, footholds, result, start, feasible)
        self._previous = plan
        self._previous_x = result.x
        return plan

    def _position_qp(self, com, yaw: YawPlan, layout, yaw_involved, footholds, velocity_ref):
        wts = self.config.weights
        beta = wts.cop_at_rest if not np.any(velocity_ref) else wts.cop
        free = layout.free_positions
        w_free = layout.weights[:, free]
        w_fixed = layout.weights[:, layout.fixed_positions]
        fixed_xy = footholds[layout.footholds[layout.fixed_positions], :2]
        m = w_free.shape[1]
        cos, sin = np.cos(yaw.yaw), np.sin(yaw.yaw)
        # the heading-frame command rotated into the world by the planned waist yaw
        v_ref = np.stack(
            [
                cos * velocity_ref[:, 0] - sin * velocity_ref[:, 1],
                sin * velocity_ref[:, 0] + cos * velocity_ref[:, 1],
            ]
        )
        n = self._n_c + 2 * m
        h = np.zeros((n, n))
        g = np.zeros(n)
        h_ff = beta * w_free.T @ w_free + 1e-9 * np.eye(m)
        cops = []
        col = 0
        n_p = self.config.horizon
        for a, (phi, pv_phi, pz_phi, h_cc, mean_phi, dcm_phi) in enumerate(self._axes):
            nc = phi.shape[1]
            cs = slice(col, col + nc)
            fs = slice(self._n_c + a * m, self._n_c + (a + 1) * m)
            z0 = self._s_z @ com[:, a]
            e = z0 - w_fixed @ fixed_xy[:, a]
            h[cs, cs] = h_cc[beta]
            h_cf = -beta * pz_phi.T @ w_free
            h[cs, fs] = h_cf
            h[fs, cs] = h_cf.T
            h[fs, fs] = h_ff
            mean_error = self._s_mean @ com[:, a] - v_ref[a].mean()
            g[cs] = (
                wts.velocity * pv_phi.T @ (self._s_v @ com[:, a] - v_ref[a])
                + wts.mean_velocity * n_p * mean_error * mean_phi
                + beta * pz_phi.T @ e
            )
            g[fs] = -beta * w_free.T @ e
            if self.config.terminal_dcm:
                # the plan ends capturable: its last DCM inside the last support region
                z0 = np.append(z0, self._s_dcm_end @ com[:, a])
                pz_phi = np.vstack([pz_phi, dcm_phi])
            cops.append((z0, pz_phi))
            col += nc
        c_cop, l_cop, u_cop = self._cop_rows(layout, yaw_involved, cops, fixed_xy)
        yaw_by_foothold = dict(zip(layout.footholds.tolist(), yaw_involved.tolist(), strict=True))
        fixed_by_foothold = {int(i): footholds[i, :2] for i in layout.footholds[~layout.free]}
        c_foot, l_foot, u_foot = foot_rows(
            layout,
            self.schedule.sides,
            yaw_by_foothold,
            fixed_by_foothold,
            self._n_c,
            self.config.hull,
            closing_foothold=self.schedule.n_footholds - 1 if self.schedule.n_steps else -1,
        )
        c = np.vstack([c_cop, c_foot])
        return h, g, c, np.concatenate([l_cop, l_foot]), np.concatenate([u_cop, u_foot])

    def _cop_rows(self, layout, yaw_involved, cops, fixed_xy):
        (z0_x, pz_x), (z0_y, pz_y) = cops
        if self.config.terminal_dcm:
            layout = dataclasses.replace(
                layout, weights=np.vstack([layout.weights, layout.weights[-1]])
            )
        return cop_rows(
            layout, yaw_involved, (z0_x, pz_x), (z0_y, pz_y), fixed_xy, self.config.polygon
        )

    def _warm_start(self, k: int):
        """The previous coefficients shifted by one sample, if the last solve was k - 1."""
        prev = self._previous
        if prev is None or prev.k != k - 1 or not self.config.solver.warm_start:
            return None
        n_x = self.bases.x.n_inputs
        x_prev = self._previous_x
        return (
            self.bases.yaw.shift @ prev.yaw.coefficients,
            self.bases.x.shift @ x_prev[:n_x],
            self.bases.y.shift @ x_prev[n_x : self._n_c],
        )

    def _warm_position(self, warm, layout, footholds) -> np.ndarray:
        free = layout.footholds[layout.free]
        return np.concatenate([warm[1], warm[2], footholds[free, 0], footholds[free, 1]])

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
        jerk = np.stack([self.bases.x.matrix @ c_x, self.bases.y.matrix @ c_y], axis=1)
        s, p = self.lipm.state_maps
        states = s @ com + p @ jerk  # (N_p, 3, 2)
        zmp = states.transpose(0, 2, 1) @ self.lipm.cop_row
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
