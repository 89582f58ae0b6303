"""CoM estimation from what a real robot measures: encoders, the base IMU, sole forces.

Leg odometry: the more loaded foot is assumed not to move. Its world position is known
(where it was when it became the stance foot), the base orientation comes from the IMU
and the joint angles from the encoders, so forward kinematics place the base and the
CoM in the world. When the other foot takes more load it becomes the anchor where the
kinematics see it. The CoM velocity is the filtered finite difference of the estimate.
"""

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from sim.maths import yaw_of_rotation
from sim.robot.model import Robot


@dataclass(frozen=True)
class EstimatorConfig:
    """Estimator parameters.

    Attributes:
        velocity_filter_hz: cut-off of the low-pass on the CoM velocity [Hz].
    """

    velocity_filter_hz: float = 30.0


@dataclass
class ComEstimate:
    """Where the controller believes the CoM is (world frame).

    Attributes:
        position_m: (3,) CoM position [m].
        velocity_m_s: (3,) CoM velocity [m/s].
    """

    position_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))


class ComEstimator:
    """Leg-odometry CoM estimate.

    Args:
        robot: the Pinocchio model.
        dt_s: tick period [s].
        config: filter settings.
    """

    def __init__(self, robot: Robot, dt_s: float, config: EstimatorConfig | None = None):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.dt_s = dt_s
        config = config or EstimatorConfig()
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * config.velocity_filter_hz * dt_s)
        self._frames = (
            self.model.getFrameId(robot.left_sole_frame),
            self.model.getFrameId(robot.right_sole_frame),
        )
        self._q = robot.q_half_sitting.copy()
        self.anchor_side = 0
        self._anchor_world = np.zeros(3)
        self.com = np.zeros(3)
        self.com_velocity = np.zeros(3)
        self.soles = np.zeros((2, 4))  # left/right sole x, y, z, yaw in the world
        self._started = False

    def reset(
        self, anchor_side: int, anchor_world: np.ndarray, joints: np.ndarray, quat_wxyz: np.ndarray
    ) -> None:
        """Start with foot ``anchor_side`` (0 left, 1 right) at ``anchor_world``."""
        self.anchor_side = anchor_side
        self._anchor_world[:] = anchor_world
        self._started = False
        self.update(
            joints, quat_wxyz, np.array([1.0, 1.0]) if anchor_side == 0 else np.array([0.0, 1.0])
        )

    def update(
        self, joints: np.ndarray, quat_wxyz: np.ndarray, foot_force_z: np.ndarray
    ) -> np.ndarray:
        """One tick: returns the CoM estimate (world, m).

        Args:
            joints: encoder angles, Pinocchio order [rad].
            quat_wxyz: base orientation from the IMU.
            foot_force_z: vertical ground reaction per foot (left, right) [N].
        """
        q = self._q
        q[:3] = 0.0
        q[3:6] = quat_wxyz[1:]
        q[6] = quat_wxyz[0]
        q[7:] = joints
        pin.forwardKinematics(self.model, self.data, q)
        feet = [
            pin.updateFramePlacement(self.model, self.data, f).translation for f in self._frames
        ]
        stance = int(np.argmax(foot_force_z))
        if (
            stance != self.anchor_side
            and foot_force_z[stance] > 1.2 * foot_force_z[self.anchor_side]
        ):
            # the new stance foot's world position, seen from the old anchor
            self._anchor_world = self._anchor_world - feet[self.anchor_side] + feet[stance]
            self.anchor_side = stance
        base = self._anchor_world - feet[self.anchor_side]
        for side, frame in enumerate(self._frames):
            rotation = self.data.oMf[frame].rotation
            self.soles[side, :3] = feet[side] + base
            self.soles[side, 3] = yaw_of_rotation(rotation)
        com = pin.centerOfMass(self.model, self.data, q, False) + base
        if self._started:
            raw_velocity = (com - self.com) / self.dt_s
            self.com_velocity += self._alpha * (raw_velocity - self.com_velocity)
        self.com[:] = com
        self._started = True
        return self.com
