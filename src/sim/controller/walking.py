"""The walking controller: what runs on the robot, from sensor readings to joint targets.

Every 1 ms, through small typed objects: the walker's plan becomes a walk reference
(:class:`WalkReference`), the estimator's CoM (:class:`ComEstimate`) and the foot
wrenches make the stabiliser's corrections (:class:`StabiliserOutput`), and the two
together make the IK's targets (:class:`IkTargets`), which the whole-body IK turns into
joint targets. Every 0.1 s the walker re-plans for the command source's velocity.

The walker plans from its own reference state. Two ways let a push move the feet:
``ControlConfig.step_dcm_gain`` moves the swing foot's foothold by the DCM error and
plans around it (on by default); ``ControlConfig.replan_dcm_threshold_m`` re-plans from
the estimated CoM when the DCM error is larger (off by default). With
``ControlConfig.step_timing`` (off by default) the swing foot's touchdown time is decided
with its foothold (controller/step_timing.py) and the schedule re-planned around it, and a
robot pushed while standing takes recovery steps (a walk added to the schedule); with
``ControlConfig.recovery_capture`` those are capture steps, planned from the measured CoM
(controller/recovery.py picks the foot).
"""

import dataclasses
import time
from dataclasses import replace

import numpy as np

from sim.controller.config import ControlConfig
from sim.controller.contact import ContactDetector
from sim.controller.estimator import ComEstimate, ComEstimator
from sim.controller.ik import IkTargets, WholeBodyIk
from sim.controller.online_steps import OnlineStepping
from sim.controller.recovery import choose_swing_side
from sim.controller.references import ReferenceInterpolator, WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig, StabiliserOutput
from sim.controller.step_timing import TimingLimits, decide_landing
from sim.maths import sole_rotation, yaw_of_rotation
from sim.planner.command import CommandSource
from sim.planner.config import GeneratorConfig
from sim.planner.constraints import FootHull
from sim.planner.plan import Bases, Plan
from sim.planner.steps import LEFT, RIGHT, SupportSchedule
from sim.planner.walker import Walker
from sim.robot.model import Robot

#: a landing is moved only by at least this much, so noise in the DCM error does not
#: jitter the timing of a step it barely changes [s]
_RETIME_MIN_S = 0.02


def initial_state(robot: Robot, schedule: SupportSchedule) -> tuple[np.ndarray, np.ndarray]:
    """Footholds (x, y, yaw) from the soles at half-sitting, and the CoM there at rest."""
    q = robot.q_half_sitting
    left, right = robot.sole_placements(q)
    feet = {LEFT: left, RIGHT: right}
    footholds = np.zeros((schedule.n_footholds, 3))
    for i, side in enumerate(schedule.sides):
        placement = feet[int(side)]
        rotation = placement.rotation
        footholds[i] = (
            placement.translation[0],
            placement.translation[1],
            yaw_of_rotation(rotation),
        )
    com_state = np.zeros((3, 2))
    com_state[0] = robot.com(q)[:2]
    return footholds, com_state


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


