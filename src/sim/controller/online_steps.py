"""Stepping for a command not known ahead (a keyboard): ``[control] stepping = "online"``.

A scenario's support schedule is built before the run from its command
(:mod:`sim.planner.walks`). A keyboard's command comes one MPC sample at a time, so here
the schedule grows and shrinks while the run goes, by rules close to those a scenario's
walk follows:

- standing, a non-zero command starts a walk: the gait's initial double support, then steps;
- while the command lasts, the walk is kept a horizon and two steps ahead of the sample (a
  step is added as its end comes nearer), so no horizon sees it close;
- a stop (a zero command whose target, if the source gives one, is zero too: a reversal
  ramps the command through zero for one sample) cuts the walk: its closing step is the
  first step to lift at or after the stop, as a scenario's walk closes when its command
  ends. The robot finishes the step in progress, takes the closing step and stands;
- a command by the sample the closing step lifts at takes the walk on; after that the robot
  first comes to rest (closing step landed, final transfer done), then a new walk starts.
  A scenario planned ahead joins such a walk to the next one instead, stepping in place
  through the pause (:func:`sim.planner.walks.walks_schedule`).

A walk added by something else (the recovery steps of a push while standing) is left as
it was planned: the command takes over once the robot has come to rest after it.

Each decision depends only on the command at MPC samples and the schedule, so a session
re-run as a scenario file (same command, same samples) plans the same steps bit for bit.
"""

import math

import numpy as np

from sim.planner.walker import Walker

_EPS_S = 1e-9


class OnlineStepping:
    """Grows the walker's support schedule from the command, one MPC sample at a time.

    Args:
        walker: the walker whose schedule is edited (it starts with no walk).
    """

    def __init__(self, walker: Walker):
        self.walker = walker
        config = walker.config
        self.timing = config.timing
        #: how far ahead of the sample a walk under way is kept from closing [s]
        self.ahead_s = config.horizon * config.period_s + 2.0 * config.timing.step_s
        self._walks_started: set[int] = set()  # indices of the walks this object started

    def update(self, t_s: float, velocity: np.ndarray, target: np.ndarray | None = None) -> bool:
        """Start, extend or cut the walk for the command ``velocity`` at ``t_s``.

        Args:
            t_s: the MPC sample's time [s].
            velocity: (3,) the (ramped) command there.
            target: (3,) what the command ramps towards, if the source says; a zero
                command with a non-zero target is a reversal passing through zero, not a stop.

        Returns:
            Whether the schedule changed (its footholds are then to be learnt again).
        """
        schedule = self.walker.schedule
        timing = self.timing
        moving = bool(np.any(velocity != 0.0)) or (
            target is not None and bool(np.any(np.asarray(target) != 0.0))
        )
        if schedule.n_steps == 0 or t_s >= schedule.rest_s - _EPS_S:
            if not moving:
                return False
            # a new walk whose closing step lands at least ``ahead_s`` from now
            to_close_s = self.ahead_s - timing.initial_double_support_s - timing.single_support_s
            n_steps = max(1, math.ceil(to_close_s / timing.step_s - 1e-9) + 1)
            self.walker.append_walk(t_s, n_steps, timing.initial_double_support_s)
            self._walks_started.add(len(schedule.walk_starts_s) - 1)
            return True
        if len(schedule.walk_starts_s) - 1 not in self._walks_started:
            return False  # not this command's walk: it ends as it was planned
        closing_lift_s = float(schedule.lift_times_s[-1])
        if closing_lift_s < t_s - _EPS_S:
            return False  # closing: the robot comes to rest before it walks again
        steps = int(schedule.walk_steps[-1])
        first = int(schedule.walk_first_step[-1])
        if moving:
            short_s = t_s + self.ahead_s - float(schedule.walk_ends_s[-1])
            if short_s <= _EPS_S:
                return False
            added = math.ceil(short_s / timing.step_s - 1e-9)
            self.walker.resize_last_walk(steps + added)
            return True
        # the first step to lift at or after the stop closes the walk
        lifts = schedule.lift_times_s[first - 1 :]
        closing = int(np.searchsorted(lifts, t_s - _EPS_S))  # 0-based within the walk
        if closing + 1 >= steps:
            return False
        self.walker.resize_last_walk(closing + 1)
        return True
