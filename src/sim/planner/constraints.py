"""Linear constraints of the position QP: CoP (eq. 10) and footholds (eq. 11).

Equation and section numbers are the paper's (docs/model.md).

The CoP stays in the support polygon; footholds stay inside the kinematic hull of the
stance foot.

Both are rotated by yaws that the orientation QP fixed beforehand, which is what keeps
them linear (section 3.4.1). Together they are double-sided rows ``l <= C z <= u`` over
the position QP's variables z = [c_x, c_y, F_x, F_y].

Both kinds of row have one form. Row r holds

    lo_r <= cos θ_r (X_r z + a_r) + sin θ_r (Y_r z + b_r) <= hi_r

with θ_r a yaw (a weighted yaw of the footholds the CoP box stands on, or the yaw of a
step's stance foot), X_r and Y_r fixed rows over z, and a_r, b_r linear in what the
solve knows: the CoM state and the fixed footholds, stacked in a vector q. Each builder
(``cop_rows``, ``foot_rows``) returns that form once per horizon layout (a
:class:`RowBlock`); :class:`sim.planner.rotated_rows.RotatedRows` stacks the blocks and,
per solve, rotates C only when a yaw changed (never, when walking straight) and turns the
caller's [a; b] into bounds with a handful of whole-array operations.
"""

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from sim.planner.steps import LEFT, HorizonLayout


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

    ``width_min_m`` is the smallest distance between the centres of parallel feet; it keeps
    ``width_min_m - sole_width_m`` between the soles. A foot turned by Δθ relative to the
    stance foot reaches further across it, so the inner bound grows with |Δθ| to keep that
    same gap whatever the forward offset (:meth:`inner_width_m`).

    Attributes:
        forward_min_m: furthest backward step [m].
        forward_max_m: furthest forward step [m].
        width_min_m: smallest distance between the foot centres [m].
        width_max_m: largest distance between the foot centres [m].
        max_step_yaw_rad: largest yaw change of a foot relative to the stance foot [rad].
        stance_width_m: distance between the feet standing (the closing step's target) [m].
        closing_tolerance_m: how far the closing step may land from the standing stance [m].
        sole_length_m: length of the sole rectangle kept clear of the other foot [m].
        sole_width_m: width of that rectangle [m].
        turn_margin_m: added to every side of the sole rectangle when computing how much
            further a turned foot reaches across [m]: turning, the real feet over-rotate
            and slip a little, and the swing foot sags inward as it lifts.
    """

    forward_min_m: float = -0.15
    forward_max_m: float = 0.22
    width_min_m: float = 0.15
    width_max_m: float = 0.48
    max_step_yaw_rad: float = 0.4
    stance_width_m: float = 0.17
    closing_tolerance_m: float = 0.02
    sole_length_m: float = 0.208
    sole_width_m: float = 0.124
    turn_margin_m: float = 0.015

    def inner_width_m(self, relative_yaw_rad):
        """Smallest lateral distance between foot centres at a relative yaw [m].

        In the stance foot's frame the stance sole spans ``±b`` across (b the half width)
        and a sole turned by Δθ spans ``±(a |sin Δθ| + b cos Δθ)`` about its centre (a the
        half length). Separating them along the stance foot's lateral axis, by the gap
        parallel feet keep at ``width_min_m``, gives

            width_min_m + a |sin Δθ| + b (cos Δθ - 1),

        which holds for every forward offset (so the bound stays one linear row) and grows
        with |Δθ| up to |Δθ| = atan(a / b), far beyond ``max_step_yaw_rad``. a and b are
        taken ``turn_margin_m`` larger than the sole's, so a turned foot keeps a wider gap
        than a parallel one; at Δθ = 0 the bound is ``width_min_m`` whatever the margin.

        Args:
            relative_yaw_rad: yaw of the landing foot minus the stance foot's (scalar or
                array), |Δθ| <= π/2.
        """
        yaw = np.abs(relative_yaw_rad)
        a = 0.5 * self.sole_length_m + self.turn_margin_m
        b = 0.5 * self.sole_width_m + self.turn_margin_m
        return self.width_min_m + a * np.sin(yaw) + b * (np.cos(yaw) - 1.0)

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


@dataclass(frozen=True)
class StateColumns:
    """Where the known quantities of a solve sit in the vector q that a and b are linear in.

    q[2 d + a] is derivative d of the CoM along axis a (``com.ravel()`` of the (3, 2)
    state), and q[fixed_start + 2 j + a] is axis a of the j-th fixed involved foothold.

    Attributes:
        n: len(q).
        fixed_start: index of the first fixed foothold's x in q.
    """

    n: int
    fixed_start: int


@dataclass(frozen=True)
class RowBlock:
    """Rows ``lo <= cos θ (X z + a) + sin θ (Y z + b) <= hi``, θ = A yaw, a = E_a q, b = E_b q.

    Attributes:
        x: X, (n_rows, n_z).
        y: Y, (n_rows, n_z).
        a: E_a, (n_rows, len(q)).
        b: E_b, (n_rows, len(q)).
        angle: A, (n_rows, n_involved): each row's yaw from the involved footholds' yaws.
        lower: lo, (n_rows,).
        upper: hi, (n_rows,).
        turn: (n_rows, n_involved): each row's relative yaw Δθ (landing foot minus stance
            foot) from the involved footholds' yaws, or None (no row depends on one).
        inner: per row, +1 if ``lower`` is an inner width bound that grows with |Δθ|
            (a left foot's lateral row), -1 if ``upper`` is one (its mirror for a right
            foot: ``upper = -width``), 0 if neither; or None (all 0).
    """

    x: np.ndarray
    y: np.ndarray
    a: np.ndarray
    b: np.ndarray
    angle: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    turn: np.ndarray | None = None
    inner: np.ndarray | None = None


def cop_rows(
    weights: np.ndarray,
    free: np.ndarray,
    cop_x: np.ndarray,
    cop_y: np.ndarray,
    cop_state: np.ndarray,
    polygon: SupportPolygon,
    columns: StateColumns,
) -> RowBlock:
    """Eq. (10): the CoP inside the box of the footholds it stands on, along then across.

    In the box's frame, rotated by the weighted yaw θ of its footholds:
    ``|R(θ)ᵀ (Z - centre)| <= half extents``, with Z = Z0 + P_z Φ c, Z0 = S x̂ and
    centre = W_fixed p_fixed + W_free F. With X = [P_zΦ_x, 0, -W_free, 0],
    Y = [0, P_zΦ_y, 0, -W_free] and (e_x, e_y) = Z0 - W_fixed p_fixed, the rows along
    the foot are (X, Y, e_x, e_y) and those across it (Y, -X, e_y, -e_x).

    Args:
        weights: (n_rows, n_involved) centre weights of the constrained samples.
        free: bool per involved foothold.
        cop_x: P_zΦ_x, (n_rows, n_x): the CoP's map from c_x.
        cop_y: P_zΦ_y, (n_rows, n_y).
        cop_state: S, (n_rows, 3): the CoP's map from one axis's CoM state.
        polygon: the CoP box.
        columns: the layout of q.
    """
    n_rows, n_x, n_y = weights.shape[0], cop_x.shape[1], cop_y.shape[1]
    w_free, w_fixed = weights[:, free], weights[:, ~free]
    m = w_free.shape[1]
    x = np.zeros((n_rows, n_x + n_y + 2 * m))
    y = np.zeros_like(x)
    x[:, :n_x] = cop_x
    x[:, n_x + n_y : n_x + n_y + m] = -w_free
    y[:, n_x : n_x + n_y] = cop_y
    y[:, n_x + n_y + m :] = -w_free
    e = [np.zeros((n_rows, columns.n)) for _ in range(2)]  # (e_x, e_y) over q
    for axis, e_axis in enumerate(e):
        e_axis[:, axis:6:2] = cop_state
        e_axis[:, columns.fixed_start + axis :: 2] = -w_fixed
    hx, hy = polygon.half_extents_m
    half = np.concatenate([np.full(n_rows, hx), np.full(n_rows, hy)])
    return RowBlock(
        x=np.vstack([x, y]),
        y=np.vstack([y, -x]),
        a=np.vstack([e[0], e[1]]),
        b=np.vstack([e[1], -e[0]]),
        angle=np.vstack([weights, weights]),
        lower=-half,
        upper=half,
    )


def foot_rows(
    layout: HorizonLayout,
    sides,
    n_coefficients: int,
    hull: FootHull,
    closing_footholds: int | Collection[int],
    columns: StateColumns,
) -> RowBlock:
    """Eq. (11): every free foothold inside the hull of its stance foot.

    ``lo <= R(θ_p)ᵀ (f_i - f_p) <= hi``, f_p free (in z) or fixed (in q); two rows per
    free foothold, along then across, in the order of the free columns of z: row 2 j
    along is (X, Y, a, b) = (f_x - f_p,x, f_y - f_p,y, -p_x, -p_y) with the free parts
    in X, Y and the fixed ones in a, b; across is (Y, -X, b, -a). The across row's inner
    bound is marked (``RowBlock.inner``) so that
    :class:`~sim.planner.rotated_rows.RotatedRows` can widen it with the relative yaw
    θ_i - θ_p (:meth:`FootHull.inner_width_m`).

    Args:
        layout: the horizon's footholds.
        sides: side (LEFT/RIGHT) of every foothold of the run.
        n_coefficients: n_x + n_y, the jerk coefficients before the footholds in z.
        hull: the kinematic hull.
        closing_footholds: the footholds of the closing steps (each lands beside its
            stance foot): one index, or one per walk of the run.
        columns: the layout of q.
    """
    free = layout.footholds[layout.free_positions]
    fixed = layout.footholds[layout.fixed_positions]
    m, n_involved = len(free), len(layout.footholds)
    column = {int(i): c for c, i in enumerate(free)}
    fixed_index = {int(i): j for j, i in enumerate(fixed)}
    position = {int(i): c for c, i in enumerate(layout.footholds)}
    n_z = n_coefficients + 2 * m
    along_x, along_y = np.zeros((m, n_z)), np.zeros((m, n_z))
    along_a, along_b = np.zeros((m, columns.n)), np.zeros((m, columns.n))
    angle = np.zeros((m, n_involved))
    turn = np.zeros((m, n_involved))
    for j, (i, p) in enumerate(
        zip(free.tolist(), layout.predecessor[layout.free_positions].tolist(), strict=True)
    ):
        along_x[j, n_coefficients + j] = 1.0
        along_y[j, n_coefficients + m + j] = 1.0
        if p in column:
            along_x[j, n_coefficients + column[p]] = -1.0
            along_y[j, n_coefficients + m + column[p]] = -1.0
        else:
            along_a[j, columns.fixed_start + 2 * fixed_index[p]] = -1.0
            along_b[j, columns.fixed_start + 2 * fixed_index[p] + 1] = -1.0
        angle[j, position[p]] = 1.0
        turn[j, position[i]], turn[j, position[p]] = 1.0, -1.0
    if isinstance(closing_footholds, int):
        closing_footholds = {closing_footholds}
    bounds = [hull.bounds(int(sides[i]), closing=i in closing_footholds) for i in free]
    lo = np.array([b[0] for b in bounds]).reshape(m, 2)
    hi = np.array([b[1] for b in bounds]).reshape(m, 2)
    inner = np.zeros((m, 2))
    inner[:, 1] = np.where(np.asarray(sides)[free] == LEFT, 1.0, -1.0)

    def interleave(along: np.ndarray, across: np.ndarray) -> np.ndarray:
        rows = np.empty((2 * m, *along.shape[1:]))
        rows[0::2], rows[1::2] = along, across
        return rows

    return RowBlock(
        x=interleave(along_x, along_y),
        y=interleave(along_y, -along_x),
        a=interleave(along_a, along_b),
        b=interleave(along_b, -along_a),
        angle=interleave(angle, angle),
        lower=lo.ravel(),
        upper=hi.ravel(),
        turn=interleave(turn, turn),
        inner=inner.ravel(),
    )
