"""The position QP's constraint rows, stacked and rotated per solve: (C, l, u) for proxsuite.

The builders of :mod:`sim.planner.constraints` give each kind of row once per horizon layout
in one form, ``lo <= cos θ (X z + a) + sin θ (Y z + b) <= hi`` (a :class:`RowBlock`).
:class:`RotatedRows` stacks those blocks and, every solve, writes C from the yaws the
orientation QP fixed (rotating only when a yaw changed: never, walking straight), widens
the foot rows' inner width bounds with the feet's relative yaws, and turns the caller's
[a; b] into the bounds l and u. It can then hold a foothold where it is (:meth:`hold`).

This is the per-solve hot path, kept apart from how the rows are derived.
"""

import numpy as np

from sim.planner.constraints import RowBlock


class RotatedRows:
    """Row blocks stacked into (C, l, u) for proxsuite, filled in per solve.

    Args:
        blocks: the row blocks, in the order of the rows of C.
        inner_width: the inner width bound [m] as a function of the relative yaw [rad]
            (vectorised), applied to the rows a block marks ``inner``; None leaves every
            bound as the blocks give it.
    """

    def __init__(self, blocks: list[RowBlock], inner_width=None):
        self._x = np.vstack([b.x for b in blocks])
        self._y = np.vstack([b.y for b in blocks])
        self._angle_map = np.vstack([b.angle for b in blocks])
        self._lo_given = np.concatenate([b.lower for b in blocks])
        self._hi_given = np.concatenate([b.upper for b in blocks])
        # the bounds in force: the given ones, inner width bounds widened per solve
        self._lo, self._hi = self._lo_given.copy(), self._hi_given.copy()
        inner = np.concatenate(
            [np.zeros(len(b.lower)) if b.inner is None else b.inner for b in blocks]
        )
        self._inner_width = inner_width
        self._inner_rows = np.flatnonzero(inner) if inner_width is not None else np.zeros(0, int)
        self._inner_left = inner[self._inner_rows] > 0
        turn = [np.zeros_like(b.angle) if b.turn is None else b.turn for b in blocks]
        self._inner_turn = np.vstack(turn)[self._inner_rows]
        self._yaw_key = None
        #: [E_a; E_b]: the caller computes [a; b] = offset_map q (with its own products)
        self.offset_map = np.vstack([b.a for b in blocks] + [b.b for b in blocks])
        n_rows = self._x.shape[0]
        self.n_rows = n_rows
        self.c = self._x.copy()  # rotated for zero yaws: C = X
        self.lower = np.empty(n_rows)
        self.upper = np.empty(n_rows)
        self._scratch = np.empty_like(self._x)
        self._angle_key = np.zeros(n_rows).tobytes()
        self._straight = True  # every row's yaw is 0
        self._cos = np.ones(n_rows)
        self._sin = np.zeros(n_rows)
        self._offset = np.zeros(n_rows)
        if self._inner_rows.size:  # the bounds at zero yaws, as the first solve walking straight
            self._widen_inner(np.zeros(self._angle_map.shape[1]))

    def update(self, yaw_involved: np.ndarray, offsets: np.ndarray) -> None:
        """Write C, l and u for this solve.

        Args:
            yaw_involved: yaw of each involved foothold [rad].
            offsets: [a; b] of every row, ``offset_map @ q`` [m].
        """
        if self._inner_rows.size:
            self._widen_inner(yaw_involved)
        angle = self._angle_map.dot(yaw_involved)
        key = angle.tobytes()  # comparing bytes costs a tenth of np.array_equal here
        if key != self._angle_key:
            self._angle_key = key
            np.cos(angle, out=self._cos)
            np.sin(angle, out=self._sin)
            np.multiply(self._cos[:, None], self._x, out=self.c)
            self.c += np.multiply(self._sin[:, None], self._y, out=self._scratch)
            self._straight = not np.count_nonzero(angle)
        n_rows, offset = self.n_rows, self._offset
        if self._straight:  # cos θ = 1, sin θ = 0: the offsets are the a's
            np.copyto(offset, offsets[:n_rows])
        else:
            np.multiply(self._cos, offsets[:n_rows], out=offset)
            offset += self._sin * offsets[n_rows:]
        np.subtract(self._lo, offset, out=self.lower)
        np.subtract(self._hi, offset, out=self.upper)

    def _widen_inner(self, yaw_involved: np.ndarray) -> None:
        """Set the inner width bounds for these yaws, never past the opposite bound."""
        key = np.asarray(yaw_involved).tobytes()
        if key == self._yaw_key:
            return
        self._yaw_key = key
        width = self._inner_width(self._inner_turn.dot(yaw_involved))
        rows, left = self._inner_rows, self._inner_left
        lo, hi = self._lo_given[rows], self._hi_given[rows]
        self._lo[rows[left]] = np.minimum(np.maximum(lo[left], width[left]), hi[left])
        self._hi[rows[~left]] = np.maximum(np.minimum(hi[~left], -width[~left]), lo[~left])

    def hold(
        self,
        row: int,
        predecessor_xy: np.ndarray,
        target_xy: np.ndarray,
        wider: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Turn the foot rows ``row`` (along) and ``row + 1`` (across) into equalities.

        Call after ``update``. The foothold is held at ``R(θ_p)ᵀ (target - p)``, clipped
        to its hull, in the frame of its stance foot p, which the caller must have checked
        is fixed (a free p would move with the held foothold).

        Args:
            row: the foothold's along row.
            predecessor_xy: (2,) its stance foot p [m].
            target_xy: (2,) where to hold it, world frame [m].
            wider: (lo, hi) bounds (along, across) of a larger hull in p's frame, whose
                outer sides widen the hull the hold is clipped to (a recovery step); its
                inner side (the feet's gap) stays the hull's [m].
        """
        c, s = self._cos[row], self._sin[row]
        dx, dy = np.asarray(target_xy, dtype=float) - np.asarray(predecessor_xy, dtype=float)
        rows = slice(row, row + 2)
        lo, hi = self._lo[rows], self._hi[rows]
        if wider is not None:
            inner_lo, inner_hi = lo[1], hi[1]
            lo, hi = np.minimum(lo, wider[0]), np.maximum(hi, wider[1])
            if inner_lo > 0.0:  # a left foot: its lower across bound is the inner one
                lo[1] = inner_lo
            else:
                hi[1] = inner_hi
        local = np.clip((c * dx + s * dy, -s * dx + c * dy), lo, hi)
        self.lower[rows] = local - self._offset[rows]
        self.upper[rows] = local - self._offset[rows]
