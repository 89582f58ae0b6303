"""What the whole-body IK is asked for (``IkTargets``) and how (``IkConfig``)."""

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class IkConfig:
    """Gains, weights and limits of the whole-body IK.

    A task's gain K [1/s] sets how fast its error decays (e-folding time 1 / K); its weight
    says how much it counts against the others, in cost per squared task velocity. Feet
    weigh most (they must not slide), then the CoM, the torso, and the posture, which only
    settles the redundancy.

    Attributes:
        dt_s: tick period, the integration step of the reference robot.
        com_gain: CoM task gain [1/s].
        sole_gain: gain of both sole tasks, position and orientation [1/s].
        torso_gain: torso orientation gain [1/s].
        posture_gain: gain toward half-sitting [1/s].
        com_weight: CoM task weight [1 / (m/s)^2].
        sole_position_weight: sole position weight [1 / (m/s)^2].
        sole_orientation_weight: sole orientation weight [1 / (rad/s)^2].
        torso_weight: torso orientation weight [1 / (rad/s)^2].
        posture_weight: posture weight per joint [1 / (rad/s)^2].
        damping: Levenberg-Marquardt damping on every DoF [1 / (unit/s)^2].
        com_max_error_m: the CoM error fed back is clipped to this norm, so an unreachable
            CoM target cannot drag the feet.
        velocity_limit_scale: fraction of the model's joint velocity limits allowed.
        qp_eps_abs: proxsuite's absolute tolerance, for the ticks where a bound is active.
        torso_frame: the frame whose orientation the torso task sets (roll and pitch 0, yaw
            from the targets); ``base_link`` is the waist, where the IMU is.
        joint_prefixes: joints whose names start with one of these are optimised; the
            others are locked at half-sitting.
        backend: ``"python"`` (NumPy and Pinocchio's Python bindings) or ``"cpp"`` (the
            same tick in C++, :mod:`sim.controller.ik.native`; default tasks only).
    """

    dt_s: float = 0.001
    com_gain: float = 200.0
    sole_gain: float = 200.0
    torso_gain: float = 100.0
    posture_gain: float = 10.0
    com_weight: float = 10.0
    sole_position_weight: float = 1000.0
    sole_orientation_weight: float = 100.0
    torso_weight: float = 1.0
    posture_weight: float = 1e-3
    damping: float = 1e-6
    com_max_error_m: float = 0.05
    velocity_limit_scale: float = 1.0
    qp_eps_abs: float = 1e-9
    torso_frame: str = "base_link"
    joint_prefixes: tuple[str, ...] = ("leg_", "torso_")
    backend: str = "python"


def _zeros3() -> np.ndarray:
    return np.zeros(3)


def _zeros6() -> np.ndarray:
    return np.zeros(6)


@dataclass
class IkTargets:
    """What the IK tracks at one tick (world frame, SI units). Update the arrays in place.

    A sole's orientation is ``Rz(yaw)`` (flat on the ground) unless its ``*_rotation`` is
    set: then that world-from-sole rotation is used as is (e.g. tilted by the stabiliser's
    ankle damping) and the yaw is ignored.

    Attributes:
        com_m: CoM position [m].
        com_vel_m_s: CoM feedforward velocity [m/s].
        left_sole_m: left sole frame origin [m].
        left_sole_yaw_rad: left sole yaw [rad].
        left_sole_rotation: optional (3, 3) left sole orientation, overrides the yaw.
        left_sole_twist: left sole feedforward velocity, linear [m/s] then angular
            [rad/s], world axes, at the sole frame's origin.
        right_sole_m: right sole frame origin [m].
        right_sole_yaw_rad: right sole yaw [rad].
        right_sole_rotation: optional (3, 3) right sole orientation, overrides the yaw.
        right_sole_twist: right sole feedforward velocity, as ``left_sole_twist``.
        torso_yaw_rad: torso (waist) yaw [rad]; its pitch is 0.
        torso_yaw_rate_rad_s: torso feedforward yaw rate [rad/s].
        torso_roll_rad: torso roll about its heading's x axis, after the yaw [rad]
            (0 but for the hip strategy, :mod:`sim.controller.hip_strategy`).
        torso_roll_rate_rad_s: its feedforward rate [rad/s].
    """

    com_m: np.ndarray = field(default_factory=_zeros3)
    com_vel_m_s: np.ndarray = field(default_factory=_zeros3)
    left_sole_m: np.ndarray = field(default_factory=_zeros3)
    left_sole_yaw_rad: float = 0.0
    left_sole_rotation: np.ndarray | None = None
    left_sole_twist: np.ndarray = field(default_factory=_zeros6)
    right_sole_m: np.ndarray = field(default_factory=_zeros3)
    right_sole_yaw_rad: float = 0.0
    right_sole_rotation: np.ndarray | None = None
    right_sole_twist: np.ndarray = field(default_factory=_zeros6)
    torso_yaw_rad: float = 0.0
    torso_yaw_rate_rad_s: float = 0.0
    torso_roll_rad: float = 0.0
    torso_roll_rate_rad_s: float = 0.0
