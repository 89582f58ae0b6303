"""How a push moves the steps: the step adjustments while walking, recovery steps while standing.

The walker plans from its own reference state, so a push shows as a DCM error, the
estimated DCM against the reference's. Beyond a dead band the error moves the steps:

- walking, the swing foot's foothold moves by ``step_dcm_gain`` times the excess, within
  the foot's reach (on by default); with ``step_timing`` its touchdown time is chosen with
  it (:mod:`sim.controller.step_timing`) and the schedule re-planned around the new landing;
  ``recovery_forward_m`` / ``recovery_outward_m`` let an adjusted step reach further than
  the plan's steps;
  with ``landing_on_contact`` an adjusted swing lands where it meets the ground, its
  landing and the rest of the walk moved to then (:class:`ReferenceInterpolator`), and
  the next step's landing is timed from the DCM as with ``step_timing``;
- standing, with ``step_timing`` or ``recovery_from_standing``, a DCM beyond what the
  ankles hold adds a walk of recovery steps; with ``recovery_capture`` those are capture
  steps planned from the measured CoM (:mod:`sim.controller.recovery` picks the foot).
"""

from dataclasses import replace

import numpy as np

from sim.controller.config import ControlConfig
from sim.controller.estimator import ComEstimate
from sim.controller.lateral_steps import LiftHold, pushed_outward
from sim.controller.recovery import capture_hull, capture_weights, choose_swing_side, feet_frame
from sim.controller.references import ReferenceInterpolator
from sim.controller.step_timing import TimingLimits, decide_landing
from sim.planner.config import GeneratorConfig
from sim.planner.constraints import FootHull
from sim.planner.plan import Plan
from sim.planner.soft_rows import SOFT
from sim.planner.steps import LEFT
from sim.planner.walker import Walker

#: a landing is moved only by at least this much, so noise in the DCM error does not
#: jitter the timing of a step it barely changes [s]
_RETIME_MIN_S = 0.02


def recovery_hull(hull: FootHull, control: ControlConfig) -> FootHull | None:
    """The hull of a step adjusted after a push: ``hull`` widened forward, back and outward.

    None when ``control`` widens nothing (an adjusted step stays in the planner's hull).
    """
    forward, outward = control.recovery_forward_m, control.recovery_outward_m
    if forward <= 0.0 and outward <= 0.0:
        return None
    return replace(
        hull,
        forward_max_m=hull.forward_max_m + forward,
        forward_min_m=hull.forward_min_m - forward,
        width_max_m=hull.width_max_m + outward,
    )


