"""CoM estimation from what a real robot measures: encoders, the base IMU, sole F/T sensors.

Leg odometry: the more loaded foot is assumed not to move. Its world position is known
(where it was when it became the stance foot), the base orientation comes from the IMU
and the joint angles from the encoders, so forward kinematics place the base and the
CoM in the world. When the other foot takes more load it becomes the anchor where the
kinematics see it.

The odometry CoM carries the IMU's noise times the lever from the anchor foot to the CoM
(about 0.9 m) at every tick, and the DCM ξ = c + ċ/ω needs the velocity: a finite
difference of that position would carry the noise times 1/dt. So the horizontal CoM is
the state of a Kalman filter on the LIPM, c̈ = ω² (c - p), whose input is the ZMP p that
the sole F/T sensors measure and whose measurement is the odometry CoM (:class:`LipmKalmanFilter`).
The IMU's orientation enters the odometry as it is read: a real IMU's attitude filter
(gyro-aided) would make it smoother than our per-tick white noise, so this is the harder case.
"""

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from sim.maths import GRAVITY_M_S2, zmp_of_wrenches
from sim.robot.model import Robot


@dataclass(frozen=True)
class EstimatorConfig:
    """Estimator parameters.

    Attributes:
        velocity: how the horizontal CoM velocity is estimated: ``lipm_kalman`` (the
            LIPM Kalman filter, position filtered too) or ``low_pass`` (the finite
            difference of the odometry CoM, low-passed at ``velocity_filter_hz``).
        velocity_filter_hz: cut-off of the low-pass on the finite-difference velocity
            [Hz] (``low_pass``, and the vertical axis always).
        odometry_noise_m: standard deviation of the odometry CoM per tick, per axis
            [m]: the IMU's 2 mrad noise times the 0.9 m lever from the sole to the CoM,
            the measurement noise R of the filter.
        lipm_acceleration_density_m2_s3: spectral density q of the white acceleration
            the LIPM leaves unexplained (angular momentum of the swinging limbs, the
            CoM height moving, the ZMP's noise) [m²/s³]: q = 2 σ² τ for a residual of
            σ ≈ 0.6 m/s² correlated over τ ≈ 40 ms. The filter's bandwidth is
            (q/(R dt))^(1/4), about 8 Hz.
        zmp_min_force_n: below this total vertical force the ZMP is not measured and
            the filter predicts without it (no acceleration) [N].
    """

    velocity: str = "lipm_kalman"
    velocity_filter_hz: float = 30.0
    odometry_noise_m: float = 0.002
    lipm_acceleration_density_m2_s3: float = 0.03
    zmp_min_force_n: float = 50.0


@dataclass
class ComEstimate:
    """Where the controller believes the CoM is (world frame).

    Attributes:
        position_m: (3,) CoM position [m].
        velocity_m_s: (3,) CoM velocity [m/s].
    """

    position_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))