class WalkingController:
    """The walker, references, estimator, stabiliser and IK of one walk.

    Args:
        robot: the controller's (nominal) model of the robot.
        config: the pattern generator's parameters (its CoM height is the robot's).
        schedule: the support sequence of the walk.
        bases: Φ for the x, y and yaw jerks.
        command: where the velocity command comes from.
        dt_s: control period [s].
        control: how the loop closes on the planner (step adjustment, re-planning).
        stabiliser: feedback gains.
    """

    def __init__(
        self,
        robot: Robot,
        config: GeneratorConfig,
        schedule: SupportSchedule,
        bases: Bases,
        command: CommandSource,
        dt_s: float,
        control: ControlConfig | None = None,
        stabiliser: StabiliserConfig | None = None,
    ):
        self.robot = robot
        self.config = config
        self.schedule = schedule
        self.command = command
        self.control = control or ControlConfig()
        self.dt_s = dt_s
        footholds, com_state = initial_state(robot, schedule)
        self.walker = Walker(config, bases, schedule, footholds, com_state)
        self.interpolator = ReferenceInterpolator(self.walker)
        #: the schedule grown from the command as it comes (``stepping = "online"``)
        self.online = OnlineStepping(self.walker) if self.control.stepping == "online" else None
        polygon = config.polygon
        self.stabiliser = Stabiliser(
            stabiliser or StabiliserConfig(),
            dt_s,
            robot.mass_kg,
            robot.com_height_m,
            (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0),
        )
        self.estimator = ComEstimator(robot, dt_s)
        self.contact = ContactDetector()
        self.ik = WholeBodyIk(robot)
        self.ik.reset(robot.q_half_sitting)
        self.targets = IkTargets()
        self._sole_rotations = np.zeros((2, 3, 3))
        self.replans_from_measured = 0
        self.step_adjustments = 0
        self.retimed_steps: set[int] = set()  # footholds whose landing time was adapted
        self.recovery_walks = 0  # walks added to recover from pushes while standing
        self._capture_walk_end_s = -1.0  # a capture walk's closing landing [s]
        self._normal_n = np.zeros(2)  # the feet's vertical forces at the last tick [N]
        self._timing_limits = TimingLimits(
            min_single_support_s=self.control.min_single_support_s,
            max_single_support_s=self.control.max_single_support_s,
            swing_speed_m_s=self.control.swing_speed_m_s,
            swing_forward_speed_m_s=self.control.swing_forward_speed_m_s,
            timing_cost_m_s=self.control.timing_cost_m_s,
        )
        #: where an adjusted step may land (None: the planner's hull)
        self._recovery_hull = recovery_hull(config.hull, self.control)
        self.ik_us = 0.0
        self.reference: WalkReference = self.interpolator.reference
        self.correction: StabiliserOutput = self.stabiliser.out
        self.estimate = ComEstimate()
        self._loaded = np.zeros(2, dtype=bool)
        self._corrected = {0, 1}  # footholds already set where the foot really is
        #: the command source's velocity at the last MPC sample (v_x, v_y, ω_z)
        self.velocity_command = np.zeros(3)

    @property
    def plans(self) -> list[Plan]:
        """Every plan followed, in order."""
        return self.walker.plans

    @property
    def footholds(self) -> np.ndarray:
        """(n_footholds, 3) the footholds as planned, landed ones where the feet landed."""
        return self.walker.footholds

    def start(self, left_sole_world: np.ndarray, joints: np.ndarray, quat_wxyz: np.ndarray) -> None:
        """Anchor the estimator on the left foot where the robot stands."""
        self.estimator.reset(LEFT, left_sole_world, joints, quat_wxyz)

    def plan(self, k: int) -> Plan:
        """The MPC solve at sample k (t = k T)."""
        period = self.config.period_s
        walker = self.walker
        estimate = self.estimate
        if self._dcm_error_norm() > self.control.replan_dcm_threshold_m:
            # re-plan from where the robot is, so the footholds can catch it
            walker.restart_com(estimate.position_m[:2], estimate.velocity_m_s[:2])
            self.replans_from_measured += 1
        if self.control.step_timing and self._dcm_beyond_the_feet(k * period):
            if self.control.recovery_capture:
                self._start_capture_walk(k * period)
            else:
                # pushed while standing: recovery steps; the step adjustment places them
                walker.append_walk(k * period, self.control.recovery_steps, period)
                self.interpolator.on_new_walk()
            self.recovery_walks += 1
        if self._capture_walk_end_s >= 0.0 and not self._capture_walk_under_way(k * period):
            walker.use_hull(self.config.hull)  # the capture walk has closed
            self._capture_walk_end_s = -1.0
        self._correct_landed_footholds(k * period)
        velocity = self.command.velocity_at(k * period)
        self.velocity_command[:] = velocity  # in place: the log reads this buffer
        if self.online is not None and self.online.update(k * period, velocity):
            self.interpolator.on_new_walk()
        landed = self.interpolator.landed_early()
        if landed is not None:
            # a foot down before its planned land time: its foothold is where it is
            foothold, pose = landed
            plan = walker.solve(velocity, (foothold, pose[:2]))
        else:
            plan = walker.solve(velocity)
            if self._capture_walk_under_way(k * period):
                adjusted = None  # the plan from the measured CoM places the steps
            elif self.control.step_timing:
                adjusted = self._timed_step(k, plan)
            else:
                adjusted = self._adjusted_step(k, plan)
            if adjusted is not None:
                plan = walker.solve(velocity, adjusted, self._recovery_hull)
                self.step_adjustments += 1
        walker.commit(plan)
        if landed is not None:
            walker.set_foothold(foothold, *pose)  # the hold is x, y only: the yaw too
        self.interpolator.on_plan(k * period)
        return plan

    def tick(
        self,
        t: float,
        joints: np.ndarray,
        quat_wxyz: np.ndarray,
        wrenches: np.ndarray,
        ground_truth: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """One 1 ms tick from the sensor readings to the joint targets.

        Args:
            t: time at the start of the tick [s].
            joints: encoder angles, Pinocchio order [rad].
            quat_wxyz: base orientation from the IMU.
            wrenches: (2, 6) ground wrench per foot from the F/T sensors (world frame).
            ground_truth: (CoM, CoM velocity) from the simulator, used instead of the
                estimate when ``ControlConfig.estimation`` is ``ground_truth``.

        Returns:
            The full configuration q the IK reached (joint targets: ``q[7:]``).
        """
        period = self.config.period_s
        k, phase = divmod(round(t / self.dt_s), round(period / self.dt_s))
        self.estimator.update(joints, quat_wxyz, wrenches)
        np.greater(wrenches[:, 2], self.stabiliser.config.contact_force_n, out=self._loaded)
        self._normal_n[:] = wrenches[:, 2]
        estimate = self.estimate
        if self.control.estimation == "ground_truth" and ground_truth is not None:
            estimate.position_m[:] = ground_truth[0]
            estimate.velocity_m_s[:] = ground_truth[1]
        else:
            estimate.position_m[:] = self.estimator.com
            estimate.velocity_m_s[:] = self.estimator.com_velocity
        if phase == 0:
            self.plan(int(k))
        touching = self.contact.update(wrenches[:, 2])
        estimator = self.estimator
        ref = self.interpolator.at(t + self.dt_s, touching, estimator.soles, estimator.sole_tilts)
        correction = self.stabiliser.update(ref, estimate, wrenches)
        self._set_targets(ref, correction)
        start = time.perf_counter()
        q = self.ik.solve(self.targets)
        self.ik_us = (time.perf_counter() - start) * 1e6
        return q

    def _correct_landed_footholds(self, t: float) -> None:
        """Put each foothold that has landed (and settled) where its foot really is.

        Feet land a few mm off the plan, and the error adds up over a walk: the plan
        drifts from the real feet. The estimator's sole poses are in the frame the CoM
        estimate is in, so the references and the estimate stay consistent. The plan's
        foothold moves at once; the stance foot's reference the IK tracks follows it only
        in single support and at a bounded rate (:class:`ReferenceInterpolator`), so the
        move never slides a foot held by friction in double support.
        """
        schedule = self.schedule
        footholds = self.walker.footholds
        for i in range(2, schedule.n_footholds):
            landed_at = schedule.land_times_s[i]
            if i in self._corrected or landed_at > t - 0.05:
                continue
            side = int(schedule.sides[i])
            if self._loaded[side]:
                x, y, _, yaw = self.estimator.soles[side]
                planned_yaw = footholds[i, 2]
                # the measured yaw is in (-pi, pi]; the plan's is continuous over a turn
                yaw = planned_yaw + (yaw - planned_yaw + np.pi) % (2.0 * np.pi) - np.pi
                self.walker.set_foothold(i, x, y, yaw)
                self._corrected.add(i)

    def _set_targets(self, ref: WalkReference, correction: StabiliserOutput) -> None:
        """The IK targets: the walk reference plus the stabiliser's corrections."""
        # floats: a few dozen numbers, fewer NumPy calls
        targets = self.targets
        (x, y, z), velocity, _ = ref.com.tolist()
        offset_x, offset_y = correction.com_offset.tolist()
        targets.com_m[:] = (x + offset_x, y + offset_y, z)
        targets.com_vel_m_s[:] = velocity
        poses, rates = ref.sole_pose.tolist(), ref.sole_velocity.tolist()
        tilts, heights = correction.foot_tilt.tolist(), correction.foot_height.tolist()
        for side, position, twist in (
            (LEFT, targets.left_sole_m, targets.left_sole_twist),
            (RIGHT, targets.right_sole_m, targets.right_sole_twist),
        ):
            x, y, z, yaw = poses[side]
            position[:] = (x, y, z + heights[side])
            vx, vy, vz, v_yaw = rates[side]
            twist[:] = (vx, vy, vz, 0.0, 0.0, v_yaw)  # no roll or pitch rate
            roll, pitch = tilts[side]
            if not ref.level and ref.sole_tilt[side].any():  # on ground tilted from the plan's
                roll, pitch = roll + ref.sole_tilt[side, 0], pitch + ref.sole_tilt[side, 1]
            sole_rotation(yaw, roll, pitch, self._sole_rotations[side])
        targets.left_sole_rotation = self._sole_rotations[LEFT]
        targets.right_sole_rotation = self._sole_rotations[RIGHT]
        targets.torso_yaw_rad = ref.waist_yaw

    def _adjusted_step(self, k: int, plan: Plan) -> tuple[int, np.ndarray] | None:
        """The swing foot's foothold moved by the DCM error, or None (no adjustment).

        Moved by ``step_dcm_gain`` times the error beyond the deadband, from where this
        sample's plan put it, and kept within the foot's reach of where it was heading
        (the walker's footholds, from the previous plan). Call before committing ``plan``.
        """
        control = self.control
        t = k * self.config.period_s
        swinging = self.schedule.swing_foothold(t)
        if control.step_dcm_gain <= 0.0 or swinging < 0 or not self.plans:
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
        if swinging < 0 or not self.plans or swing is None or swing.touchdown_s is not None:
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
            self._recovery_hull or self.config.hull,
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
        side = choose_swing_side(self._measured_dcm(), feet, self._normal_n, half_width)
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
        hull, scale = self.config.hull, control.recovery_reach_scale
        walker.use_hull(
            dataclasses.replace(
                hull,
                forward_max_m=scale * hull.forward_max_m,
                forward_min_m=scale * hull.forward_min_m,
            )
        )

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
            rest_s = schedule.walk_ends_s[-1] + self.config.timing.final_transfer_s
            if t < rest_s - 1e-9 or schedule.walk_starts_s[-1] > t:
                return False
        feet = self.walker.footholds[-2:]
        yaw = 0.5 * (feet[0, 2] + feet[1, 2])
        c, s = np.cos(yaw), np.sin(yaw)
        rotation = np.array([[c, -s], [s, c]])
        estimate = self.estimate
        xi = estimate.position_m[:2] + estimate.velocity_m_s[:2] / self.walker.omega
        local = (np.vstack([feet[:, :2], xi]) - feet[:, :2].mean(axis=0)) @ rotation
        polygon = self.config.polygon
        margin = self.control.standing_step_margin_m
        half = np.array([polygon.sole_length_m, polygon.sole_width_m]) / 2.0 - margin
        lo, hi = local[:2].min(axis=0) - half, local[:2].max(axis=0) + half
        return bool(np.any(local[2] < lo) or np.any(local[2] > hi))

    def _dcm_excess(self) -> np.ndarray | None:
        """(2,) the DCM error beyond ``step_dcm_deadband_m`` per axis [m], or None within it."""
        error = self._dcm_error()
        deadband = self.control.step_dcm_deadband_m
        excess = error - np.clip(error, -deadband, deadband)
        return excess if excess.any() else None

    def _dcm_error(self) -> np.ndarray:
        """ξ_estimated - ξ_reference (x, y) at this sample [m] (0 before the first plan)."""
        return self.walker.dcm_error(self.estimate.position_m, self.estimate.velocity_m_s)

    def _dcm_error_norm(self) -> float:
        """|ξ_estimated - ξ_reference| at this sample [m] (0 before the first plan)."""
        return float(np.linalg.norm(self._dcm_error()))
