"""The walking controller: what runs on the robot, from sensor readings to joint targets.

Every 1 ms, through small typed objects: the walker's plan becomes a walk reference
(:class:`WalkReference`), the estimator's CoM (:class:`ComEstimate`) and the foot
wrenches make the stabiliser's corrections (:class:`StabiliserOutput`), and the two
together make the IK's targets (:class:`IkTargets`), which the whole-body IK turns into
joint targets. Every 0.1 s the walker re-plans for the command source's velocity.

The walker plans from its own reference state. A push moves the steps through
:class:`sim.controller.push_steps.PushSteps` (the step adjustment, on by default; step
timing and recovery walks from standing, off by default);
``ControlConfig.replan_dcm_threshold_m`` re-plans from the estimated CoM when the DCM
error is larger (off by default).
"""

import dataclasses
import time

import numpy as np

from sim.controller.config import ControlConfig
from sim.controller.contact import ContactDetector
from sim.controller.estimator import ComEstimate, ComEstimator
from sim.controller.hip_strategy import TrunkRoll
from sim.controller.ik import IkConfig, IkTargets, WholeBodyIk
from sim.controller.ik.native import resolve_backend as resolve_ik_backend
from sim.controller.online_steps import OnlineStepping
from sim.controller.push_steps import PushSteps
from sim.controller.references import ReferenceInterpolator, WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig, StabiliserOutput
from sim.controller.stance_attitude import stance_attitude, stance_offsets
from sim.controller.swing_attitude import pushed_swing_offsets, swing_attitude
from sim.errors import BadInput
from sim.maths import GRAVITY_M_S2, sole_rotation, yaw_of_rotation
from sim.planner.command import CommandSource
from sim.planner.config import GeneratorConfig
from sim.planner.plan import Bases, Plan
from sim.planner.steps import LEFT, RIGHT, SupportSchedule
from sim.planner.walker import Walker
from sim.robot.model import Robot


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
        if self.control.swing_early_height_power != 1.0:
            self.interpolator.swing_config = dataclasses.replace(
                self.interpolator.swing_config,
                early_height_power=self.control.swing_early_height_power,
            )
        self.interpolator.land_anywhere = self.control.landing_on_contact_anywhere
        self.interpolator.land_anywhere_across_m = self.control.landing_on_contact_across_m
        #: the schedule grown from the command as it comes (``stepping = "online"``)
        self.online = OnlineStepping(self.walker) if self.control.stepping == "online" else None
        polygon = config.polygon
        # with the C++ IK, its compiled library runs the stabiliser and the estimator too
        #: the IK's tick that runs: ``cpp`` or ``python`` (``[control] ik_backend`` resolved)
        backend = self.control.ik_backend
        if self.control.hip_roll_max_rad > 0.0:  # the C++ tick keeps the torso upright
            if backend == "cpp":
                raise BadInput("hip_roll_max_rad > 0 needs ik_backend 'python' or 'auto'")
            backend = "python"
        self.ik_backend = resolve_ik_backend(backend)
        compiled = self.ik_backend == "cpp"
        stabiliser_class, estimator_class = Stabiliser, ComEstimator
        if compiled:
            from sim.controller.estimator_native import CompiledComEstimator
            from sim.controller.stabiliser_native import CompiledStabiliser

            stabiliser_class, estimator_class = CompiledStabiliser, CompiledComEstimator
        stabiliser = stabiliser or StabiliserConfig()
        if self.control.hold_edge_cop:
            stabiliser = dataclasses.replace(stabiliser, hold_edge_cop=True)
        self.stabiliser = stabiliser_class(
            stabiliser,
            dt_s,
            robot.mass_kg,
            robot.com_height_m,
            (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0),
        )
        self.estimator = estimator_class(robot, dt_s)
        self.contact = ContactDetector()
        self.ik = WholeBodyIk(robot, IkConfig(backend=self.ik_backend))
        self.ik.reset(robot.q_half_sitting)
        self.targets = IkTargets()
        #: the C++ IK's own target buffer, written instead of ``targets`` (None: Python IK)
        self._flat_targets = self.ik.flat_targets
        self._sole_rotations = np.zeros((2, 3, 3))
        self.replans_from_measured = 0
        self.ik_us = 0.0
        self.reference: WalkReference = self.interpolator.reference
        self.correction: StabiliserOutput = self.stabiliser.out
        self.estimate = ComEstimate()
        #: how a push moves the steps (step adjustment, step timing, recovery walks)
        self.push = PushSteps(
            self.walker, self.interpolator, self.estimate, config, self.control, dt_s
        )
        self.interpolator.landing_load_n = self.control.landing_load_n
        self.interpolator.normal_n = self.push.normal_n  # the feet's forces, set every tick
        #: the hip strategy across the feet (``hip_roll_max_rad``; 0: upright)
        control = self.control
        self.trunk_roll = TrunkRoll(
            control.hip_roll_max_rad,
            control.hip_roll_shift_m,
            control.hip_roll_margin_m,
            control.hip_roll_return_rad_s,
            robot.mass_kg * GRAVITY_M_S2,
            dt_s,
            (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0),
            control.hip_roll_inner_m,
        )
        #: a pushed swing sole held level and at its height in the world (None: off)
        self.attitude = swing_attitude(self.control, dt_s)
        #: a pushed robot's stance sole followed as it tilts (None: off)
        self.stance_attitude = stance_attitude(self.control, dt_s)
        #: this tick's (roll, pitch, height) offsets per side (None: none)
        self._attitude_offsets: list[list[float]] | None = None
        self._loaded = np.zeros(2, dtype=bool)
        self._corrected = {0, 1}  # footholds already set where the foot really is
        #: the command source's velocity at the last MPC sample (v_x, v_y, ω_z)
        self.velocity_command = np.zeros(3)

    @property
    def step_adjustments(self) -> int:
        """Solves whose swing foothold a push moved."""
        return self.push.step_adjustments

    @property
    def retimed_steps(self) -> set[int]:
        """Footholds whose landing time a push moved."""
        return self.push.retimed_steps

    @property
    def recovery_walks(self) -> int:
        """Walks added to recover from pushes while standing."""
        return self.push.recovery_walks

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
        self.push.before_solve(k * period)
        self._correct_landed_footholds(k * period)
        velocity = self.command.velocity_at(k * period)
        self.velocity_command[:] = velocity  # in place: the log reads this buffer
        if self.online is not None:
            target_at = getattr(self.command, "target_at", None)
            target = None if target_at is None else target_at(k * period)
            if self.online.update(k * period, velocity, target):
                self.interpolator.on_new_walk()
        landed = self.interpolator.landed_early()
        if landed is not None:
            # a foot down before its planned land time: its foothold is where it is
            foothold, pose = landed
            plan = walker.solve(velocity, (foothold, pose[:2]))
        else:
            plan = walker.solve(velocity)
            adjusted = self.push.adjusted(k, plan)
            if adjusted is not None:
                plan = walker.solve(velocity, adjusted, self.push.recovery_hull)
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
        self.push.normal_n[:] = wrenches[:, 2]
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
        if self.attitude is not None:
            self._attitude_offsets = pushed_swing_offsets(
                self.attitude, self.interpolator, estimator, ref, correction, self.push.dcm_error()
            )
        if self.stance_attitude is not None:
            self._add_stance_offsets(estimator, correction, touching)
        self._set_targets(ref, correction)
        if self.trunk_roll.max_rad > 0.0:
            self._lean_trunk(ref)
        start = time.perf_counter()
        if self._flat_targets is None:
            q = self.ik.solve(self.targets)
        else:
            q = self.ik.solve_flat(ref.waist_yaw)
        self.ik_us = (time.perf_counter() - start) * 1e6
        return q

    def _add_stance_offsets(self, estimator, correction, touching) -> None:
        """The stance soles' tilt offsets (``stance_attitude_gain``) added to this tick's."""
        stance = stance_offsets(
            self.stance_attitude, self.interpolator, estimator, correction, touching
        )
        if stance is None:
            return
        swing = self._attitude_offsets if self.attitude is not None else None
        if swing is None:
            swing = self._attitude_offsets = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        else:
            swing = self._attitude_offsets = [list(o) for o in swing]
        for side in (0, 1):
            swing[side][0] += stance[side][0]
            swing[side][1] += stance[side][1]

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
        """The IK targets: the walk reference plus the stabiliser's corrections.

        With the C++ IK they go straight into its buffer (:meth:`_set_flat_targets`), and
        :attr:`targets` is not written.
        """
        if self._flat_targets is not None:
            self._set_flat_targets(ref, correction)
            return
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
            roll, pitch = tilts[side]
            if self._attitude_offsets is not None:
                d_roll, d_pitch, d_z = self._attitude_offsets[side]
                roll, pitch, z = roll + d_roll, pitch + d_pitch, z + d_z
            position[:] = (x, y, z + heights[side])
            vx, vy, vz, v_yaw = rates[side]
            twist[:] = (vx, vy, vz, 0.0, 0.0, v_yaw)  # no roll or pitch rate
            if not ref.level and ref.sole_tilt[side].any():  # on ground tilted from the plan's
                roll, pitch = roll + ref.sole_tilt[side, 0], pitch + ref.sole_tilt[side, 1]
            sole_rotation(yaw, roll, pitch, self._sole_rotations[side])
        targets.left_sole_rotation = self._sole_rotations[LEFT]
        targets.right_sole_rotation = self._sole_rotations[RIGHT]
        targets.torso_yaw_rad = ref.waist_yaw

    def _set_flat_targets(self, ref: WalkReference, correction: StabiliserOutput) -> None:
        """:meth:`_set_targets`' numbers into the C++ IK's buffer, in one write.

        The same sums as the IkTargets path; each sole's rotation goes as its yaw, roll and
        pitch (``WholeBodyIk.flat_targets``), made into the matrix in C++.
        """
        (x, y, z), velocity, _ = ref.com.tolist()
        offset_x, offset_y = correction.com_offset.tolist()
        poses, rates = ref.sole_pose.tolist(), ref.sole_velocity.tolist()
        tilts, heights = correction.foot_tilt.tolist(), correction.foot_height.tolist()
        values = [x + offset_x, y + offset_y, z, *velocity]
        angles = []
        for side in (LEFT, RIGHT):
            sx, sy, sz, yaw = poses[side]
            vx, vy, vz, v_yaw = rates[side]
            roll, pitch = tilts[side]
            if self._attitude_offsets is not None:
                d_roll, d_pitch, d_z = self._attitude_offsets[side]
                roll, pitch, sz = roll + d_roll, pitch + d_pitch, sz + d_z
            values += (sx, sy, sz + heights[side], vx, vy, vz, 0.0, 0.0, v_yaw)
            if not ref.level and ref.sole_tilt[side].any():  # on ground tilted from the plan's
                roll, pitch = roll + ref.sole_tilt[side, 0], pitch + ref.sole_tilt[side, 1]
            angles += (yaw, roll, pitch)
        self._flat_targets[:] = values + angles

    def _lean_trunk(self, ref: WalkReference) -> None:
        """The torso's roll target from the hip strategy (``hip_roll_max_rad``)."""
        estimate, omega = self.estimate, self.stabiliser.omega
        dcm = estimate.position_m[:2] + estimate.velocity_m_s[:2] / omega
        lean = self.trunk_roll.update(dcm, ref.sole_pose, ref.in_contact, ref.waist_yaw)
        self.targets.torso_roll_rad = -lean  # leaning left is a negative roll about x
        self.targets.torso_roll_rate_rad_s = -self.trunk_roll.rate_rad_s

    def _dcm_error_norm(self) -> float:
        """|ξ_estimated - ξ_reference| at this sample [m] (0 before the first plan)."""
        return float(np.linalg.norm(self.push.dcm_error()))