class LipmKalmanFilter:
    """Steady-state Kalman filter of the horizontal CoM (x and y) on the LIPM.

    State (c, ċ) per axis; over one tick the ZMP p is held and the LIPM is integrated
    exactly: c̈ = ω² (c - p). The measurement is c. Both axes share the model and the
    noise, so they share the gain, solved once from the Riccati recursion.

    Args:
        omega_1_s: LIPM ω = sqrt(g / h) [1/s].
        dt_s: tick period [s].
        acceleration_density_m2_s3: process noise q, white acceleration [m²/s³].
        position_noise_m: measurement noise, standard deviation per tick [m].
    """

    def __init__(
        self,
        omega_1_s: float,
        dt_s: float,
        acceleration_density_m2_s3: float,
        position_noise_m: float,
    ):
        self.omega = omega_1_s
        ch, sh = np.cosh(omega_1_s * dt_s), np.sinh(omega_1_s * dt_s)
        self._a = np.array([[ch, sh / omega_1_s], [omega_1_s * sh, ch]])
        self._b = np.array([1.0 - ch, -omega_1_s * sh])  # times p
        q = acceleration_density_m2_s3
        process = q * np.array([[dt_s**3 / 3.0, dt_s**2 / 2.0], [dt_s**2 / 2.0, dt_s]])
        self.gain = _steady_state_gain(self._a, process, position_noise_m**2)
        self._a_scalars = self._a.tolist()
        self._b_scalars = self._b.tolist()
        self._gain_scalars = self.gain.tolist()
        self.position = np.zeros(2)
        self.velocity = np.zeros(2)

    def reset(self, position: np.ndarray, velocity: np.ndarray | None = None) -> None:
        """Start at ``position`` [m] (x, y), at ``velocity`` [m/s] (default at rest)."""
        self.position[:] = position
        self.velocity[:] = 0.0 if velocity is None else velocity

    def update(
        self, measured_position: Sequence[float], zmp: Sequence[float] | None
    ) -> tuple[list[float], list[float]]:
        """One tick: predict with the ZMP (None or NaN: unmeasured), correct with c.

        Args:
            measured_position: (2,) the odometry CoM x, y [m], an array or floats.
            zmp: (2,) the measured ZMP x, y [m], an array or floats; None: unmeasured.

        Returns:
            The new position [m] and velocity [m/s] (x, y) as floats (also in
            :attr:`position` and :attr:`velocity`).
        """
        (a11, a12), (a21, a22) = self._a_scalars
        b1, b2 = self._b_scalars
        k1, k2 = self._gain_scalars
        c, v = self.position.tolist(), self.velocity.tolist()  # floats: scalar maths is faster
        measured = _floats(measured_position)
        ps = c if zmp is None else _floats(zmp)
        for axis in (0, 1):
            p = ps[axis] if math.isfinite(ps[axis]) else c[axis]
            c_pred = a11 * c[axis] + a12 * v[axis] + b1 * p
            v_pred = a21 * c[axis] + a22 * v[axis] + b2 * p
            innovation = measured[axis] - c_pred
            c[axis] = c_pred + k1 * innovation
            v[axis] = v_pred + k2 * innovation
        self.position[:] = c
        self.velocity[:] = v
        return c, v


def _floats(values: Sequence[float]) -> list[float]:
    """An array's entries as Python floats (a sequence of floats as it is)."""
    return values.tolist() if isinstance(values, np.ndarray) else values


def _steady_state_gain(a: np.ndarray, process: np.ndarray, measurement_var: float) -> np.ndarray:
    """Kalman gain (2,) of x' = A x + w, y = x[0] + v, iterating the Riccati recursion."""
    covariance = process.copy()
    gain = np.zeros(2)
    for _ in range(100_000):
        predicted = a @ covariance @ a.T + process
        new_gain = predicted[:, 0] / (predicted[0, 0] + measurement_var)
        covariance = predicted - np.outer(new_gain, predicted[0])
        if np.allclose(new_gain, gain, rtol=1e-12, atol=0.0):
            break
        gain = new_gain
    return new_gain


