"""The receding-horizon walker: the pattern generator and the reference state it plans from.

Every T the walker solves the generator from its reference state (the CoM and waist-yaw
states, the footholds, the sample index), applies the plan's first jerk for T, and moves
to the next sample. The reference state is the plan's own, not the robot's: the
controller's stabiliser closes the loop on the robot (as lipm_walking_controller does),
and the LIPM run closes it on the LIPM itself. Between two samples :meth:`Walker.com_at`
and :meth:`Walker.yaw_at` give the reference under the committed plan's first jerk.

Nothing else integrates the reference: the LIPM loop and the robot controller both read
it from here.
"""

import dataclasses

import numpy as np

from sim.planner.command import held_over_horizon
from sim.planner.config import GeneratorConfig, MpcWeights
from sim.planner.constraints import FootHull
from sim.planner.generator import PatternGenerator
from sim.planner.lipm import axis_state_at, integrate
from sim.planner.plan import Bases, Plan
from sim.planner.steps import SupportSchedule


class Walker:
    """The generator and its reference state, advanced one sample per :meth:`commit`.

    Args:
        config: the generator's parameters.
        bases: Φ for the x, y and yaw jerks.
        schedule: the run's support sequence.
        footholds: (n_footholds, 3) x, y, yaw of every foothold: the first two are where
            the feet stand, the others a guess the first solve starts from [m, rad].
        com_state: (3, 2) initial CoM position, velocity, acceleration (x, y columns).
        yaw_state: (3,) initial waist yaw, rate, acceleration (default 0).

    Attributes:
        k: the sample the next solve is at (t = k T).
        com_state: (3, 2) the reference CoM state at sample k.
        yaw_state: (3,) the reference waist-yaw state at sample k.
        footholds: (n_footholds, 3) the footholds the next solve starts from.
        plans: every committed plan, in order.
    """

    def __init__(
        self,
        config: GeneratorConfig,
        bases: Bases,
        schedule: SupportSchedule,
        footholds: np.ndarray,
        com_state: np.ndarray,
        yaw_state: np.ndarray | None = None,
    ):
        self.config = config
        self.schedule = schedule
        self.generator = PatternGenerator(config, bases, schedule)
        #: the generator of each foot hull planned with, the configuration's first
        self._generators = {(config.hull, config.weights): self.generator}
        self.period_s = config.period_s
        self.k = 0
        self.com_state = np.array(com_state, dtype=float)
        self.yaw_state = np.zeros(3) if yaw_state is None else np.array(yaw_state, dtype=float)
        self.footholds = np.array(footholds, dtype=float)
        self.plans: list[Plan] = []
        # the committed plan's sample time, start state and first jerks
        self._plan_t_s = 0.0
        self._plan_com = self.com_state.copy()
        self._plan_yaw = self.yaw_state.copy()
        self._com_jerk = np.zeros(2)
        self._yaw_jerk = 0.0
        self._commit_axes()

    @property
    def omega(self) -> float:
        """The LIPM's natural frequency sqrt(g / h) [1/s]."""
        return self.generator.lipm.omega

    def solve(
        self,
        velocity: np.ndarray,
        hold: tuple[int, np.ndarray] | None = None,
        hold_hull: FootHull | None = None,
    ) -> Plan:
        """Plan at sample k from the reference state, without committing to the plan.

        Args:
            velocity: (3,) the command (v_x, v_y, ω_z) in the heading frame, held over the
                horizon.
            hold: (foothold, x y): a swing foot's foothold held at this world position
                (see :meth:`PatternGenerator.solve`).
            hold_hull: a larger hull the held foothold may use (a recovery step).
        """
        velocity_ref = held_over_horizon(velocity, self.config.horizon)
        return self.generator.solve(
            self.k, self.com_state, self.yaw_state, self.footholds, velocity_ref, hold, hold_hull
        )

    def commit(self, plan: Plan) -> None:
        """Follow ``plan`` for one sample: its footholds and its first jerks, then k + 1."""
        period = self.period_s
        self.plans.append(plan)
        # a copy: landings correct it in place (set_foothold), and the plan keeps what was
        # planned
        self.footholds = plan.footholds.copy()
        self._plan_t_s = self.k * period
        self._plan_com = plan.start_com
        self._plan_yaw = plan.start_yaw
        self._com_jerk = plan.com_jerk[0].copy()
        self._yaw_jerk = float(plan.yaw.jerk[0])
        self._commit_axes()
        self.com_state = integrate(self.com_state, plan.com_jerk[0], [period])[0]
        self.yaw_state = integrate(self.yaw_state, plan.yaw.jerk[0], [period])[0]
        self.k += 1

    def step(self, velocity: np.ndarray) -> Plan:
        """Solve at sample k and commit to the plan."""
        plan = self.solve(velocity)
        self.commit(plan)
        return plan

    def set_foothold(self, index: int, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Put a foothold where its foot really is (a landed foot, measured)."""
        self.footholds[index] = (x_m, y_m, yaw_rad)

    def retime_landing(self, foothold: int, land_s: float) -> float:
        """Move a swing foot's landing to ``land_s`` and the rest of its walk with it.

        Step timing adaptation (:meth:`SupportSchedule.retime_landing`); the solves from
        the next one on plan around the new timing. Returns the shift applied [s].
        """
        delta = self.schedule.retime_landing(foothold, land_s)
        if delta:
            self._rescheduled()
        return delta

    def delay_lift(self, step: int, delay_s: float) -> float:
        """Lift ``step`` later (:meth:`SupportSchedule.delay_lift`); the delay applied [s]."""
        delta = self.schedule.delay_lift(step, delay_s)
        if delta:
            self._rescheduled()
        return delta

    def append_walk(
        self,
        start_s: float,
        n_steps: int,
        double_support_s: float,
        single_support_s: float | None = None,
        first_side: int | None = None,
    ) -> None:
        """Add a walk to the schedule (recovery steps from standing).

        See :meth:`SupportSchedule.append_walk`; when the standing footholds swap sides
        (``first_side``), their poses swap too. Its footholds are first guessed where each
        foot stands; the solves from the next one on plan it.
        """
        schedule = self.schedule
        old = schedule.n_footholds
        if schedule.append_walk(start_s, n_steps, double_support_s, single_support_s, first_side):
            self.footholds[old - 2 : old] = self.footholds[[old - 1, old - 2]]
        self._guess_footholds(schedule.n_footholds)
        self._rescheduled()

    def use_hull(self, hull: FootHull, weights: MpcWeights | None = None) -> None:
        """Plan from the next solve on with the foot hull ``hull`` (eq. 11) and ``weights``.

        Recovery steps may reach further than the gait's, and be planned with other
        weights (None: the configuration's); each pair's generator is made once (its
        horizons condensed as first solved) and kept, so going back to the
        configuration's hull costs nothing.
        """
        weights = weights or self.config.weights
        generator = self._generators.get((hull, weights))
        if generator is None:
            config = dataclasses.replace(self.config, hull=hull, weights=weights)
            generator = PatternGenerator(config, self.generator.bases, self.schedule)
            self._generators[(hull, weights)] = generator
        self.generator = generator

    def _rescheduled(self) -> None:
        """The schedule changed from sample k on: every generator re-condenses from there."""
        for generator in self._generators.values():
            generator.rescheduled(self.k)

    def resize_last_walk(self, n_steps: int) -> None:
        """Give the schedule's last walk ``n_steps`` (:meth:`SupportSchedule.resize_last_walk`).

        Added footholds are first guessed at the schedule's last two footholds (planned or
        landed), alternating; cut ones are dropped.
        The solves from the next one on plan the new walk.
        """
        schedule = self.schedule
        schedule.resize_last_walk(n_steps, self.k * self.period_s)
        if schedule.n_footholds < len(self.footholds):
            self.footholds = self.footholds[: schedule.n_footholds].copy()
        else:
            self._guess_footholds(schedule.n_footholds)
        self._rescheduled()

    def _guess_footholds(self, n_footholds: int) -> None:
        """Grow the footholds to ``n_footholds``, each new one guessed at the last of its side.

        Feet alternate, so a new foothold's side is that of the one two before it: the
        guesses repeat the last two footholds. The solves from the next one on plan them.
        """
        old = len(self.footholds)
        if n_footholds > old:
            extra = self.footholds[[old - 2 + (i % 2) for i in range(n_footholds - old)]]
            self.footholds = np.vstack([self.footholds, extra])

    def restart_com(self, position_m: np.ndarray, velocity_m_s: np.ndarray) -> None:
        """Re-plan from a measured CoM position and velocity (x, y), keeping its acceleration."""
        self.com_state[0] = position_m
        self.com_state[1] = velocity_m_s

    def _commit_axes(self) -> None:
        """The committed start state and jerk of each axis as floats, for the 1 kHz reads."""
        (cx, cy), (vx, vy), (ax, ay) = self._plan_com.tolist()
        jx, jy = self._com_jerk.tolist()
        self._com_axes = ((cx, vx, ax, jx), (cy, vy, ay, jy))
        self._yaw_axis = (*self._plan_yaw.tolist(), self._yaw_jerk)

    def com_at(self, t_s: float, out: np.ndarray) -> np.ndarray:
        """(3, 2) reference CoM state at ``t_s`` under the committed plan, into ``out``.

        :func:`~sim.planner.lipm.state_at`'s cubic, in floats (it runs at 1 kHz).
        """
        tau_s = t_s - self._plan_t_s
        x_axis, y_axis = self._com_axes
        (x, vx, ax), (y, vy, ay) = axis_state_at(*x_axis, tau_s), axis_state_at(*y_axis, tau_s)
        out[:] = ((x, y), (vx, vy), (ax, ay))
        return out

    def yaw_at(self, t_s: float) -> float:
        """The reference waist yaw at ``t_s`` under the committed plan [rad]."""
        return axis_state_at(*self._yaw_axis, t_s - self._plan_t_s)[0]

    def committed_states(self, taus_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """CoM (n, 3, 2) and yaw (n, 3) states at ``taus_s`` after the committed plan's sample."""
        return (
            integrate(self._plan_com, self._com_jerk, taus_s),
            integrate(self._plan_yaw, self._yaw_jerk, taus_s),
        )

    def dcm_error(self, com_m: np.ndarray, com_velocity_m_s: np.ndarray) -> np.ndarray:
        """(2,) ξ - ξ_ref of a measured CoM against the reference at sample k [m].

        Zero before the first plan.
        """
        if not self.plans:
            return np.zeros(2)
        xi = com_m[:2] + com_velocity_m_s[:2] / self.omega
        return xi - self.reference_dcm()

    def reference_dcm(self) -> np.ndarray:
        """(2,) ξ_ref = c + ċ / ω of the reference state at sample k [m]."""
        return self.com_state[0] + self.com_state[1] / self.omega
