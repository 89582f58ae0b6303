"""Step timing and the support sequence, and what each horizon sample supports on.

Footholds are numbered in the order they are stood on. Foothold 0 is the first swing
foot where it starts (the right foot by default), foothold 1 the first stance foot.
Step j (1..J) swings the foot from foothold j-1 and lands it as foothold j+1 while
foothold j supports it::

    initial DS | step 1: SS on 1, DS 1->2 | step 2: SS on 2, DS 2->3 | ... | final DS

The CoP reference ("centre") is an affine combination of footholds with known weights:
the foothold's centre in single support, a point moving from one foot to the next in
double support. That keeps the CoP constraints (eq. 10 of the paper, docs/model.md) and
the CoP centring cost of eq. (7) linear in the footholds that are still free (the
selection matrices of Herdt et al. 2010, with weights instead of zeros and ones).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

LEFT, RIGHT = 0, 1
_EPS_S = 1e-9


@dataclass(frozen=True)
class GaitTiming:
    """Durations of the gait (defaults from the paper: 0.8 s steps, 0.7 s SS + 0.1 s DS).

    Attributes:
        single_support_s: single-support duration of a step [s].
        double_support_s: double-support duration at the end of a step [s].
        initial_double_support_s: standing double support before the first step, while
            the CoM shifts onto the first stance foot [s].
        final_transfer_s: after the last step, time for the CoP reference to move from the
            last stance foot to between the feet [s].
        freeze_before_landing_s: a foothold that lands within this time of a solve is no
            longer optimised [s].
        first_swing: which foot steps first, ``"right"`` or ``"left"``.
    """

    single_support_s: float = 0.7
    double_support_s: float = 0.1
    initial_double_support_s: float = 0.8
    final_transfer_s: float = 0.4
    freeze_before_landing_s: float = 0.1
    first_swing: str = "right"

    @property
    def step_s(self) -> float:
        """Duration of one step, SS + DS [s]."""
        return self.single_support_s + self.double_support_s


@dataclass(frozen=True)
class HorizonLayout:
    """Which footholds the samples of one horizon stand on, and how.

    Attributes:
        footholds: indices of the footholds involved, ascending.
        weights: (N_p, len(footholds)); sample i's CoP centre is ``weights[i] @ p``.
        free: bool per involved foothold: optimised in this solve.
        land_sample: per involved foothold, the horizon sample (0-based; sample i is at
            t_k + (i + 1) T) at which it lands, or -1 if it landed at or before t_k.
        predecessor: per involved foothold, the index of the foothold it is placed
            relative to (its step's stance foot), or -1 for the initial feet.
    """

    footholds: np.ndarray
    weights: np.ndarray
    free: np.ndarray
    land_sample: np.ndarray
    predecessor: np.ndarray

    @cached_property
    def free_positions(self) -> np.ndarray:
        """Column indices (into ``footholds``) of the free footholds."""
        return np.flatnonzero(self.free)

    @cached_property
    def fixed_positions(self) -> np.ndarray:
        """Column indices (into ``footholds``) of the fixed footholds."""
        return np.flatnonzero(~self.free)


class SupportSchedule:
    """The support sequence of one run, with a precomputed layout per MPC sample.

    Args:
        timing: the gait durations.
        n_steps: number of steps J (0: stand in double support throughout).
        period_s: MPC sampling period T [s].
        horizon: N_p.
        standing_s: time stood with the CoP reference between the feet before the
            initial double support begins (until the walking command comes) [s].
    """

    def __init__(
        self,
        timing: GaitTiming,
        n_steps: int,
        period_s: float,
        horizon: int,
        standing_s: float = 0.0,
    ):
        self.timing = timing
        self.n_steps = n_steps
        self.period_s = period_s
        self.horizon = horizon
        self.standing_s = standing_s
        self.first_lift_s = standing_s + timing.initial_double_support_s
        first = RIGHT if timing.first_swing == "right" else LEFT
        # foothold i's side: 0 is the first swing foot, then they alternate.
        self.sides = np.array([first if i % 2 == 0 else 1 - first for i in range(n_steps + 2)])
        j = np.arange(1, n_steps + 1)
        self.lift_times_s = self.first_lift_s + (j - 1) * timing.step_s
        # landing time of foothold i (the initial feet are down from t = 0)
        self.land_times_s = np.concatenate(
            [[0.0, 0.0], self.lift_times_s + timing.single_support_s]
        )
        self._layouts: dict[int, HorizonLayout] = {}

    @property
    def n_footholds(self) -> int:
        """Number of footholds, the two initial feet included."""
        return self.n_steps + 2

    @property
    def end_of_walking_s(self) -> float:
        """Time the last foot lands; double support from then on [s]."""
        return float(self.land_times_s[-1])

    def first_standing_sample(self, k: int) -> int:
        """The first sample of the horizon at k after the last landing (N_p if none).

        Sample i of the horizon is at t = (k + i + 1) T; from there on the schedule stands
        in its final double support.
        """
        samples_to_end = self.end_of_walking_s / self.period_s - k - 1
        return int(np.clip(np.floor(samples_to_end + _EPS_S) + 1, 0, self.horizon))

    def predecessor(self, i: int) -> int:
        """The foothold that supports the step landing foothold i (-1 for initial feet)."""
        return i - 1 if i >= 2 else -1

    def centre_weights(self, t: float) -> dict[int, float]:
        """Weights of the CoP reference at time t over footholds (they sum to one)."""
        timing = self.timing
        if self.n_steps == 0:
            return {0: 0.5, 1: 0.5}
        if t < self.first_lift_s - _EPS_S:
            # from between the feet onto foothold 1
            lam = max(0.0, t - self.standing_s) / timing.initial_double_support_s
            return {0: 0.5 * (1.0 - lam), 1: 0.5 * (1.0 + lam)}
        last = self.n_steps + 1
        if t >= self.end_of_walking_s - _EPS_S:
            lam = min(1.0, (t - self.end_of_walking_s) / max(timing.final_transfer_s, _EPS_S))
            return {last - 1: 1.0 - 0.5 * lam, last: 0.5 * lam}
        j = int(np.floor((t - self.first_lift_s) / timing.step_s + _EPS_S)) + 1
        phase = t - self.lift_times_s[j - 1]
        if phase < timing.single_support_s - _EPS_S:
            return {j: 1.0}
        lam = (phase - timing.single_support_s) / timing.double_support_s
        return {j: 1.0 - lam, j + 1: lam}

    def in_contact(self, t: float) -> tuple[bool, bool]:
        """(left, right) foot on the ground at time t, from the schedule."""
        swinging = self.swing_foothold(t)
        if swinging < 0:
            return True, True
        side = self.sides[swinging]
        return side != LEFT, side != RIGHT

    def swing_foothold(self, t: float) -> int:
        """The foothold the swing foot is travelling to at time t, or -1 in double support."""
        for j in range(1, self.n_steps + 1):
            lift = self.lift_times_s[j - 1]
            if lift - _EPS_S <= t < lift + self.timing.single_support_s - _EPS_S:
                return j + 1
        return -1

    def layout(self, k: int) -> HorizonLayout:
        """The layout of the horizon that starts at sample k (t_k = k T), cached."""
        cached = self._layouts.get(k)
        if cached is None:
            cached = self._layouts[k] = self._build_layout(k)
        return cached

    def _build_layout(self, k: int) -> HorizonLayout:
        t_k = k * self.period_s
        times = t_k + self.period_s * np.arange(1, self.horizon + 1)
        # a foothold with zero weight would be a free variable without a cost
        rows = [{i: w for i, w in self.centre_weights(t).items() if w > 1e-12} for t in times]
        involved = set().union(*rows)
        frozen_until = t_k + self.timing.freeze_before_landing_s + _EPS_S
        free = {i for i in involved if self.land_times_s[i] > frozen_until}
        involved |= {self.predecessor(i) for i in free}
        footholds = np.array(sorted(involved))
        column = {i: c for c, i in enumerate(footholds)}
        weights = np.zeros((self.horizon, len(footholds)))
        for s, row in enumerate(rows):
            for i, w in row.items():
                weights[s, column[i]] = w
        land = self.land_times_s[footholds]
        land_sample = np.where(
            land > t_k + _EPS_S, np.rint((land - t_k) / self.period_s).astype(int) - 1, -1
        )
        return HorizonLayout(
            footholds=footholds,
            weights=weights,
            free=np.array([i in free for i in footholds]),
            land_sample=land_sample,
            predecessor=np.array([self.predecessor(i) for i in footholds]),
        )


def count_steps(timing: GaitTiming, walking_until_s: float) -> int:
    """Steps taken to walk until ``walking_until_s``, plus one closing step.

    Steps start while the command is non-zero; a last step then brings the feet side by
    side. No command, no steps.
    """
    if walking_until_s <= _EPS_S:
        return 0
    walking = max(0.0, walking_until_s - timing.initial_double_support_s)
    return int(np.ceil(walking / timing.step_s - 1e-9)) + 1


def walking_schedule(
    timing: GaitTiming,
    walking_from_s: float,
    walking_until_s: float,
    period_s: float,
    horizon: int,
) -> SupportSchedule:
    """The support sequence of a run commanded to walk over [walking_from_s, walking_until_s).

    The robot stands, its CoP reference between the feet, until the command comes; the
    initial double support then shifts it onto the first stance foot, so a robot told to
    walk later does not step in place until then.
    """
    standing = max(0.0, walking_from_s) if walking_until_s > _EPS_S else 0.0
    n_steps = count_steps(timing, walking_until_s - standing)
    return SupportSchedule(timing, n_steps, period_s, horizon, standing)
