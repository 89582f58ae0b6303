"""Step timing and the support sequence, and what each horizon sample supports on.

Footholds are numbered in the order they are stood on. Foothold 0 is the first swing
foot where it starts (the right foot by default), foothold 1 the first stance foot.
Step j (1..J) swings the foot from foothold j-1 and lands it as foothold j+1 while
foothold j supports it::

    initial DS | step 1: SS on 1, DS 1->2 | step 2: SS on 2, DS 2->3 | ... | final DS

A run may walk several times (stop and go): each walk is such a sequence, from its own
initial double support to its own closing step and final transfer, and the robot stands in
double support between walks. The numbering carries on across walks: the next walk's
first step swings the foot that stood during the previous closing step, so the feet keep
alternating and step j is still supported by foothold j.

The times are those of the gait until the controller moves them: step timing adaptation
moves a landing, and the rest of its walk with it (:meth:`SupportSchedule.retime_landing`),
and a push while standing adds a walk of recovery steps (:meth:`SupportSchedule.append_walk`).
Those edits are in :mod:`sim.planner.schedule_edits`; this module builds the schedule and
answers what it supports on when.

The CoP reference ("centre") is an affine combination of footholds with known weights:
the foothold's centre in single support, a point moving from one foot to the next in
double support. That keeps the CoP constraints (eq. 10 of the paper, docs/model.md) and
the CoP centring cost of eq. (7) linear in the footholds that are still free (the
selection matrices of Herdt et al. 2010, with weights instead of zeros and ones).
"""

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from sim.planner.schedule_edits import ScheduleEdits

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


