"""Inward pushes while walking: hold the weight on the old stance foot before the next lift.

Pushed inward (towards the stance foot) in single support, the swing foot cannot step
under the DCM: that would cross the stance foot. It lands as planned (or sooner), and the
foot that must step out towards the push is the old stance foot, the next to lift. Lifting
it puts the CoP on the new stance foot, on the far side of the DCM, and the DCM diverges
from there at ω (ξ - p): from 0.11 m beyond the old stance foot's centre the next single
support would leave it some 0.7 m out (traced in a 0.3 m/s mid-swing inward push, which
fell so). While both feet are down, though, the CoP may stay under the old stance foot's
outer edge, and a DCM still inside that sole comes back from it.

So at each MPC sample in double support, when the next foot to lift is the one on the
side the DCM error points to (beyond the step adjustment's dead band) and the DCM is
beyond that foot's centre line, that lift is delayed by one sample, up to
``lift_delay_max_s`` per step: the schedule's double
support grows (:meth:`sim.planner.steps.SupportSchedule.delay_lift`), the plan is solved
around it, and the stabiliser's DCM feedback, with the CoP free over both feet, brings
the DCM back before the foot lifts; the step adjustment then places that foot out.

An unpushed walk's DCM error stays within the dead band, so it never delays a lift.
"""

import numpy as np

from sim.planner.steps import LEFT, SupportSchedule

_EPS_S = 1e-9


def next_lift(schedule: SupportSchedule, t: float) -> int:
    """The step (1-based) that lifts next after ``t`` within the walk under way, or 0.

    0 when a foot swings at ``t``, before the walk's first step has landed, or when no step
    is left to lift.
    """
    if schedule.n_steps == 0 or schedule.swing_foothold(t) >= 0:
        return 0
    j = int(schedule.lift_times_s.searchsorted(t + _EPS_S, side="right"))  # steps lifted
    if j < 1 or j >= len(schedule.lift_times_s):
        return 0
    if schedule.land_times_s[j + 1] > t + _EPS_S:
        return 0  # step j has not landed: not a double support inside a walk
    if j + 1 in set(int(i) for i in schedule.walk_first_step):
        return 0  # the next lift begins another walk
    return j + 1


def pushed_outward(
    schedule: SupportSchedule, footholds: np.ndarray, swinging: int, excess: np.ndarray
) -> bool:
    """The DCM error beyond the dead band points more outward than along the stance foot.

    Outward: away from the stance foot (foothold ``swinging - 1``), towards the side of
    the swing foot (foothold ``swinging``), in the world frame.

    Args:
        schedule: the support schedule (the swing's side).
        footholds: (n, 3) the walker's footholds.
        swinging: the swing's foothold.
        excess: (2,) the DCM error beyond the dead band, world frame [m].
    """
    stance = footholds[swinging - 1]
    left = np.array([-np.sin(stance[2]), np.cos(stance[2])])  # the stance foot's left
    across = left if int(schedule.sides[swinging]) == LEFT else -left
    along = np.array([across[1], -across[0]])
    outward = float(excess @ across)
    return outward > 0.0 and outward > abs(float(excess @ along))


def towards_lifting_foot(schedule: SupportSchedule, footholds: np.ndarray, step: int) -> np.ndarray:
    """(2,) the unit vector from the new stance foot towards the foot lifting at ``step``.

    Across the stance foot (foothold ``step``), in the world frame.
    """
    stance = footholds[step]
    left = np.array([-np.sin(stance[2]), np.cos(stance[2])])  # the stance foot's left
    return left if int(schedule.sides[step + 1]) == LEFT else -left


class LiftHold:
    """Delays the next lift while the DCM error points to the lifting foot's side.

    Args:
        max_delay_s: the longest a step's lift may be delayed [s] (0: never).
        threshold_m: the DCM error towards the lifting foot beyond which it waits [m].
        period_s: MPC period: each decision delays by this much [s].

    Attributes:
        delayed_steps: steps whose lift was delayed.
    """

    def __init__(self, max_delay_s: float, threshold_m: float, period_s: float):
        self.max_delay_s = max_delay_s
        self.threshold_m = threshold_m
        self.period_s = period_s
        self.delayed_steps: set[int] = set()

    def before_solve(self, walker, t: float, error: np.ndarray, dcm: np.ndarray) -> bool:
        """At the MPC sample ``t``: delay the next lift if it is due and the DCM waits for it.

        It waits while both the DCM error and the DCM point to the lifting foot: the error
        beyond ``threshold_m`` (a push, not the walk's own tracking), and the estimated DCM
        beyond that foot's centre line. A DCM error towards it with the DCM between the
        feet, as a forward or backward push leaves it, is caught by stepping: holding a
        forward-inward push of 0.375 m/s until the DCM was 3 cm inside the centre line
        fell, its forward motion carried on, where lifting at once stepped it out.

        Args:
            walker: the :class:`sim.planner.walker.Walker` (its schedule is changed).
            t: the sample's time [s].
            error: (2,) ξ_estimated - ξ_reference [m].
            dcm: (2,) ξ_estimated [m].

        Returns True when a lift was delayed.
        """
        if self.max_delay_s <= 0.0:
            return False
        schedule = walker.schedule
        step = next_lift(schedule, t)
        if step == 0:
            return False
        lift_s = float(schedule.lift_times_s[step - 1])
        if lift_s > t + self.period_s + _EPS_S:
            return False  # not due before the next sample
        delay = min(self.period_s, self.max_delay_s - schedule.lift_delays_s.get(step, 0.0))
        if delay < 0.5 * self.period_s:
            return False  # waited the longest already
        if not self._waits(walker.footholds, schedule, step, error, dcm):
            return False
        if walker.delay_lift(step, delay) <= 0.0:
            return False  # a later walk's start bounds it
        self.delayed_steps.add(step)
        return True

    def _waits(
        self,
        footholds: np.ndarray,
        schedule: SupportSchedule,
        step: int,
        error: np.ndarray,
        dcm: np.ndarray,
    ) -> bool:
        """Both the DCM error and the DCM point to the foot that lifts at ``step``."""
        across = towards_lifting_foot(schedule, footholds, step)
        if float(error @ across) <= self.threshold_m:
            return False  # not pushed towards the lifting foot
        along = np.array([-across[1], across[0]])
        if abs(float(error @ along)) > self.threshold_m:
            return False  # the robot runs on forward or back while the lift waits: step
        stance = footholds[step, :2]
        lifting_m = float((footholds[step - 1, :2] - stance) @ across)
        return float((dcm - stance) @ across) > lifting_m
