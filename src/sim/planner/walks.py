"""The support schedules of a scenario's walks: how many steps a commanded walk takes.

A scenario's command is known ahead, so its walks (the intervals with a non-zero command)
give the whole support sequence before the run starts (:func:`walks_schedule`). A
command that is not known ahead (a keyboard) grows the schedule while the run goes
instead (``sim.controller.online_steps``).
"""

from collections.abc import Sequence

import numpy as np

from sim.planner.steps import GaitTiming, SupportSchedule

_EPS_S = 1e-9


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
    walks = [(walking_from_s, walking_until_s)] if walking_until_s > _EPS_S else []
    return walks_schedule(timing, walks, period_s, horizon)


def walks_schedule(
    timing: GaitTiming,
    walks_s: Sequence[tuple[float, float]],
    period_s: float,
    horizon: int,
) -> SupportSchedule:
    """The support sequence of a run commanded to walk over each of ``walks_s``, standing between.

    Each walk [start, end) is stepped as :func:`walking_schedule` steps one: an initial
    double support from the command's start, steps while it lasts, a closing step; then
    the final transfer, and double support until the next walk's command. A walk whose
    command comes before the previous walk has come to rest (its final transfer done)
    is joined to it: the robot steps in place through the short pause, as it cannot stop
    and start again sooner.

    Args:
        timing: the gait durations.
        walks_s: (start, end) of each walk, in time order, not overlapping [s].
        period_s: MPC sampling period T [s].
        horizon: N_p.
    """
    starts: list[float] = []
    ends: list[float] = []
    steps: list[int] = []
    for start_s, end_s in walks_s:
        if end_s <= _EPS_S:
            continue
        start_s = max(0.0, start_s)
        if starts:
            rest_s = (
                starts[-1]
                + timing.initial_double_support_s
                + (steps[-1] - 1) * timing.step_s
                + timing.single_support_s
                + timing.final_transfer_s
            )
            if start_s < rest_s - _EPS_S:  # too soon to stop: one walk
                ends[-1] = end_s
                steps[-1] = count_steps(timing, end_s - starts[-1])
                continue
        starts.append(start_s)
        ends.append(end_s)
        steps.append(count_steps(timing, end_s - start_s))
    if not starts:
        return SupportSchedule(timing, 0, period_s, horizon, 0.0)
    if len(starts) == 1:
        return SupportSchedule(timing, steps[0], period_s, horizon, starts[0])
    return SupportSchedule(timing, steps, period_s, horizon, starts)