class ComEstimator:
    """Leg-odometry CoM estimate, filtered on the LIPM.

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
        if config.velocity not in ("lipm_kalman", "low_pass"):
            raise ValueError(f"unknown velocity estimate {config.velocity!r}")
        self.config = config
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * config.velocity_filter_hz * dt_s)
        self.lipm = LipmKalmanFilter(
            float(np.sqrt(GRAVITY_M_S2 / robot.com_height_m)),
            dt_s,
            config.lipm_acceleration_density_m2_s3,
            config.odometry_noise_m,
        )
        self._frames = (
            self.model.getFrameId(robot.left_sole_frame),
            self.model.getFrameId(robot.right_sole_frame),
        )
        self._q = robot.q_half_sitting.copy()
        self._q[:3] = 0.0
        self.anchor_side = 0
        self._anchor_world = (0.0, 0.0, 0.0)  # floats: the odometry's maths are on 3-vectors
        self.odometry_com = np.zeros(3)  # unfiltered
        self.com = np.zeros(3)
        self.com_velocity = np.zeros(3)
        self.zmp = np.zeros(2)  # measured, in the odometry's world frame (NaN: unloaded)
        self.soles = np.zeros((2, 4))  # left/right sole x, y, z, yaw in the world
        # left/right sole roll, pitch in the world [rad] (R = Rz(yaw) Ry(pitch) Rx(roll))
        self.sole_tilts = np.zeros((2, 2))
        self._started = False

    def reset(
        self, anchor_side: int, anchor_world: np.ndarray, joints: np.ndarray, quat_wxyz: np.ndarray
    ) -> None:
        """Start at rest with foot ``anchor_side`` (0 left, 1 right) at ``anchor_world``."""
        self.anchor_side = anchor_side
        self._anchor_world = tuple(np.asarray(anchor_world, dtype=float).tolist())
        self._started = False
        wrenches = np.zeros((2, 6))
        wrenches[anchor_side, 2] = 1.0
        self.update(joints, quat_wxyz, wrenches)

    def _python_kinematics(self) -> list[float]:
        """The measured configuration's soles and CoM, base at the origin, by Pinocchio.

        Returns:
            15 floats: the left and right sole origins (x, y, z), the left and right soles'
            yaw, roll and pitch (R = Rz(yaw) Ry(pitch) Rx(roll)), the CoM (x, y, z).
        """
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, self._q)
        values: list[float] = []
        rotations = []
        for frame in self._frames:
            placement = pin.updateFramePlacement(model, data, frame)
            values += placement.translation.tolist()
            rotations.append(placement.rotation)
        for rotation in rotations:
            (r00, _, _), (r10, _, _), (r20, r21, r22) = rotation.tolist()
            values += (
                math.atan2(r10, r00),
                math.atan2(r21, r22),
                -math.asin(max(-1.0, min(1.0, r20))),
            )
        # the CoM of the kinematics above (the q overload would run them again)
        values += pin.centerOfMass(model, data, pin.KinematicLevel.POSITION, False).tolist()
        return values

    def update(self, joints: np.ndarray, quat_wxyz: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
        """One tick: returns the CoM estimate (world, m).

        Args:
            joints: encoder angles, Pinocchio order [rad].
            quat_wxyz: base orientation from the IMU.
            wrenches: (2, 6) ground wrench per foot (left, right) from the F/T sensors,
                world frame, about the sole origins [N, N·m].
        """
        q = self._q
        q[3:6] = quat_wxyz[1:]  # q[:3] stays 0: the odometry places the base
        q[6] = quat_wxyz[0]
        q[7:] = joints
        kinematics = self._python_kinematics()
        feet = (kinematics[0:3], kinematics[3:6])
        l_yaw, l_roll, l_pitch, r_yaw, r_roll, r_pitch, cx, cy, cz = kinematics[6:]
        forces = wrenches.tolist()  # floats: the ZMP below is a dozen numbers
        force_left, force_right = forces[0][2], forces[1][2]
        stance = 1 if force_right > force_left else 0  # the more loaded foot (left on a tie)
        anchor_force = force_left if self.anchor_side == 0 else force_right
        if stance != self.anchor_side and max(force_left, force_right) > 1.2 * anchor_force:
            # the new stance foot's world position, seen from the old anchor
            self._anchor_world = tuple(
                a - old + new
                for a, old, new in zip(
                    self._anchor_world, feet[self.anchor_side], feet[stance], strict=True
                )
            )
            self.anchor_side = stance
        anchor_foot = feet[self.anchor_side]
        bx, by, bz = (a - f for a, f in zip(self._anchor_world, anchor_foot, strict=True))
        (lx, ly, lz), (rx, ry, rz) = feet
        soles = [(lx + bx, ly + by, lz + bz, l_yaw), (rx + bx, ry + by, rz + bz, r_yaw)]
        self.soles[:] = soles
        self.sole_tilts[:] = ((l_roll, l_pitch), (r_roll, r_pitch))
        x, y, z = cx + bx, cy + by, cz + bz
        zmp = zmp_of_wrenches([sole[:3] for sole in soles], forces, self.config.zmp_min_force_n)
        self.zmp[:] = zmp
        if not self._started:
            velocity = [0.0, 0.0, 0.0]
            self.lipm.reset((x, y))
        else:  # the finite difference, low-passed
            alpha, dt = self._alpha, self.dt_s
            velocity = [
                v + alpha * ((p - p0) / dt - v)
                for v, p, p0 in zip(
                    self.com_velocity.tolist(), (x, y, z), self.odometry_com.tolist(), strict=True
                )
            ]
        self.odometry_com[:] = (x, y, z)
        if self.config.velocity == "lipm_kalman":
            if self._started:
                (x, y), velocity[:2] = self.lipm.update((x, y), zmp)
            else:
                velocity[:2] = self.lipm.velocity.tolist()
        self.com[:] = (x, y, z)
        self.com_velocity[:] = velocity
        self._started = True
        return self.com
