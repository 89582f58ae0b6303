"""Linear constraints of the position QP: CoP (eq. 10) and footholds (eq. 11).

The CoP stays in the support polygon; footholds stay inside the kinematic hull of the
stance foot.

Both are rotated by yaws that the orientation QP fixed beforehand, which is what keeps
them linear (section 3.4.1). Each builder returns double-sided rows ``l <= C z <= u``
over the position QP's variables z = [c_x, c_y, F_x, F_y].

A horizon layout repeats its structure every solve at that sample, so each kind of row
is a class built once per layout (``CopRows``, ``FootRows``) that writes its rows into
slices of the caller's preallocated (C, l, u) per solve; only the yaw-dependent entries
are rewritten, and only when the yaws changed (never, when walking straight).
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

    forward_min_m: float = -0.15
    forward_max_m: float = 0.22
    width_min_m: float = 0.15
    width_max_m: float = 0.48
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


class CopRows:
    """Eq. (10) for one layout: the yaw-free blocks condensed once, rotated per solve.

    In the box's frame (rotated by the weighted yaw of the footholds it stands on):
    ``|R(θ_i)ᵀ (Z_i - centre_i)| <= half extents``, with Z = Z0 + P_z Φ c and
    centre = W_fixed p_fixed + W_free F. With X = [P_zΦ_x, 0, -W_free, 0] and
    Y = [0, P_zΦ_y, 0, -W_free], the rows are ``cos θ X + sin θ Y`` (along the foot) and
    ``-sin θ X + cos θ Y`` (across it).

    Args:
        weights: (n_rows, n_involved) centre weights of the constrained samples.
        free: bool per involved foothold.
        cop_x: P_zΦ_x, (n_rows, n_x): the CoP's map from c_x.
        cop_y: P_zΦ_y, (n_rows, n_y).
        polygon: the CoP box.
        out: (C, l, u) views with 2 n_rows rows that ``update`` writes.
    """

    def __init__(self, weights, free, cop_x, cop_y, polygon: SupportPolygon, out):
        n_rows, n_x, n_y = weights.shape[0], cop_x.shape[1], cop_y.shape[1]
        w_free = weights[:, free]
        m = w_free.shape[1]
        self._weights = weights
        self._w_fixed = weights[:, ~free]
        self._x = np.zeros((n_rows, n_x + n_y + 2 * m))
        self._y = np.zeros_like(self._x)
        self._x[:, :n_x] = cop_x
        self._x[:, n_x + n_y : n_x + n_y + m] = -w_free
        self._y[:, n_x : n_x + n_y] = cop_y
        self._y[:, n_x + n_y + m :] = -w_free
        self._half = polygon.half_extents_m
        c, self._lower, self._upper = out
        self._along, self._across = c[:n_rows], c[n_rows:]
        self._scratch = np.empty_like(self._x)
        self._yaw = np.zeros(n_rows)  # the rows start rotated for a zero yaw
        self._rotate(np.ones((n_rows, 1)), np.zeros((n_rows, 1)))

    def update(self, yaw_involved: np.ndarray, z0: np.ndarray, fixed_xy: np.ndarray) -> None:
        """Write the rows for this solve.

        Args:
            yaw_involved: yaw of each involved foothold [rad].
            z0: (n_rows, 2) free CoP response Z0 (x, y) of the constrained samples [m].
            fixed_xy: (n_fixed, 2) world positions of the fixed involved footholds [m].
        """
        yaw = self._weights @ yaw_involved
        cos, sin = np.cos(yaw), np.sin(yaw)
        if not np.array_equal(yaw, self._yaw):
            self._rotate(cos[:, None], sin[:, None])
            self._yaw = yaw
        e = z0 - self._w_fixed @ fixed_xy  # CoP minus centre, without the free variables
        n_rows = yaw.shape[0]
        along = cos * e[:, 0] + sin * e[:, 1]
        across = -sin * e[:, 0] + cos * e[:, 1]
        hx, hy = self._half
        np.subtract(-hx, along, out=self._lower[:n_rows])
        np.subtract(hx, along, out=self._upper[:n_rows])
        np.subtract(-hy, across, out=self._lower[n_rows:])
        np.subtract(hy, across, out=self._upper[n_rows:])

    def _rotate(self, cos: np.ndarray, sin: np.ndarray) -> None:
        scratch = self._scratch
        np.multiply(cos, self._x, out=self._along)
        self._along += np.multiply(sin, self._y, out=scratch)
        np.multiply(cos, self._y, out=self._across)
        self._across -= np.multiply(sin, self._x, out=scratch)


class FootRows:
    """Eq. (11) for one layout: every free foothold inside the hull of its stance foot.

    ``lo <= R(θ_p)ᵀ (f_i - f_p) <= hi``, with f_p fixed or free; two rows per free
    foothold, in the order of the free columns of z.

    Args:
        layout: the horizon's footholds.
        sides: side (LEFT/RIGHT) of every foothold of the run.
        n_coefficients: n_x + n_y, the jerk coefficients before the footholds in z.
        hull: the kinematic hull.
        closing_foothold: index of the last foothold (it lands beside the stance foot).
        out: (C, l, u) views with 2 rows per free foothold that ``update`` writes.
    """

    def __init__(
        self,
        layout: HorizonLayout,
        sides,
        n_coefficients,
        hull: FootHull,
        closing_foothold: int,
        out,
    ):
        free = layout.footholds[layout.free_positions]
        m = len(free)
        column = {int(i): c for c, i in enumerate(free)}
        position = {int(i): c for c, i in enumerate(layout.footholds)}
        pred = [int(p) for p in layout.predecessor[layout.free_positions]]
        self.predecessors = np.array(pred, dtype=int)
        self._yaw_position = np.array([position[p] for p in pred], dtype=int)
        self._free_pred = np.array([p in column for p in pred], dtype=bool)
        self.fixed_predecessors = np.array([p for p in pred if p not in column], dtype=int)
        self._fixed_set = {int(p) for p in self.fixed_predecessors}
        self._pred_column = np.array([column[p] for p in pred if p in column], dtype=int)
        bounds = [hull.bounds(int(sides[i]), closing=i == closing_foothold) for i in free]
        self._lo = np.concatenate([b[0] for b in bounds]) if m else np.empty(0)
        self._hi = np.concatenate([b[1] for b in bounds]) if m else np.empty(0)
        self._c, self._lower, self._upper = out
        self._along = 2 * np.arange(m)
        self._entries = self._rotation_entries(n_coefficients, m)
        self._yaw = np.zeros(m)  # the rows start rotated for a zero yaw
        self._rotate(np.ones(m), np.zeros(m))

    def _rotation_entries(self, n_coefficients: int, m: int) -> np.ndarray:
        """Flat indices into C of R(θ_p)ᵀ's entries, in the order ``_rotate`` lists them."""
        n = self._c.shape[1]
        along, f_x = self._along, n_coefficients + np.arange(m)
        p = self._free_pred
        p_x = n_coefficients + self._pred_column
        pairs = [
            (along, f_x), (along + 1, f_x), (along, f_x + m), (along + 1, f_x + m),
            (along[p], p_x), (along[p] + 1, p_x), (along[p], p_x + m), (along[p] + 1, p_x + m),
        ]  # fmt: skip
        return np.concatenate([row * n + col for row, col in pairs])

    def update(self, yaw_involved: np.ndarray, predecessor_xy: np.ndarray) -> None:
        """Write the rows for this solve.

        Args:
            yaw_involved: yaw of each involved foothold [rad].
            predecessor_xy: (len(fixed_predecessors), 2) world positions of the fixed
                stance feet, in the order of ``fixed_predecessors`` [m].
        """
        yaw = yaw_involved[self._yaw_position]
        cos, sin = np.cos(yaw), np.sin(yaw)
        if not np.array_equal(yaw, self._yaw):
            self._rotate(cos, sin)
            self._yaw = yaw
        lower, upper = self._lower, self._upper
        lower[:] = self._lo
        upper[:] = self._hi
        fixed = ~self._free_pred
        if fixed.any():
            px, py = predecessor_xy[:, 0], predecessor_xy[:, 1]
            c, s = cos[fixed], sin[fixed]
            along, across = self._along[fixed], self._along[fixed] + 1
            # offset = -R(θ_p)ᵀ p, subtracted from both bounds
            lower[along] += c * px + s * py
            upper[along] += c * px + s * py
            lower[across] += -s * px + c * py
            upper[across] += -s * px + c * py

    def hold(self, j: int, predecessor_xy: np.ndarray, target_xy: np.ndarray) -> None:
        """Hold free foothold j at ``target_xy`` (world), or at its hull's point nearest it.

        Call after ``update``. The stance foot p must be fixed: the two rows of j become
        equalities ``R(θ_p)ᵀ f_j = R(θ_p)ᵀ p + clip(R(θ_p)ᵀ (target - p), lo, hi)``.
        """
        if int(self.predecessors[j]) not in self._fixed_set:
            raise ValueError(f"foothold {j}'s stance foot is not fixed in this horizon")
        c, s = np.cos(self._yaw[j]), np.sin(self._yaw[j])
        dx, dy = np.asarray(target_xy) - np.asarray(predecessor_xy)
        rows = slice(2 * j, 2 * j + 2)
        share = self._lower[rows] - self._lo[rows]  # R(θ_p)ᵀ p, as ``update`` added it
        local = np.clip((c * dx + s * dy, -s * dx + c * dy), self._lo[rows], self._hi[rows])
        self._lower[rows] = local + share
        self._upper[rows] = local + share

    def _rotate(self, cos: np.ndarray, sin: np.ndarray) -> None:
        # R(θ_p)ᵀ = [[cos, sin], [-sin, cos]] on f_i, minus it on a free f_p
        p = self._free_pred
        cp, sp = cos[p], sin[p]
        values = np.concatenate([cos, -sin, sin, cos, -cp, sp, -sp, -cp])
        np.put(self._c, self._entries, values)


def _empty_rows(n_rows: int, n: int):
    return np.zeros((n_rows, n)), np.empty(n_rows), np.empty(n_rows)
