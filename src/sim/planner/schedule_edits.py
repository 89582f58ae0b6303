"""The controller's edits of a support schedule while the run goes on.

:class:`sim.planner.steps.SupportSchedule` is built with the gait's times; these are the
ways the controller changes it afterwards, mixed into it as :class:`ScheduleEdits`:

- step timing adaptation moves a landing, and the rest of its walk with it
  (:meth:`ScheduleEdits.retime_landing`);
- an inward push holds the weight on the old stance foot by delaying the next lift
  (:meth:`ScheduleEdits.delay_lift`);
- a push while standing adds a walk of recovery steps (:meth:`ScheduleEdits.append_walk`);
- a command not known ahead (a keyboard) grows or cuts the last walk
  (:meth:`ScheduleEdits.resize_last_walk`).

Each edit drops the schedule's cached horizon layouts. They live apart from the schedule's
construction and its queries (which every sample and every control tick reads) so that
each module reads in one go.
"""

import numpy as np

_EPS_S = 1e-9  # the schedule's time tolerance, as in sim.planner.steps [s]


class ScheduleEdits:
    """The run-time edits of :class:`sim.planner.steps.SupportSchedule`, mixed into it.

    Not used alone: the methods read and write the schedule's attributes (its timing, the
    per-step lift, landing and single-support times, the per-walk arrays, the sides and
    the cached layouts), which :class:`~sim.planner.steps.SupportSchedule` sets up.
    """

    def append_walk(
        self,
        start_s: float,
        n_steps: int,
        double_support_s: float,
        single_support_s: float | None = None,
        first_side: int | None = None,
    ) -> bool:
        """Add a walk of ``n_steps`` (its closing step included) from ``start_s`` on.

        Recovery steps from standing: the robot stands after the schedule's last walk (or
        has never walked) and is pushed beyond what its ankles can hold. The walk's initial
        double support, which shifts the CoP onto the first stance foot, lasts
        ``double_support_s`` instead of the gait's, and its steps' single supports
        ``single_support_s`` (the gait's if None). Its first step swings the foot that
        stood during the last closing step (the feet keep alternating), or ``first_side``:
        then the two standing footholds swap sides when needed (both are down, and the
        robot stands between them), and True is returned: the caller swaps their poses.

        Raises:
            ValueError: a walk that begins before the last one has come to rest.
        """
        timing = self.timing
        if self.n_steps and start_s < self.rest_s - _EPS_S:
            raise ValueError("a walk begins before the previous one has come to rest")
        single_s = timing.single_support_s if single_support_s is None else single_support_s
        swapped = first_side is not None and int(self.sides[-2]) != first_side
        if swapped:
            self.sides = self.sides.copy()
            self.sides[-2:] = self.sides[-1], self.sides[-2]
        lift_s = start_s + double_support_s
        lifts = lift_s + np.arange(n_steps) * (single_s + timing.double_support_s)
        if self.n_steps == 0:  # the schedule stood throughout: the walk replaces it
            self.walk_steps = np.array([n_steps])
            self.walk_starts_s = np.array([start_s])
            self.walk_lifts_s = np.array([lift_s])
            self.walk_first_step = np.array([1])
            self.standing_s, self.first_lift_s = float(start_s), float(lift_s)
        else:
            self.walk_steps = np.append(self.walk_steps, n_steps)
            self.walk_starts_s = np.append(self.walk_starts_s, start_s)
            self.walk_lifts_s = np.append(self.walk_lifts_s, lift_s)
            self.walk_first_step = np.append(self.walk_first_step, self.n_steps + 1)
        self.n_steps += n_steps
        sides = list(self.sides)
        while len(sides) < self.n_steps + 2:
            sides.append(sides[-2])
        self.sides = np.array(sides)
        self.lift_times_s = np.concatenate([self.lift_times_s, lifts])
        self.single_supports_s = np.concatenate(
            [self.single_supports_s, np.full(n_steps, single_s)]
        )
        self.land_times_s = np.concatenate([self.land_times_s, lifts + single_s])
        self.walk_ends_s = self.land_times_s[self.walk_first_step + self.walk_steps]
        self._layouts.clear()
        return swapped

    def resize_last_walk(self, n_steps: int, now_s: float) -> None:
        """Give the last walk ``n_steps`` (its closing step included), longer or shorter.

        A command not known ahead (a keyboard): the walk grows a step at a time while the
        command lasts and is cut short when it ends, so its closing step is the first to
        lift after the stop. Added steps follow the last one at the gait's timing (after
        its own single support, which a retimed step changed); cut steps are dropped with
        their footholds. Cached layouts are dropped.

        Args:
            n_steps: the walk's steps from now on.
            now_s: the time now: a step lifted by then cannot be cut [s].

        Raises:
            ValueError: no walk, a walk of no steps, a cut that drops a step already
                lifted or leaves a closing step that has landed, or a walk that has closed
                grown.
        """
        if self.n_steps == 0 or n_steps < 1:
            raise ValueError("only a walk under way can be resized, to one step or more")
        timing = self.timing
        first = int(self.walk_first_step[-1])  # the walk's first step (1-based)
        total = first - 1 + n_steps  # steps in the schedule after the resize
        if total < self.n_steps:
            if self.lift_times_s[total] <= now_s + _EPS_S:
                raise ValueError("a step already lifted cannot be cut")
            if self.land_times_s[total + 1] <= now_s + _EPS_S:
                raise ValueError("the new closing step has already landed")
            self.lift_times_s = self.lift_times_s[:total]
            self.single_supports_s = self.single_supports_s[:total]
            self.land_times_s = self.land_times_s[: total + 2]
            self.sides = self.sides[: total + 2]
        elif total > self.n_steps:
            added = total - self.n_steps
            next_lift_s = self.land_times_s[-1] + timing.double_support_s
            if next_lift_s <= now_s + _EPS_S:
                raise ValueError("a walk that has closed cannot grow")
            lifts = next_lift_s + np.arange(added) * timing.step_s
            self.lift_times_s = np.concatenate([self.lift_times_s, lifts])
            self.single_supports_s = np.concatenate(
                [self.single_supports_s, np.full(added, timing.single_support_s)]
            )
            self.land_times_s = np.concatenate([self.land_times_s, lifts + timing.single_support_s])
            self.sides = np.concatenate(
                [self.sides, [self.sides[-2 + (i % 2)] for i in range(added)]]
            )
        self.n_steps = total
        self.lift_delays_s = {j: d for j, d in self.lift_delays_s.items() if j <= total}
        self.walk_steps = self.walk_steps.copy()
        self.walk_steps[-1] = n_steps
        self.walk_ends_s = self.land_times_s[self.walk_first_step + self.walk_steps]
        self._layouts.clear()

    def retime_landing(self, foothold: int, land_s: float) -> float:
        """Move the landing of ``foothold`` (a step not yet landed) to ``land_s``.

        Step timing adaptation: the rest of its walk moves with it (the double support
        after it and the later steps keep their durations), so the gait goes on from the
        new landing; a later walk keeps its start, so a landing is never moved past what
        would leave that walk's start before the robot has come to rest. Cached layouts
        are dropped. Returns the shift applied [s].
        """
        # step j lands foothold j + 1 and lifts at lift_times_s[j - 1]: the later steps
        delta = self._shift_walk(
            foothold, foothold - 1, land_s - float(self.land_times_s[foothold])
        )
        if delta:
            self.single_supports_s[foothold - 2] += delta
        return delta

    def delay_lift(self, step: int, delay_s: float) -> float:
        """Lift ``step`` (1-based, not yet lifted) ``delay_s`` later, the rest of its walk with it.

        The double support before it lasts that much longer (the CoP reference shifts onto
        the new stance foot more slowly), the later steps keep their durations; as in
        :meth:`retime_landing`, a later walk keeps its start. Cached layouts are dropped.
        Returns the delay applied [s].
        """
        delta = self._shift_walk(step + 1, step - 1, delay_s)  # its own lift, then the rest
        if delta:
            self.lift_delays_s[step] = self.lift_delays_s.get(step, 0.0) + delta
        return delta

    def _shift_walk(self, foothold: int, first_lift: int, delta_s: float) -> float:
        """Shift the rest of a walk: its landings from ``foothold``, its lifts from ``first_lift``.

        Both move by ``delta_s`` to the end of their walk, bounded so that a later walk keeps
        its start (never before the robot has come to rest). Cached layouts are dropped.
        Returns the shift applied [s] (0.0: none).
        """
        w = int(np.searchsorted(self.walk_first_step + self.walk_steps, foothold))
        last = int(self.walk_first_step[w] + self.walk_steps[w])  # the walk's closing foothold
        delta = delta_s
        if w + 1 < len(self.walk_starts_s):
            rest_s = self.land_times_s[last] + self.timing.final_transfer_s
            delta = min(delta, float(self.walk_starts_s[w + 1] - rest_s))
        if abs(delta) < _EPS_S:
            return 0.0
        self.land_times_s[foothold : last + 1] += delta
        self.lift_times_s[first_lift : last - 1] += delta
        self.walk_ends_s = self.land_times_s[self.walk_first_step + self.walk_steps]
        self._layouts.clear()
        return delta