class SupportSchedule(ScheduleEdits):
    """The support sequence of one run, with a precomputed layout per MPC sample.

    The controller's edits while the run goes on (retimed landings, delayed lifts, added
    and resized walks) come from :class:`~sim.planner.schedule_edits.ScheduleEdits`.

    Args:
        timing: the gait durations.
        n_steps: number of steps J (0: stand in double support throughout), or one count
            per walk (each at least 1) when the run walks several times.
        period_s: MPC sampling period T [s].
        horizon: N_p.
        standing_s: time stood with the CoP reference between the feet before the
            initial double support begins (until the walking command comes) [s]; with
            several walks, the time each walk's initial double support begins, ascending.
            A walk may only begin once the previous one has finished its final transfer.

    Raises:
        ValueError: walks given with different counts of steps and starts, a walk without
            steps, or a walk that begins before the previous one stands.
    """

    def __init__(
        self,
        timing: GaitTiming,
        n_steps: int | Sequence[int],
        period_s: float,
        horizon: int,
        standing_s: float | Sequence[float] = 0.0,
    ):
        walk_steps = np.atleast_1d(np.asarray(n_steps, dtype=int))
        walk_starts_s = np.atleast_1d(np.asarray(standing_s, dtype=float))
        if walk_steps.shape != walk_starts_s.shape or walk_steps.ndim != 1:
            raise ValueError("one start per walk is needed")
        if len(walk_steps) > 1 and np.any(walk_steps < 1):
            raise ValueError("each walk of several takes at least one step")
        self.timing = timing
        self.n_steps = int(walk_steps.sum())
        self.period_s = period_s
        self.horizon = horizon
        #: per walk, the number of its steps (its closing step included)
        self.walk_steps = walk_steps
        #: per walk, the time its initial double support begins [s]
        self.walk_starts_s = walk_starts_s
        self.standing_s = float(walk_starts_s[0])
        #: per walk, the time its first step lifts [s]
        self.walk_lifts_s = walk_starts_s + timing.initial_double_support_s
        self.first_lift_s = float(self.walk_lifts_s[0])
        #: per walk, its first step (1-based): the step supported by foothold j
        self.walk_first_step = 1 + np.concatenate([[0], np.cumsum(walk_steps)[:-1]])
        first = RIGHT if timing.first_swing == "right" else LEFT
        # foothold i's side: 0 is the first swing foot, then they alternate.
        self.sides = np.array([first if i % 2 == 0 else 1 - first for i in range(self.n_steps + 2)])
        self.lift_times_s = np.concatenate(
            [
                lift + np.arange(n) * timing.step_s
                for lift, n in zip(self.walk_lifts_s, walk_steps, strict=True)
            ]
        )
        # landing time of foothold i (the initial feet are down from t = 0)
        self.land_times_s = np.concatenate(
            [[0.0, 0.0], self.lift_times_s + timing.single_support_s]
        )
        #: per step, its single support [s]: the gait's, unless retimed
        self.single_supports_s = np.full(self.n_steps, timing.single_support_s)
        #: per step (1-based) whose lift was delayed, the double support added before it [s]
        self.lift_delays_s: dict[int, float] = {}
        #: per walk, the time its closing step lands [s] (0 if no steps at all)
        self.walk_ends_s = self.land_times_s[self.walk_first_step + walk_steps]
        stands_s = self.walk_ends_s[:-1] + timing.final_transfer_s
        if np.any(walk_starts_s[1:] < stands_s - _EPS_S):
            raise ValueError("a walk begins before the previous one has come to rest")
        self._layouts: dict[int, HorizonLayout] = {}

    @property
    def closing_footholds(self) -> frozenset[int]:
        """The footholds landed by each walk's closing step (beside their stance foot)."""
        if self.n_steps == 0:
            return frozenset()
        return frozenset(int(i) for i in self.walk_first_step + self.walk_steps)

    @property
    def rest_s(self) -> float:
        """When the last walk has come to rest: its closing step landed, its transfer done [s]."""
        return float(self.walk_ends_s[-1]) + self.timing.final_transfer_s

    @property
    def n_footholds(self) -> int:
        """Number of footholds, the two initial feet included."""
        return self.n_steps + 2

    @property
    def end_of_walking_s(self) -> float:
        """Time the last foot lands; double support from then on [s]."""
        return float(self.land_times_s[-1])

    def first_standing_sample(self, k: int) -> int:
        """The first sample of the horizon at k after its walk's last landing (N_p if none).

        Sample i of the horizon is at t = (k + i + 1) T; from there on the schedule stands
        in double support until the next walk, which the command held from t_k does not
        foresee. The walk is the first whose closing step lands after t_k (the last walk
        once all have).
        """
        t_k = k * self.period_s
        ahead = np.flatnonzero(self.walk_ends_s > t_k + _EPS_S)
        end_s = self.walk_ends_s[ahead[0]] if len(ahead) else self.end_of_walking_s
        samples_to_end = end_s / self.period_s - k - 1
        return int(np.clip(np.floor(samples_to_end + _EPS_S) + 1, 0, self.horizon))

    def predecessor(self, i: int) -> int:
        """The foothold that supports the step landing foothold i (-1 for initial feet)."""
        return i - 1 if i >= 2 else -1

    def centre_weights(self, t: float) -> dict[int, float]:
        """Weights of the CoP reference at time t over footholds (they sum to one)."""
        timing = self.timing
        if self.n_steps == 0:
            return {0: 0.5, 1: 0.5}
        # the walk under way, or the last one begun (the first before any)
        w = max(0, int(np.searchsorted(self.walk_starts_s, t + _EPS_S, side="right")) - 1)
        first = int(self.walk_first_step[w])  # stance foot of the walk's first step
        if t < self.walk_lifts_s[w] - _EPS_S:
            # from between the feet onto the first stance foot
            shift_s = self.walk_lifts_s[w] - self.walk_starts_s[w]  # a recovery walk's is short
            lam = max(0.0, t - self.walk_starts_s[w]) / shift_s
            return {first - 1: 0.5 * (1.0 - lam), first: 0.5 * (1.0 + lam)}
        last = first + int(self.walk_steps[w])  # the walk's closing foothold
        end_s = self.walk_ends_s[w]
        if t >= end_s - _EPS_S:
            lam = min(1.0, (t - end_s) / max(timing.final_transfer_s, _EPS_S))
            return {last - 1: 1.0 - 0.5 * lam, last: 0.5 * lam}
        # the last step lifted by t (lifts are ascending; a retimed step moves them)
        j = int(np.searchsorted(self.lift_times_s, t + _EPS_S, side="right"))
        phase = t - self.lift_times_s[j - 1]
        single_support_s = self.single_supports_s[j - 1]
        if phase < single_support_s - _EPS_S:
            return {j: 1.0}
        double_support_s = timing.double_support_s
        if j + 1 in self.lift_delays_s:
            double_support_s += self.lift_delays_s[j + 1]  # the next lift was delayed
        lam = (phase - single_support_s) / double_support_s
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
        # the last step lifted by t (lifts are ascending); the method, not np.searchsorted's
        # wrapper: this runs at 1 kHz
        j = int(self.lift_times_s.searchsorted(t + _EPS_S, side="right"))
        if j >= 1 and t < self.lift_times_s[j - 1] + self.single_supports_s[j - 1] - _EPS_S:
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
