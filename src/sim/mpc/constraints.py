"""Linear constraints of the position QP: CoP (eq. 10) and footholds (eq. 11).

The CoP stays in the support polygon; footholds stay inside the kinematic hull of the
stance foot.

Both are rotated by yaws that the orientation QP fixed beforehand, which is what keeps
them linear (section 3.4.1). Each builder returns double-sided rows ``l <= C z <= u``
over the position QP's variables z = [c_x, c_y, F_x, F_y].
"""

from dataclasses import dataclass

import numpy as np

from sim.mpc.steps import LEFT, HorizonLayout


@dataclass(frozen=True)
class SupportPolygon:
    """The region the CoP must stay in around a foot centre, in the foot's frame.

    Attributes:
        sole_length_m: sole patch length along the foot [m].
        sole_width_m: sole patch width [m].
        margin_m: distance kept from the sole edges [m].
    """

    sole_length_m: float = 0.208
    sole_width_m: float = 0.124
    margin_m: float = 0.02

    @property
    def half_extents_m(self) -> tuple[float, float]:
        """Half length and half width of the CoP box [m]."""
        return (
            self.sole_length_m / 2.0 - self.margin_m,
            self.sole_width_m / 2.0 - self.margin_m,
        )


@dataclass(frozen=True)
class FootHull:
    """Where the swing foot may land, in the frame of the stance foot (eq. 11).

    The lateral bounds are for a left foot landing beside a right stance foot; they are
    mirrored for a right foot. Sidewalking advances both feet by (width_max - width_min)
    every two steps, which caps the lateral speed at that over two step durations.

    Attributes:
        forward_min_m: furthest backward step [m].
        forward_max_m: furthest forward step [m].
        width_min_m: smallest distance between the foot centres [m].
        width_max_m: largest distance between the foot centres [m].
        max_step_yaw_rad: largest yaw change of a foot relative to the stance foot [rad].
        stance_width_m: distance between the feet standing (the closing step's target) [m].
        closing_tolerance_m: how far the closing step may land from the standing stance [m].
    """

    forward_min_m: float = -0.2
    forward_max_m: float = 0.3
    width_min_m: float = 0.16
    width_max_m: float = 0.54
    max_step_yaw_rad: float = 0.4
    stance_width_m: float = 0.17
    closing_tolerance_m: float = 0.02

    def bounds(self, side: int, closing: bool) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds on (forward, lateral) of a foot landing on ``side``."""
        if closing:
            tol = self.closing_tolerance_m
            lo = np.array([-tol, self.stance_width_m - tol])
            hi = np.array([tol, self.stance_width_m + tol])
        else:
            lo = np.array([self.forward_min_m, self.width_min_m])
            hi = np.array([self.forward_max_m, self.width_max_m])
        if side != LEFT:
            lo, hi = np.array([lo[0], -hi[1]]), np.array([hi[0], -lo[1]])
        return lo, hi


def cop_rows(
    layout: HorizonLayout,
    yaw_involved: np.ndarray,
    cop_x: tuple[np.ndarray, np.ndarray],
    cop_y: tuple[np.ndarray, np.ndarray],
    fixed_xy: np.ndarray,
    polygon: SupportPolygon,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (10): the CoP of every horizon sample inside the box around its centre.

    In the box's frame (rotated by the weighted yaw of the footholds it stands on):
    ``|R(θ_i)ᵀ (Z_i - centre_i)| <= half extents``, with Z = Z0 + P_z Φ c and
    centre = W_fixed p_fixed + W_free F.

    Args:
        layout: the horizon's footholds and weights.
        yaw_involved: yaw of each involved foothold [rad].
        cop_x: (Z0_x, P_zΦ_x): free CoP response and its map from c_x.
        cop_y: the same for y.
        fixed_xy: (n_fixed, 2) world positions of the fixed involved footholds [m].
        polygon: the CoP box.

    Returns:
        (C, l, u) with 2 N_p rows.
    """
    z0_x, g_x = cop_x
    z0_y, g_y = cop_y
    w = layout.weights
    w_free = w[:, layout.free_positions]
    w_fixed = w[:, layout.fixed_positions]
    yaw = w @ yaw_involved
    cos, sin = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    # CoP minus centre, without the free variables
    e_x = z0_x - w_fixed @ fixed_xy[:, 0]
    e_y = z0_y - w_fixed @ fixed_xy[:, 1]
    along = np.hstack([cos * g_x, sin * g_y, -cos * w_free, -sin * w_free])
    across = np.hstack([-sin * g_x, cos * g_y, sin * w_free, -cos * w_free])
    c = np.vstack([along, across])
    offset = np.concatenate([cos[:, 0] * e_x + sin[:, 0] * e_y, -sin[:, 0] * e_x + cos[:, 0] * e_y])
    hx, hy = polygon.half_extents_m
    half = np.repeat([hx, hy], w.shape[0])
    return c, -half - offset, half - offset


def foot_rows(
    layout: HorizonLayout,
    sides: np.ndarray,
    yaw_by_foothold: dict[int, float],
    fixed_xy: dict[int, np.ndarray],
    n_coefficients: int,
    hull: FootHull,
    closing_foothold: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (11): every free foothold inside the hull of the foot it steps from.

    ``lo <= R(θ_p)ᵀ (f_i - f_p) <= hi``, with f_p fixed or free.

    Args:
        layout: the horizon's footholds.
        sides: side (LEFT/RIGHT) of every foothold of the run.
        yaw_by_foothold: yaw of each involved foothold [rad].
        fixed_xy: world position of each fixed involved foothold [m].
        n_coefficients: n_x + n_y, the jerk coefficients before the footholds in z.
        hull: the kinematic hull.
        closing_foothold: index of the last foothold (it lands beside the stance foot).

    Returns:
        (C, l, u) with 2 rows per free foothold.
    """
    free = [int(layout.footholds[c]) for c in layout.free_positions]
    m = len(free)
    column = {i: c for c, i in enumerate(free)}
    c = np.zeros((2 * m, n_coefficients + 2 * m))
    lo = np.empty(2 * m)
    hi = np.empty(2 * m)
    for r, i in enumerate(free):
        p = int(layout.predecessor[layout.footholds == i][0])
        yaw = yaw_by_foothold[p]
        rot_t = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])
        rows = slice(2 * r, 2 * r + 2)
        fx, fy = n_coefficients + column[i], n_coefficients + m + column[i]
        c[rows, fx] += rot_t[:, 0]
        c[rows, fy] += rot_t[:, 1]
        offset = np.zeros(2)
        if p in column:
            c[rows, n_coefficients + column[p]] -= rot_t[:, 0]
            c[rows, n_coefficients + m + column[p]] -= rot_t[:, 1]
        else:
            offset = -rot_t @ fixed_xy[p]
        b_lo, b_hi = hull.bounds(int(sides[i]), closing=i == closing_foothold)
        lo[rows] = b_lo - offset
        hi[rows] = b_hi - offset
    return c, lo, hi
