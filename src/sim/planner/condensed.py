"""The pieces of the condensed position QP that the generator builds once per layout.

A :class:`HorizonQp` is the position QP at one layout of the horizon with everything
but the state's share precomputed, made by a :class:`Condenser`; the coefficient Hessian
and its cost-orthonormal change of variables are built here; :func:`followed_command` is
the command the generator follows over a horizon that reaches past the schedule's last
landing.
"""

from dataclasses import dataclass, field

import numpy as np

from sim.planner.active_set import ActiveSetQp
from sim.planner.active_set_native import NativeActiveSetQp
from sim.planner.basis import shift_operator
from sim.planner.config import GeneratorConfig, MpcWeights, mean_window_samples
from sim.planner.constraints import StateColumns, cop_rows, foot_rows
from sim.planner.lipm import Lipm
from sim.planner.orientation import OrientationQp, YawLimits
from sim.planner.plan import Bases
from sim.planner.qp import DenseQpSolver
from sim.planner.rotated_rows import RotatedRows
from sim.planner.steps import HorizonLayout, SupportSchedule


@dataclass
class HorizonQp:
    """The position QP at one layout, condensed: everything but the state's share.

    ``affine[β] @ known`` gives [g; the rows' offsets] except the command's share of g,
    with known = [com.ravel(), fixed footholds xy (row-major)]: a small map, as the
    command's share is the same at every layout (``Condenser.command_gradient``).

    Index arrays into ``footholds.ravel()`` ((n_footholds, 3) x, y, yaw) read and write
    the footholds with one call each.
    """

    layout: HorizonLayout
    n_variables: int  # n_x + n_y + 2 free footholds
    hessian: dict[float, np.ndarray]  # per CoP weight β
    # per β solved with the guess: H and H⁻¹ (or its factor), made once
    active_sets: dict[float, ActiveSetQp | NativeActiveSetQp]
    affine: dict[float, np.ndarray]  # [K; offset map] per β
    known: np.ndarray
    rows: RotatedRows  # CoP rows, then two foot rows per free foothold
    no_active: np.ndarray  # the active-set guess with no row active (the first solve's)
    # what each row holds, ascending (``Condenser._row_ids``): a CoP row its absolute
    # sample, a foot row its foothold and axis; the next solve's guess is matched on it
    row_ids: np.ndarray
    row_key: bytes  # row_ids.tobytes(): equal keys, the same rows
    n_cop_rows: int
    yaw_limits: YawLimits
    land: np.ndarray  # per involved foothold, its landing sample clipped at 0
    free: np.ndarray  # foothold indices of the free footholds
    fixed_xy: np.ndarray  # index of the fixed involved footholds' x, y (row-major)
    free_xy: np.ndarray  # index of the free footholds' x's, then their y's (as in z)
    involved_yaw: np.ndarray  # index of the involved footholds' yaws
    # the first horizon sample after the last landing. The command is held over the
    # horizon (a joystick's), but the schedule stands from there; followed there, the
    # horizon-mean velocity term would ask for the lost speed earlier and hurry the last
    # step before a stop
    stand_from: int
    # per previous layout's row_key, (index into its rows, whether that row is this one's):
    # how its active set maps onto this QP's rows (``PatternGenerator._guess``)
    guess_maps: dict[bytes, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def guess_map(previous_ids: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How a previous QP's rows map onto this one's, by what they hold (``HorizonQp.row_ids``).

    Returns:
        (at, same): per row of this QP, an index into the previous rows, and whether that
        row holds the same thing (else the row is new: it starts inactive).
    """
    at = np.minimum(np.searchsorted(previous_ids, ids), previous_ids.shape[0] - 1)
    return at, previous_ids.take(at) == ids


def followed_command(velocity_ref: np.ndarray, stand_from: int) -> np.ndarray:
    """The command the generator follows: ``velocity_ref``, zero from sample ``stand_from``.

    ``stand_from`` is ``SupportSchedule.first_standing_sample(k)``. A copy only when a
    non-zero command is cut.
    """
    if stand_from < len(velocity_ref) and np.count_nonzero(velocity_ref[stand_from:]):
        velocity_ref = velocity_ref.copy()
        velocity_ref[stand_from:] = 0.0
    return velocity_ref


def coefficient_hessian(phi, p_v, p_z, p_mean, n_mean: int, w: MpcWeights, beta: float):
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


def orthonormalising(h_cc: np.ndarray) -> np.ndarray:
    """T such that Tᵀ H_cc T = I: Φ T has an identity coefficient Hessian.

    ``H_cc = L Lᵀ`` (eq. 8's coefficient block at the walking CoP weight), T = L⁻ᵀ: the
    QP in d = T⁻¹ c plans the same jerks U = Φ c = (Φ T) d. The condensed LIPM makes
    H_cc badly conditioned, more so the longer the horizon, and proxsuite's iterations
    grow with it; in these coordinates they stay few at any horizon, with the same plans.
    """
    return np.linalg.inv(np.linalg.cholesky(h_cc)).T


class Condenser:
    """What every layout's position QP is condensed from, and the condensing (eq. 7-11).

    Per CoM axis, Φ in the QP's coordinates (cost-orthonormal if configured) and its maps
    to the sampled velocities, CoPs and the horizon-mean velocity, the coefficient
    Hessians at both CoP weights and the constrained CoP rows; per layout, a
    :class:`HorizonQp`.

    Args:
        config: the generator's parameters.
        bases: Φ for the x and y jerks (and the yaw's, unused here).
        lipm: the prediction model.
        orientation: the yaw QP (its limit rows are condensed with the layout).
        schedule: the run's support sequence (read at every ``condense``).
        solver: the position QP's solver (its active-set solvers are made with a layout).
    """

    def __init__(
        self,
        config: GeneratorConfig,
        bases: Bases,
        lipm: Lipm,
        orientation: OrientationQp,
        schedule: SupportSchedule,
        solver: DenseQpSolver,
    ):
        self.config = config
        self.solver = solver
        self.schedule = schedule
        self.orientation = orientation
        w = config.weights
        s_v, p_v = lipm.velocity
        s_z, p_z = lipm.cop
        self.s_v, self.s_z = s_v, s_z
        # DCM ξ = c + ċ / ω at the end of the horizon (terminal constraint)
        s_p, p_p = lipm.position
        omega = lipm.omega
        s_dcm_end = s_p[-1] + s_v[-1] / omega
        p_dcm_end = p_p[-1] + p_v[-1] / omega
        # the constrained CoP samples (and the terminal DCM): Z0 = S_con x̂
        self.cop_samples = np.arange(min(config.horizon, config.cop_samples))
        s_con = s_z[self.cop_samples]
        self.s_con = np.vstack([s_con, s_dcm_end]) if config.terminal_dcm else s_con
        # mean CoM velocity over the window's samples: a row over the state and over U
        self.n_mean = n_mean = mean_window_samples(config)
        self.s_mean = s_v[:n_mean].mean(axis=0)
        p_mean = p_v[:n_mean].mean(axis=0)
        self.axes = []
        self.phi, self.shifts = [], []  # per axis, in the QP's coordinates
        for basis in (bases.x, bases.y):
            phi = basis.matrix
            if config.cost_orthonormal:
                phi = phi @ orthonormalising(
                    coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, w.cop)
                )
            self.phi.append(phi)
            self.shifts.append(shift_operator(phi))
            pv_phi, pz_phi = p_v @ phi, p_z @ phi
            mean_phi = p_mean @ phi
            h_cc = {
                cop: coefficient_hessian(phi, p_v, p_z, p_mean, n_mean, w, cop)
                for cop in (w.cop, w.cop_at_rest)
            }
            pz_con = pz_phi[self.cop_samples]
            if config.terminal_dcm:
                pz_con = np.vstack([pz_con, p_dcm_end @ phi])
            self.axes.append((phi, pv_phi, pz_phi, h_cc, mean_phi, pz_con))
        self.n_x = bases.x.n_inputs
        self.n_c = self.n_x + bases.y.n_inputs

    def condense(self, k: int) -> HorizonQp:
        """Everything of the position QP at sample k that the state does not change."""
        layout = self.schedule.layout(k)
        n_fixed = len(layout.fixed_positions)
        columns = StateColumns(n=6 + 2 * n_fixed, fixed_start=6)
        weights = layout.weights[self.cop_samples]
        if self.config.terminal_dcm:  # the last DCM is held in the last support region
            weights = np.vstack([weights, layout.weights[-1]])
        (*_, pz_x), (*_, pz_y) = self.axes
        cop = cop_rows(weights, layout.free, pz_x, pz_y, self.s_con, self.config.polygon, columns)
        closing = self.schedule.closing_footholds
        feet = foot_rows(layout, self.schedule.sides, self.n_c, self.config.hull, closing, columns)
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
            n_variables=self.n_c + 2 * len(layout.free_positions),
            hessian=hessian,
            active_sets=self.solver.condensed_active_sets(hessian, rows.c, rows.lower, rows.upper),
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
        samples = k + self.cop_samples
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
        ``command_gradient`` (which no layout changes).
        """
        wts, n_mean = self.config.weights, self.n_mean
        w_free = layout.weights[:, layout.free]
        w_fixed = layout.weights[:, ~layout.free]
        m, n_fixed = w_free.shape[1], w_fixed.shape[1]
        n = self.n_c + 2 * m
        h = np.zeros((n, n))
        k_map = np.zeros((n, 6 + 2 * n_fixed))
        h_ff = beta * w_free.T @ w_free + 1e-9 * np.eye(m)
        col = 0
        for a, (phi, pv_phi, pz_phi, h_cc, mean_phi, _) in enumerate(self.axes):
            cs = slice(col, col + phi.shape[1])
            fs = slice(self.n_c + a * m, self.n_c + (a + 1) * m)
            h[cs, cs] = h_cc[beta]
            h_cf = -beta * pz_phi.T @ w_free
            h[cs, fs], h[fs, cs], h[fs, fs] = h_cf, h_cf.T, h_ff
            state = slice(a, 6, 2)  # x̂ of axis a in com.ravel()
            k_map[cs, state] = (
                wts.velocity * pv_phi.T @ self.s_v
                + wts.mean_velocity * n_mean * np.outer(mean_phi, self.s_mean)
                + beta * pz_phi.T @ self.s_z
            )
            k_map[fs, state] = -beta * w_free.T @ self.s_z
            fixed = slice(6 + a, None, 2)  # the fixed footholds' a, row-major
            k_map[cs, fixed] = -beta * pz_phi.T @ w_fixed
            k_map[fs, fixed] = beta * w_free.T @ w_fixed
            col += phi.shape[1]
        return h, k_map

    def command_gradient(self) -> np.ndarray:
        """The command's share of g's coefficient rows, a map from [cos θ v; sin θ v].

        Over the world-frame command it is -α Vᵀ v_ref - α_mean n mean(v_ref) mean(V)
        (eq. 7 and the horizon-mean velocity term, over the window's n samples: n mean =
        sum); the columns are then spread over cos θ v and sin θ v ((N_p, 2) each,
        row-major), as v_world,x = cos θ v_x - sin θ v_y, v_world,y = sin θ v_x + cos θ v_y.
        """
        wts, n_p, n_mean = self.config.weights, self.config.horizon, self.n_mean
        world = np.zeros((self.n_c, 2 * n_p))  # over [v_world,x; v_world,y]
        col = 0
        for a, (phi, pv_phi, _, _, mean_phi, _) in enumerate(self.axes):
            cs = slice(col, col + phi.shape[1])
            world[cs, a * n_p : (a + 1) * n_p] = -wts.velocity * pv_phi.T
            world[cs, a * n_p : a * n_p + n_mean] -= wts.mean_velocity * mean_phi[:, None]
            col += phi.shape[1]
        world_x, world_y = world[:, :n_p], world[:, n_p:]
        spread = np.zeros((self.n_c, 2, n_p, 2))
        spread[:, 0, :, 0], spread[:, 0, :, 1] = world_x, world_y
        spread[:, 1, :, 0], spread[:, 1, :, 1] = world_y, -world_x
        return spread.reshape(self.n_c, 4 * n_p)