class PushSteps:
    """The step adjustments and recovery walks of one walk, and what they did.

    Args:
        walker: the walker whose plan and schedule the steps are in.
        interpolator: the references (its swing foot is retimed with its landing).
        estimate: the estimated CoM, updated in place every tick.
        config: the pattern generator's parameters.
        control: the keys that switch and tune the responses.
        dt_s: control period [s] (landings are moved to a tick).

    Attributes:
        step_adjustments: solves whose swing foothold was moved.
        retimed_steps: footholds whose landing time was adapted.
        recovery_walks: walks added to recover from pushes while standing.
        normal_n: (2,) the feet's vertical forces at the last tick [N], set by the caller.
    """

    def __init__(
        self,
        walker: Walker,
        interpolator: ReferenceInterpolator,
        estimate: ComEstimate,
        config: GeneratorConfig,
        control: ControlConfig,
        dt_s: float,
    ):
        self.walker = walker
        self.schedule = walker.schedule
        self.interpolator = interpolator
        self.estimate = estimate
        self.config = config
        self.control = control
        self.dt_s = dt_s
        self.step_adjustments = 0
        self.retimed_steps: set[int] = set()
        self.recovery_walks = 0
        self.normal_n = np.zeros(2)
        self._capture_walk_end_s = -1.0  # a capture walk's closing landing [s]
        self._recovery_steps = 0  # steps of the schedule's recovery walks
        self._capture_replanned = 0  # footholds before this one have been planned from
        self._outward_swings: set[int] = set()  # swings timed after an outward push
        self._timing_limits = TimingLimits(
            min_single_support_s=control.min_single_support_s,
            max_single_support_s=control.max_single_support_s,
            swing_speed_m_s=control.swing_speed_m_s,
            swing_forward_speed_m_s=control.swing_forward_speed_m_s,
            timing_cost_m_s=control.timing_cost_m_s,
        )
        #: where an adjusted step may land (None: the planner's hull)
        self.recovery_hull = recovery_hull(config.hull, control)
        self._gait_swing = interpolator.swing_config
        #: inward pushes: the next lift waits for the DCM (controller/lateral_steps.py)
        self.lift_hold = LiftHold(
            control.lift_delay_max_s, control.step_dcm_deadband_m, config.period_s
        )

    def before_solve(self, t: float) -> None:
        """Standing and pushed beyond the ankles: add recovery steps; end a capture walk."""
        control = self.control
        stepping_from_standing = control.step_timing or (
            control.recovery_from_standing and self._never_walked()
        )
        if stepping_from_standing and self._dcm_beyond_the_feet(t):
            steps_before = self.schedule.n_steps
            if self.control.recovery_capture:
                self._start_capture_walk(t)
            else:
                # pushed while standing: recovery steps; the step adjustment places them
                self.walker.append_walk(t, self.control.recovery_steps, self.config.period_s)
                self.interpolator.on_new_walk()
            self.recovery_walks += 1
            self._recovery_steps += self.schedule.n_steps - steps_before
        if self._capture_walk_end_s >= 0.0:
            # a step landed on contact brings the closing landing sooner
            self._capture_walk_end_s = float(self.schedule.walk_ends_s[-1])
            if self.control.recovery_replan_on_landing:
                self._replan_after_landings(t)
        if self._capture_walk_end_s >= 0.0 and not self._capture_walk_under_way(t):
            self._soften(0.0, 0.0)
            self.walker.use_hull(self.config.hull)  # the capture walk has closed
            self.interpolator.swing_config = self._gait_swing
            self._capture_walk_end_s = -1.0
        if self.lift_hold.max_delay_s > 0.0 and self.walker.plans:
            self.lift_hold.before_solve(self.walker, t, self.dcm_error(), self._measured_dcm())

    def adjusted(self, k: int, plan: Plan) -> tuple[int, np.ndarray] | None:
        """The swing foot's new foothold (foothold, x y) for this sample's plan, or None.

        Call before committing ``plan``; a step it moves is counted.
        """
        t = k * self.config.period_s
        capture = self._capture_walk_under_way(t)
        # a loaded foot lands across its target in walking steps only: in a capture walk
        # from standing it lost the backward 0.6 m/s stand (recovery_land_on_contact's)
        self.interpolator.landing_load_n = 0.0 if capture else self.control.landing_load_n
        # a capture walk's steps land on contact by the old rule (its standing row lost
        # two cells with landing_on_contact_anywhere)
        self.interpolator.land_anywhere = self.control.landing_on_contact_anywhere and not capture
        if capture:
            if self.control.recovery_land_on_contact:
                self.interpolator.land_on_contact = self.schedule.swing_foothold(t)
            infeasible = not plan.stats.feasible or plan.stats.status == SOFT
            if self.control.recovery_infeasible_to_dcm and infeasible:
                self._aim_at_the_dcm(t, plan)
            return None  # the plan from the measured CoM places the steps
        if self.control.landing_on_contact and self._dcm_excess() is not None:
            self.interpolator.land_on_contact = self.schedule.swing_foothold(t)
        if self.control.step_timing or self._after_early_landing(t) or self._timed_outward(t):
            hold = self._timed_step(k, plan)
        else:
            hold = self._adjusted_step(k, plan)
        if hold is not None:
            self.step_adjustments += 1
        return hold

    def _timed_outward(self, t: float) -> bool:
        """``outward_step_timing``: this swing was pushed outward, so its landing is timed.

        Once the DCM error beyond the dead band has pointed outward (more than along the
        stance foot) during a swing, that swing is timed with its foothold until it lands.
        """
        if not self.control.outward_step_timing:
            return False
        swinging = self.schedule.swing_foothold(t)
        if swinging < 1:
            return False
        if swinging in self._outward_swings:
            return True
        excess = self._dcm_excess()
        if excess is None or not pushed_outward(
            self.schedule, self.walker.footholds, swinging, excess
        ):
            return False
        self._outward_swings.add(swinging)
        return True

    def _after_early_landing(self, t: float) -> bool:
        """The swing's stance foot landed on contact, before its time (``landing_on_contact``)."""
        swinging = self.schedule.swing_foothold(t)
        return swinging >= 1 and swinging - 1 in self.interpolator.landed_on_contact

    def _adjusted_step(self, k: int, plan: Plan) -> tuple[int, np.ndarray] | None:
        """The swing foot's foothold moved by the DCM error, or None (no adjustment).

        Moved by ``step_dcm_gain`` times the error beyond the deadband, from where this
        sample's plan put it, and kept within the foot's reach of where it was heading
        (the walker's footholds, from the previous plan). Call before committing ``plan``.
        """
        control = self.control
        t = k * self.config.period_s
        swinging = self.schedule.swing_foothold(t)
        if control.step_dcm_gain <= 0.0 or swinging < 0 or not self.walker.plans:
            return None
        excess = self._dcm_excess()
        if excess is None:
            return None
        heading = self.walker.footholds[swinging, :2]
        travel_s = self.schedule.land_times_s[swinging] - self.interpolator.swing_config.flat_s - t
        reach = control.step_reach_m_s * max(0.0, float(travel_s))
        target = plan.footholds[swinging, :2] + control.step_dcm_gain * excess
        return swinging, heading + np.clip(target - heading, -reach, reach)

    def _timed_step(self, k: int, plan: Plan) -> tuple[int, np.ndarray] | None:
        """Step timing adaptation: the swing's landing time and foothold, or None.

        With the DCM error beyond the dead band, :func:`decide_landing` picks both; the
        schedule, the generator's horizons and the swing foot are retimed to the new
        landing, and the foothold is set (a foothold about to land is no longer
        optimised, so a hold alone would not move it). The nominal foothold is this
        sample's plan's (solved without a hold), so adjustments do not add up from one
        sample to the next. Call before committing ``plan``.
        """
        control = self.control
        t = k * self.config.period_s
        schedule = self.schedule
        swinging = schedule.swing_foothold(t)
        swing = self.interpolator.swing
        if swinging < 0 or not self.walker.plans or swing is None or swing.touchdown_s is not None:
            return None
        excess = self._dcm_excess()
        if excess is None:
            return None
        walker = self.walker
        omega = walker.omega
        xi_ref = walker.reference_dcm()
        land_s = float(schedule.land_times_s[swinging])
        position, _, _ = swing.horizontal(t)
        decision = decide_landing(
            self._timing_limits,
            omega,
            control.step_dcm_gain,
            excess,
            xi_ref,
            walker.footholds[swinging - 1],
            plan.footholds[swinging],
            int(schedule.sides[swinging]),
            self.recovery_hull or self.config.hull,
            position[:2],
            self.interpolator.swing_config.flat_s,
            land_s - t,
            t - swing.lift_s,
        )
        new_land_s = round((t + decision.remaining_s) / self.dt_s) * self.dt_s
        if abs(new_land_s - land_s) >= _RETIME_MIN_S:
            walker.retime_landing(swinging, new_land_s)
            self.interpolator.retime_swing(t, swinging, float(schedule.land_times_s[swinging]))
            self.retimed_steps.add(swinging)
        x, y = decision.target_xy
        walker.set_foothold(swinging, x, y, plan.footholds[swinging, 2])
        return swinging, decision.target_xy

    def _start_capture_walk(self, t: float) -> None:
        """Recovery steps from standing, planned from the measured CoM (controller/recovery.py).

        The stepping foot is chosen from the measured DCM and the feet's loads, the walk
        added with a short transfer and short single supports, and the walker's reference
        restarted from the measured CoM: the MPC's CoP and terminal DCM constraints then
        place the footholds where the measured DCM can be caught, within a foot hull that
        may reach further forward and back while the walk lasts, and the stabiliser no
        longer pulls the robot back to where it stood.
        """
        control, walker, schedule = self.control, self.walker, self.schedule
        feet = np.empty((2, 3))
        feet[schedule.sides[-2:]] = walker.footholds[-2:]
        half_width = self.config.polygon.sole_width_m / 2.0 - control.standing_step_margin_m
        side = choose_swing_side(self._measured_dcm(), feet, self.normal_n, half_width)
        self._capture_replanned = schedule.n_footholds  # the walk's first foothold
        walker.restart_com(self.estimate.position_m[:2], self.estimate.velocity_m_s[:2])
        walker.append_walk(
            t,
            control.recovery_steps,
            control.recovery_transfer_s,
            control.recovery_single_support_s,
            first_side=side,
        )
        self.interpolator.on_new_walk()
        self._capture_walk_end_s = float(schedule.walk_ends_s[-1])
        if control.recovery_swing_flat_s >= 0.0:
            self.interpolator.swing_config = replace(
                self._gait_swing, flat_s=control.recovery_swing_flat_s
            )
        walker.use_hull(
            capture_hull(self.config.hull, control), capture_weights(self.config.weights, control)
        )
        self._soften(control.recovery_soft_dcm_weight, control.recovery_soft_cop_weight)

    def _soften(self, dcm_weight: float, cop_weight: float) -> None:
        """The walker's generator solves infeasible QPs softened with these ρ (0: it does not)."""
        self.walker.generator.soft_dcm_weight = dcm_weight
        self.walker.generator.soft_cop_weight = cop_weight

    def _aim_at_the_dcm(self, t: float, plan: Plan) -> None:
        """An infeasible capture solve: its next foothold goes where the DCM will be.

        An infeasible solve's footholds are not a plan (proxsuite's iterate: (0, 0), the
        middle of the feet, for a stand pushed sideways or diagonally at 0.525-0.6 m/s),
        so the next foothold of the walk to land is put, in ``plan``, at the DCM predicted
        at its landing under the LIPM with the CoP held on the stance sole's edge the DCM
        heads for, ξ(T) = p + (ξ₀ − p) e^{ω T}, clipped into the walk's foot hull around
        the stance foot (the footholds after it are left to the next feasible solve).
        """
        schedule = self.schedule
        land = schedule.land_times_s
        ahead = np.flatnonzero(land[self._capture_replanned :] > t + 1e-9)
        if not len(ahead):
            return
        i = self._capture_replanned + int(ahead[0])
        if i < 1:
            return
        stance = self.walker.footholds[i - 1]
        c, s = np.cos(stance[2]), np.sin(stance[2])
        rotation = np.array([[c, -s], [s, c]])
        local = (self._measured_dcm() - stance[:2]) @ rotation
        polygon = self.config.polygon
        half = np.array([polygon.sole_length_m, polygon.sole_width_m]) / 2.0
        edge = np.clip(local, -half, half)
        to_land_s = max(0.0, float(land[i]) - t)
        target = edge + (local - edge) * np.exp(self.walker.omega * to_land_s)
        hull = self.walker.generator.config.hull
        sign = 1.0 if int(schedule.sides[i]) == LEFT else -1.0
        target[0] = np.clip(target[0], hull.forward_min_m, hull.forward_max_m)
        target[1] = sign * np.clip(sign * target[1], hull.width_min_m, hull.width_max_m)
        plan.footholds[i, :2] = stance[:2] + rotation @ target

    def _replan_after_landings(self, t: float) -> None:
        """Restart the walker's reference from the measured CoM once per landed recovery step.

        A landing's impact slows the CoM more than the plan's LIPM does (0.8 -> 0.45 m/s
        after a 0.35 m backward step), so the reference DCM runs ahead of the measured
        one; the stabiliser then pushes the CoP onto the foot about to lift, and the plan
        throws the next step too far. Planned again from where the robot is, the next
        step goes where the measured DCM can be caught.
        """
        landed = np.flatnonzero(self.schedule.land_times_s[self._capture_replanned :] <= t + 1e-9)
        if len(landed):
            self.walker.restart_com(self.estimate.position_m[:2], self.estimate.velocity_m_s[:2])
            self._capture_replanned += int(landed[-1]) + 1

    def _never_walked(self) -> bool:
        """Every step of the schedule so far is a recovery step: the robot has only stood.

        ``recovery_from_standing`` answers pushes on a standing robot; a walk pushed and
        come to rest is left as without it (walking pushes keep their answer).
        """
        return self.schedule.n_steps == self._recovery_steps

    def _capture_walk_under_way(self, t: float) -> bool:
        """A capture walk has not landed its closing step by t: no step adjustment.

        Its plan starts from the measured state, so the DCM error the adjustments answer
        is already in it; moving a foothold from the swing foot's position at the
        adjustment's bounded speed would only pull the step short.
        """
        return t < self._capture_walk_end_s

    def _measured_dcm(self) -> np.ndarray:
        """(2,) the estimated DCM ξ = c + ċ / ω (x, y) [m]."""
        estimate = self.estimate
        return estimate.position_m[:2] + estimate.velocity_m_s[:2] / self.walker.omega

    def _dcm_beyond_the_feet(self, t: float) -> bool:
        """Standing, with the estimated DCM beyond what the ankles can hold.

        Standing: no walk under way or ahead, the last one come to rest. What the ankles
        hold: the box around both soles, ``standing_step_margin_m`` inside their edges, in
        the frame of their mean yaw.
        """
        schedule = self.schedule
        if schedule.n_steps:
            if t < schedule.rest_s - 1e-9 or schedule.walk_starts_s[-1] > t:
                return False
        feet = self.walker.footholds[-2:]
        origin, rotation = feet_frame(feet)
        local = (np.vstack([feet[:, :2], self._measured_dcm()]) - origin) @ rotation
        polygon = self.config.polygon
        margin = self.control.standing_step_margin_m
        half = np.array([polygon.sole_length_m, polygon.sole_width_m]) / 2.0 - margin
        lo, hi = local[:2].min(axis=0) - half, local[:2].max(axis=0) + half
        return bool(np.any(local[2] < lo) or np.any(local[2] > hi))

    def _dcm_excess(self) -> np.ndarray | None:
        """(2,) the DCM error beyond ``step_dcm_deadband_m`` per axis [m], or None within it."""
        error = self.dcm_error()
        deadband = self.control.step_dcm_deadband_m
        excess = error - np.clip(error, -deadband, deadband)
        return excess if excess.any() else None

    def dcm_error(self) -> np.ndarray:
        """ξ_estimated - ξ_reference (x, y) at this sample [m] (0 before the first plan)."""
        return self.walker.dcm_error(self.estimate.position_m, self.estimate.velocity_m_s)
