"""Talos in MuJoCo: one 1 kHz control tick at a time, with its sensors read as a robot would.

:class:`Physics` loads the packaged ``sim/robot/talos/scene.xml``, takes joint position
targets in Pinocchio's joint order (``Robot.actuated_joint_names``), steps the physics,
and reads the state and the sensors back in world-frame SI units:

- base pose from the free joint (position) and the IMU (orientation), joint state;
- per foot, the ground reaction wrench from the sole force/torque sensor (world frame, about
  the sole frame's origin), the centre of pressure, and whether the foot is in contact;
- the net ZMP on the ground z = 0.

Timing: after a tick, positions (base, CoM, soles) are those at the end of the tick; the force
sensors and the accelerometer hold the wrench of the tick's last physics step (the force that
acted over it), as a real sensor's last sample would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from sim import maths
from sim.errors import BadInput, SimError
from sim.robot.model import SCENE_PATH, Robot, load_robot
from sim.world.terrain import TerrainPiece, compile_scene

SIDES = ("left", "right")
_NO_COP = (math.nan, math.nan, math.nan)  # an unloaded foot's CoP


@dataclass(frozen=True)
class PhysicsConfig:
    """Parameters of the simulation (the model's own live in :mod:`sim.robot.build_mjcf`).

    Attributes:
        scene_path: the MJCF scene to load.
        control_period_s: duration of one control tick (several physics steps if the
            scene's timestep is shorter).
        contact_force_threshold_n: a foot is in contact above this normal ground force.
        fall_base_height_m: the robot has fallen when its base is lower than this
            (half-sitting: 1.02 m).
        fall_tilt_deg: ... or when its base tilts more than this from the vertical.
        terrain: unmodelled ground built into the scene (:mod:`sim.world.terrain`);
            empty: the scene's flat floor.
    """

    scene_path: Path = SCENE_PATH
    control_period_s: float = 0.001
    contact_force_threshold_n: float = 20.0
    fall_base_height_m: float = 0.6
    fall_tilt_deg: float = 45.0
    terrain: tuple[TerrainPiece, ...] = ()


def load_model(
    scene_path: Path = SCENE_PATH, terrain: tuple[TerrainPiece, ...] = ()
) -> mujoco.MjModel:
    """Compile the scene as stock MuJoCo does (its ``meshdir`` points at the packaged meshes).

    With ``terrain``, its ground boxes are built in first (:func:`terrain.compile_scene`).

    Raises:
        SimError: if the scene is missing or does not compile.
    """
    if not scene_path.is_file():
        raise SimError(f"{scene_path} is missing: run `python -m sim.robot.build_mjcf`")
    try:
        if terrain:
            return compile_scene(scene_path, terrain)
        return mujoco.MjModel.from_xml_path(str(scene_path))
    except ValueError as error:
        raise SimError(f"cannot compile {scene_path}: {error}") from error


def _sensor_slice(model: mujoco.MjModel, name: str) -> slice:
    sensor = model.sensor(name)
    return slice(int(sensor.adr[0]), int(sensor.adr[0] + sensor.dim[0]))


class Physics:
    """Talos standing on a floor in MuJoCo, stepped one control tick at a time.

    Arrays returned by the readers are internal buffers, overwritten by the next call:
    copy what you keep.
    """

    def __init__(self, robot: Robot | None = None, config: PhysicsConfig = PhysicsConfig()):
        self.robot = robot if robot is not None else load_robot()
        self.config = config
        self.model = load_model(config.scene_path, config.terrain)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.substeps = round(config.control_period_s / m.opt.timestep)
        if (
            self.substeps < 1
            or abs(self.substeps * m.opt.timestep - config.control_period_s) > 1e-12
        ):
            raise BadInput(
                f"control period {config.control_period_s} s is not a multiple of the "
                f"timestep {m.opt.timestep} s"
            )
        mj_joints = tuple(m.joint(i).name for i in range(1, m.njnt))
        if mj_joints != self.robot.mujoco_actuated_joint_names:
            raise SimError(f"{config.scene_path} does not match the Pinocchio model's joints")
        pin_index = {name: i for i, name in enumerate(self.robot.actuated_joint_names)}
        # ctrl[i] = target[ctrl_from_target[i]]: the actuators drive joints, by name
        self._ctrl_from_target = np.array(
            [pin_index[m.joint(m.actuator_trnid[i, 0]).name] for i in range(m.nu)]
        )
        self._base_body = m.body("base_link").id
        self._sole_sites = np.array([m.site(f"{side}_sole").id for side in SIDES])
        self._sole_weight_n = np.array(
            [m.body_mass[m.site_bodyid[s]] * maths.GRAVITY_M_S2 for s in self._sole_sites]
        )
        self._sole_corners = np.stack([self._box_corners(f"{side}_sole_box") for side in SIDES])
        self._force = [_sensor_slice(m, f"{side}_sole_force") for side in SIDES]
        self._torque = [_sensor_slice(m, f"{side}_sole_torque") for side in SIDES]
        self._imu_quat = _sensor_slice(m, "imu_orientation")
        self._imu_gyro = _sensor_slice(m, "imu_gyro")
        self._imu_accelerometer = _sensor_slice(m, "imu_accelerometer")
        # buffers the readers write into
        self._q = np.zeros(self.robot.model.nq)
        self._v = np.zeros(self.robot.model.nv)
        self._rotation = np.zeros(9)
        self._wrenches = np.zeros((2, 6))
        self._cops = np.zeros((2, 3))
        self._zmp = np.zeros(2)
        self._contact = np.zeros(2, dtype=bool)
        self._corners_world = np.zeros((2, 4, 3))
        # per sole, views of MuJoCo's buffers (fixed for the life of self.data) that the
        # contact readers read at every tick: its rotation, F/T readings, position
        data = self.data
        self._rotated = np.zeros((2, 6))  # the F/T readings in world axes
        self._sole_readings = [
            (
                data.site_xmat[site].reshape(3, 3),
                data.sensordata[self._force[i]],
                data.sensordata[self._torque[i]],
                self._rotated[i, :3],
                self._rotated[i, 3:],
                data.site_xpos[site],
            )
            for i, site in enumerate(self._sole_sites)
        ]
        self._sole_weights_n = self._sole_weight_n.tolist()
        self._sole_xmat = {
            side: data.site_xmat[site] for side, site in zip(SIDES, self._sole_sites, strict=True)
        }
        self._sole_xpos = {
            side: data.site_xpos[site] for side, site in zip(SIDES, self._sole_sites, strict=True)
        }
        # the readers' views of the state, made once (each call would make a new one)
        self._base_position = data.qpos[:3]
        self._base_quaternion = data.sensordata[self._imu_quat]
        self._base_force = data.xfrc_applied[self._base_body, :3]
        self._com = data.subtree_com[self._base_body]
        self._com_velocity = data.subtree_linvel[self._base_body]
        self._tick = 0  # control ticks since reset; the contact readers cache per tick
        self._contact_tick = -1
        self.reset()

    def _box_corners(self, geom_name: str) -> np.ndarray:
        """Bottom corners of a sole box in its sole site's frame (4, 3), counter-clockwise."""
        geom = self.model.geom(geom_name)
        centre, half = geom.pos, geom.size
        signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
        corners = np.zeros((4, 3))
        corners[:, :2] = centre[:2] + signs * half[:2]
        corners[:, 2] = centre[2] - half[2]
        return corners

    # --- driving -------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        """Simulated time since the last reset (s)."""
        return float(self.data.time)

    def reset(self, q: np.ndarray | None = None, v: np.ndarray | None = None) -> None:
        """Restart at rest or from a given state, the joint targets held at ``q``.

        Args:
            q: configuration, Pinocchio order (default: half-sitting on the ground).
            v: velocity, Pinocchio order (default: zero).
        """
        q = self.robot.q_half_sitting if q is None else np.asarray(q, dtype=float)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.robot.mujoco_from_pinocchio_q(q)
        if v is not None:
            self.data.qvel[:] = self.robot.mujoco_from_pinocchio_v(q, v)
        self.set_joint_targets(q[7:])
        mujoco.mj_forward(self.model, self.data)
        self._tick, self._contact_tick = 0, -1

    def set_joint_targets(self, q_joints: np.ndarray) -> None:
        """Joint position targets (rad), in Pinocchio order (``Robot.actuated_joint_names``)."""
        np.take(q_joints, self._ctrl_from_target, out=self.data.ctrl)

    def apply_base_force(self, force_n: np.ndarray) -> None:
        """Push the base at its CoM with a world-frame force (N) until changed (zero stops)."""
        self._base_force[:] = force_n

    def step(self, q_joints: np.ndarray | None = None) -> None:
        """Advance one control tick, optionally setting new joint targets first."""
        if q_joints is not None:
            self.set_joint_targets(q_joints)
        model, data = self.model, self.data
        for _ in range(self.substeps):
            mujoco.mj_step(model, data)
        # bring positions and position sensors (IMU orientation) to the end of the tick
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_sensorPos(model, data)
        self._tick += 1

    # --- state ---------------------------------------------------------------------------

    def q(self) -> np.ndarray:
        """Configuration in Pinocchio order (base quaternion x y z w)."""
        return np.take(self.data.qpos, self.robot.q_pinocchio_from_mujoco, out=self._q)

    def v(self) -> np.ndarray:
        """Velocity in Pinocchio order (base twist in the base frame)."""
        np.take(self.data.qvel, self.robot.v_pinocchio_from_mujoco, out=self._v)
        mujoco.mju_quat2Mat(self._rotation, self.data.qpos[3:7])
        self._v[:3] = self._rotation.reshape(3, 3).T @ self.data.qvel[:3]
        return self._v

    def base_position(self) -> np.ndarray:
        """Base (``base_link``) origin in the world frame (m)."""
        return self._base_position

    def base_quaternion(self) -> np.ndarray:
        """Base orientation from the IMU, world from base, w x y z."""
        return self._base_quaternion

    def base_linear_velocity(self) -> np.ndarray:
        """Base origin velocity in the world frame (m/s)."""
        return self.data.qvel[:3]

    def base_angular_velocity(self) -> np.ndarray:
        """Base angular velocity from the IMU gyro, base frame (rad/s)."""
        return self.data.sensordata[self._imu_gyro]

    def base_acceleration(self) -> np.ndarray:
        """IMU accelerometer, base frame (m/s^2; reads +g upward at rest)."""
        return self.data.sensordata[self._imu_accelerometer]

    def base_tilt_rad(self) -> float:
        """Angle of the base's z axis from the vertical, from the IMU (rad)."""
        return maths.tilt_rad(self.base_quaternion())

    def joint_positions(self) -> np.ndarray:
        """Joint angles (rad), Pinocchio order."""
        return self.q()[7:]

    def joint_velocities(self) -> np.ndarray:
        """Joint velocities (rad/s), Pinocchio order."""
        return self.v()[6:]

    def com_position(self) -> np.ndarray:
        """Whole-body centre of mass in the world frame (m)."""
        return self._com

    def com_velocity(self) -> np.ndarray:
        """Whole-body CoM velocity in the world frame (m/s), as of the tick's last substep."""
        mujoco.mj_comVel(self.model, self.data)
        mujoco.mj_subtreeVel(self.model, self.data)
        return self._com_velocity

    def sole_position(self, side: str) -> np.ndarray:
        """World position of a sole frame (``left`` or ``right``), as Pinocchio's (m)."""
        return self._sole_xpos[side]

    def sole_quaternion(self, side: str, out: np.ndarray) -> np.ndarray:
        """World orientation of a sole frame, w x y z, written into ``out`` (4,)."""
        mujoco.mju_mat2Quat(out, self._sole_xmat[side])
        return out

    # --- contact -------------------------------------------------------------------------

    def _update_contact(self) -> None:
        """Compute the feet's wrenches, CoPs, the ZMP and contacts once per tick."""
        if self._contact_tick == self._tick:
            return
        threshold = self.config.contact_force_threshold_n
        soles = []
        for rotation, force, torque, rotated_force, rotated_torque, position in self._sole_readings:
            # sensors.ground_wrench_world's arithmetic: rotated here, negated and the sole's
            # weight added in floats below
            rotation.dot(force, out=rotated_force)
            rotation.dot(torque, out=rotated_torque)
            soles.append(position.tolist())
        wrenches = [[-entry for entry in row] for row in self._rotated.tolist()]
        for wrench, weight in zip(wrenches, self._sole_weights_n, strict=True):
            wrench[2] += weight
        self._wrenches[:] = wrenches
        # the CoPs (sensors.cop_world), the ZMP and the contacts in floats: a dozen numbers
        cops = []
        for (sx, sy, sz), (_, _, fz, tx, ty, _) in zip(soles, wrenches, strict=True):
            cops.append((sx - ty / fz, sy + tx / fz, sz) if fz >= threshold else _NO_COP)
        self._cops[:] = cops
        self._zmp[:] = maths.zmp_of_wrenches(soles, wrenches, threshold)
        self._contact[:] = (wrenches[0][2] > threshold, wrenches[1][2] > threshold)
        self._contact_tick = self._tick

    def foot_wrenches(self) -> np.ndarray:
        """Ground reaction on each foot from its F/T sensor, (2, 6) left/right.

        Rows are ``[force (N), torque (N m)]`` in the world frame, the torque about the sole
        frame's origin.
        """
        self._update_contact()
        return self._wrenches

    def foot_cops(self) -> np.ndarray:
        """Measured centre of pressure of each foot, world frame (2, 3) (NaN if unloaded)."""
        self._update_contact()
        return self._cops

    def zmp(self) -> np.ndarray:
        """Measured net ZMP on the ground z = 0, world frame (2,) (NaN in the air)."""
        self._update_contact()
        return self._zmp

    def contacts(self) -> np.ndarray:
        """Whether each foot (left, right) pushes on the ground harder than the threshold."""
        self._update_contact()
        return self._contact

    def sole_corners(self) -> np.ndarray:
        """World positions of the sole boxes' bottom corners, (2, 4, 3) left/right."""
        data = self.data
        for i, site in enumerate(self._sole_sites):
            np.matmul(
                self._sole_corners[i],
                data.site_xmat[site].reshape(3, 3).T,
                out=self._corners_world[i],
            )
            self._corners_world[i] += data.site_xpos[site]
        return self._corners_world

    def support_polygon(self) -> np.ndarray:
        """Convex hull of the soles in contact, on the ground (k, 2), counter-clockwise.

        Empty (0, 2) when no foot is in contact.
        """
        in_contact = self.contacts()
        if not in_contact.any():
            return np.zeros((0, 2))
        return maths.convex_hull(self.sole_corners()[in_contact].reshape(-1, 3)[:, :2])

    def has_fallen(self) -> bool:
        """Whether the base is lower or more tilted than the config's fall thresholds."""
        return bool(
            self._base_position[2] < self.config.fall_base_height_m
            or math.degrees(self.base_tilt_rad()) > self.config.fall_tilt_deg
        )
