"""The walking controller: what runs on the robot, from sensor readings to joint targets.

Every 0.1 s the pattern generator re-plans, from its own reference state unless the
estimated DCM has strayed further than ``ControlConfig.replan_dcm_threshold_m`` (then
from the estimated CoM, so the footholds can adapt). With ``ControlConfig.step_dcm_gain``
the swing foot's foothold is moved by the DCM error instead, and the plan made around
it. Every 1 ms: interpolate the references, estimate the CoM, stabilise, solve the
whole-body IK.
"""

import dataclasses
import time

import numpy as np

from sim.controller.config import ControlConfig
from sim.planner.generator import PatternGenerator
from sim.planner.lipm import integrate
from sim.planner.plan import Bases, Plan
from sim.planner.steps import LEFT, RIGHT, SupportSchedule, walking_schedule
from sim.robot.model import Robot
from sim.scenario.spec import Scenario
from sim.world.sensors import yaw_of_rotation
from sim.controller.estimator import ComEstimator
from sim.controller.ik import IkTargets, WholeBodyIk
from sim.controller.references import ReferenceInterpolator, WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig, StabiliserOutput


def sole_rotation(yaw: float, roll: float, pitch: float, out: np.ndarray) -> np.ndarray:
    """World-from-sole rotation Rz(yaw) Ry(pitch) Rx(roll), written into ``out``."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    out[:] = (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )
    return out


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
    """The pattern generator, references, estimator, stabiliser and IK of one walk.

    Args:
        robot: the controller's (nominal) model of the robot.
        scenario: the command and parameters.
        bases: Φ for the x, y and yaw jerks.
        dt_s: control period [s].
        stabiliser: feedback gains.
    """

    def __init__(
        self,
        robot: Robot,
        scenario: Scenario,
        bases: Bases,
        dt_s: float,
        stabiliser: StabiliserConfig | None = None,
    ):
        self.robot = robot
        self.scenario = scenario
        self.control: ControlConfig = scenario.control
        self.dt_s = dt_s
        self.config = dataclasses.replace(scenario.config, com_height_m=robot.com_height_m)
        self.schedule = walking_schedule(
            self.config.timing,
            scenario.walking_from_s,
            scenario.walking_until_s,
            self.config.period_s,
            self.config.horizon,
        )
        self.generator = PatternGenerator(self.config, bases, self.schedule)
        self.footholds, self.com_state = initial_state(robot, self.schedule)
        self.yaw_state = np.zeros(3)
        self.interpolator = ReferenceInterpolator(self.schedule, robot.com_height_m, self.footholds)
        polygon = self.config.polygon
        self.stabiliser = Stabiliser(
            stabiliser or StabiliserConfig(),
            dt_s,
            robot.mass_kg,
            robot.com_height_m,
            (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0),
        )
        self.estimator = ComEstimator(robot, dt_s)
        self.ik = WholeBodyIk(robot)
        self.ik.reset(robot.q_half_sitting)
        self.targets = IkTargets()
        self._sole_rotations = np.zeros((2, 3, 3))
        self.plans: list[Plan] = []
        self.replans_from_measured = 0
        self.step_adjustments = 0
        self.ik_us = 0.0
        self.reference: WalkReference = self.interpolator.reference
        self.correction: StabiliserOutput = self.stabiliser.out
        self.com_estimate = np.zeros(3)
        self.com_velocity_estimate = np.zeros(3)
        self._loaded = np.zeros(2, dtype=bool)
        self._corrected = {0, 1}  # footholds already set where the foot really is

    def start(self, left_sole_world: np.ndarray, joints: np.ndarray, quat_wxyz: np.ndarray) -> None:
        """Anchor the estimator on the left foot where the robot stands."""
        self.estimator.reset(LEFT, left_sole_world, joints, quat_wxyz)

    def plan(self, k: int) -> Plan:
        """The MPC solve at sample k (t = k T)."""
        period = self.config.period_s
        if self._dcm_error_norm() > self.control.replan_dcm_threshold_m:
            # re-plan from where the robot is, so the footholds can catch it
            self.com_state[0] = self.com_estimate[:2]
            self.com_state[1] = self.com_velocity_estimate[:2]
            self.replans_from_measured += 1
        self._correct_landed_footholds(k * period)
        velocity_ref = self.scenario.horizon_command(k, self.config.horizon)
        plan = self.generator.solve(k, self.com_state, self.yaw_state, self.footholds, velocity_ref)
        adjusted = self._adjusted_step(k, plan)
        if adjusted is not None:
            plan = self.generator.solve(
                k, self.com_state, self.yaw_state, self.footholds, velocity_ref, adjusted
            )
            self.step_adjustments += 1
        self.plans.append(plan)
        # a copy: landings correct it in place (_correct_landed_footholds), and the plan
        # keeps what was planned
        self.footholds = plan.footholds.copy()
        self.interpolator.on_plan(k * period, plan, self.com_state, self.yaw_state)
        self.com_state = integrate(self.com_state, plan.com_jerk[0], [period])[0]
        self.yaw_state = integrate(self.yaw_state, plan.yaw.jerk[0], [period])[0]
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
        self.estimator.update(joints, quat_wxyz, wrenches[:, 2])
        np.greater(wrenches[:, 2], self.stabiliser.config.contact_force_n, out=self._loaded)
        if self.control.estimation == "ground_truth" and ground_truth is not None:
            self.com_estimate[:] = ground_truth[0]
            self.com_velocity_estimate[:] = ground_truth[1]
        else:
            self.com_estimate[:] = self.estimator.com
            self.com_velocity_estimate[:] = self.estimator.com_velocity
        if phase == 0:
            self.plan(int(k))
        ref = self.interpolator.at(t + self.dt_s)
        correction = self.stabiliser.update(
            ref.com[0, :2],
            ref.com[1, :2],
            ref.zmp,
            self.com_estimate[:2],
            self.com_velocity_estimate[:2],
            ref.sole_pose,
            ref.in_contact,
            wrenches,
            np.full(2, np.nan),
        )
        self._set_targets(ref, correction)
        start = time.perf_counter()
        q = self.ik.solve(self.targets)
        self.ik_us = (time.perf_counter() - start) * 1e6
        return q

    def _correct_landed_footholds(self, t: float) -> None:
        """Put each foothold that has landed (and settled) where its foot really is.

        Feet land a few mm off the plan (4.5 mm further forward per step, measured), and
        the error adds up: without this the plan drifted 76 mm from the real feet in 14 s
        of walking and long walks fell. The estimator's sole poses are in the frame the
        CoM estimate is in, so the references and the estimate stay consistent.
        """
        schedule = self.schedule
        for i in range(2, schedule.n_footholds):
            landed_at = schedule.land_times_s[i]
            if i in self._corrected or landed_at > t - 0.05:
                continue
            side = int(schedule.sides[i])
            if self._loaded[side]:
                x, y, _, yaw = self.estimator.soles[side]
                planned_yaw = self.footholds[i, 2]
                # the measured yaw is in (-pi, pi]; the plan's is continuous over a turn
                yaw = planned_yaw + (yaw - planned_yaw + np.pi) % (2.0 * np.pi) - np.pi
                self.footholds[i] = (x, y, yaw)
                self._corrected.add(i)

    def _set_targets(self, ref: WalkReference, correction: StabiliserOutput) -> None:
        targets = self.targets
        targets.com_m[:] = ref.com[0]
        targets.com_m[:2] += correction.com_offset
        targets.com_vel_m_s[:] = ref.com[1]
        for side, position, twist in (
            (LEFT, targets.left_sole_m, targets.left_sole_twist),
            (RIGHT, targets.right_sole_m, targets.right_sole_twist),
        ):
            position[:] = ref.sole_pose[side, :3]
            position[2] += correction.foot_height[side]
            twist[:3] = ref.sole_velocity[side, :3]
            twist[5] = ref.sole_velocity[side, 3]
            roll, pitch = correction.foot_tilt[side]
            sole_rotation(ref.sole_pose[side, 3], roll, pitch, self._sole_rotations[side])
        targets.left_sole_rotation = self._sole_rotations[LEFT]
        targets.right_sole_rotation = self._sole_rotations[RIGHT]
        targets.torso_yaw_rad = ref.waist_yaw

    def _adjusted_step(self, k: int, plan: Plan) -> tuple[int, np.ndarray] | None:
        """The swing foot's foothold moved by the DCM error, or None (no adjustment).

        Moved by ``step_dcm_gain`` times the error beyond the deadband, from where this
        sample's plan put it, and kept within the foot's reach of where it was heading
        (``self.footholds``, the previous plan). Call before ``self.footholds`` is updated.
        """
        control = self.control
        t = k * self.config.period_s
        swinging = self.schedule.swing_foothold(t)
        if control.step_dcm_gain <= 0.0 or swinging < 0 or not self.plans:
            return None
        error = self._dcm_error()
        deadband = control.step_dcm_deadband_m
        excess = error - np.clip(error, -deadband, deadband)
        if not excess.any():
            return None
        heading = self.footholds[swinging, :2]
        travel_s = self.schedule.land_times_s[swinging] - self.interpolator.swing_config.flat_s - t
        reach = control.step_reach_m_s * max(0.0, float(travel_s))
        target = plan.footholds[swinging, :2] + control.step_dcm_gain * excess
        return swinging, heading + np.clip(target - heading, -reach, reach)

    def _dcm_error(self) -> np.ndarray:
        """ξ_estimated - ξ_reference (x, y) at this sample [m] (0 before the first plan)."""
        if not self.plans:
            return np.zeros(2)
        omega = self.generator.lipm.omega
        xi = self.com_estimate[:2] + self.com_velocity_estimate[:2] / omega
        xi_ref = self.com_state[0] + self.com_state[1] / omega
        return xi - xi_ref

    def _dcm_error_norm(self) -> float:
        """|ξ_estimated - ξ_reference| at this sample [m] (0 before the first plan)."""
        return float(np.linalg.norm(self._dcm_error()))
