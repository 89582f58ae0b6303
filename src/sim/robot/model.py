"""The Pinocchio model of PAL Talos, and how its configurations map to MuJoCo's.

Talos comes from example-robot-data (``talos_data/robots/talos_reduced.urdf``). Pinocchio
loads it with a free-flyer root joint; MuJoCo loads the MJCF generated from the same URDF by
:mod:`sim.robot.build_mjcf` and shipped in the package (``sim/robot/talos/``). Both models
hold the same 32 revolute joints, in different orders, and write the base differently:

- Pinocchio ``q = [p (3), quat x y z w (4), joints]``,
  ``v = [linear velocity in the base frame (3), angular velocity in the base frame (3), joints]``.
- MuJoCo ``qpos = [p (3), quat w x y z (4), joints]``,
  ``qvel = [linear velocity in the world frame (3), angular velocity in the base frame (3),
  joints]``.

The joint orders are matched by name; the quaternion reorder is folded into the same index
arrays, so a configuration converts with a single ``np.take``.
"""

from __future__ import annotations

import functools
import importlib.metadata
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import numpy as np
import pinocchio as pin

from sim.errors import SimError

#: Where example-robot-data installs its files, relative to the distribution's root.
_SHARE_RELATIVE = Path("cmeel.prefix") / "share" / "example-robot-data"
_URDF_RELATIVE = Path("robots") / "talos_data" / "robots" / "talos_reduced.urdf"
_SRDF_RELATIVE = Path("robots") / "talos_data" / "srdf" / "talos.srdf"
_URDF_MESHES_RELATIVE = Path("robots") / "talos_data" / "meshes"

#: The packaged MuJoCo files of Talos (installed as files with the package): ``talos.xml``,
#: ``scene.xml`` and the ``meshes/`` they use.
ROBOT_DIR = Path(str(files("sim.robot").joinpath("talos")))
#: The generated MuJoCo robot, whose joint order defines MuJoCo's order.
MJCF_PATH = ROBOT_DIR / "talos.xml"
#: The robot on a floor, with the physics options: what the simulation loads.
SCENE_PATH = ROBOT_DIR / "scene.xml"
#: The packaged meshes (the MJCF's ``meshdir``), copied from example-robot-data.
MESH_DIR = ROBOT_DIR / "meshes"

LEFT_SOLE_FRAME = "left_sole_link"
RIGHT_SOLE_FRAME = "right_sole_link"
ROOT_JOINT = "root_joint"


class RobotDataNotFound(SimError):
    """example-robot-data (the Talos URDF and SRDF) is not installed where we can find it."""


@functools.cache
def share_dir() -> Path:
    """Find example-robot-data's ``share/example-robot-data`` directory.

    The 6.x wheel ships data only (no Python module), so the directory is found from the
    installed distribution's files, falling back to a search of ``sys.path``.

    Returns:
        The directory that holds ``robots/talos_data``.

    Raises:
        RobotDataNotFound: if the package is not installed or lacks the Talos files.
    """
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        candidates.append(Path(str(dist.locate_file(_SHARE_RELATIVE))))
    except importlib.metadata.PackageNotFoundError:
        pass
    candidates += [Path(entry) / _SHARE_RELATIVE for entry in sys.path if entry]
    for candidate in candidates:
        if (candidate / _URDF_RELATIVE).is_file():
            return candidate.resolve()
    raise RobotDataNotFound(
        "cannot find example-robot-data's Talos files "
        f"({_SHARE_RELATIVE / _URDF_RELATIVE}); install it with "
        "`pip install example-robot-data`"
    )


def urdf_path() -> Path:
    """Path of ``talos_reduced.urdf`` in the installed example-robot-data."""
    return share_dir() / _URDF_RELATIVE


def srdf_path() -> Path:
    """Path of ``talos.srdf`` (it holds the ``half_sitting`` posture)."""
    return share_dir() / _SRDF_RELATIVE


def urdf_mesh_dir() -> Path:
    """The URDF's mesh directory in the installed example-robot-data (the build's source)."""
    return share_dir() / _URDF_MESHES_RELATIVE


def mujoco_joint_names(mjcf_path: Path = MJCF_PATH) -> tuple[str, ...]:
    """Names of the MJCF's joints in MuJoCo's order (document order), free joint first.

    Args:
        mjcf_path: the generated robot MJCF.

    Raises:
        SimError: if the MJCF is missing (run ``python -m sim.robot.build_mjcf``).
    """
    if not mjcf_path.is_file():
        raise SimError(f"{mjcf_path} is missing: run `python -m sim.robot.build_mjcf`")
    root = ET.parse(mjcf_path).getroot()
    return tuple(joint.get("name") for joint in root.find("worldbody").iter("joint"))


def half_sitting(model: pin.Model) -> np.ndarray:
    """The SRDF's ``half_sitting`` configuration (Pinocchio order, base as in the SRDF)."""
    pin.loadReferenceConfigurations(model, str(srdf_path()), False)
    if "half_sitting" not in model.referenceConfigurations:
        raise RobotDataNotFound(f"{srdf_path()} has no half_sitting group_state")
    return np.array(model.referenceConfigurations["half_sitting"], dtype=float)


def _rotation_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion given as x, y, z, w."""
    return pin.Quaternion(np.asarray(quat_xyzw, dtype=float)).matrix()


@dataclass(frozen=True, eq=False)
class Robot:
    """Talos in Pinocchio, with its half-sitting posture and the maps to MuJoCo's order.

    Attributes:
        model: Pinocchio model with a free-flyer root joint.
        data: a Pinocchio data for ``model`` (scratch space; not thread-safe).
        q_half_sitting: half-sitting configuration (Pinocchio order) with both soles on the
            ground z = 0 and the midpoint between the sole frames at the world origin.
        left_sole_frame: name of the left sole frame (on the sole plane, under the ankle).
        right_sole_frame: name of the right sole frame.
        left_sole_frame_id: Pinocchio frame index of ``left_sole_frame``.
        right_sole_frame_id: Pinocchio frame index of ``right_sole_frame``.
        com_height_m: CoM height above the soles at half-sitting (the LIPM's h).
        mass_kg: total mass.
        actuated_joint_names: the revolute joints in Pinocchio order (q[7:], v[6:]).
        mujoco_actuated_joint_names: the same joints in MuJoCo order (qpos[7:], qvel[6:]).
        q_mujoco_from_pinocchio: ``qpos = q[q_mujoco_from_pinocchio]``.
        q_pinocchio_from_mujoco: ``q = qpos[q_pinocchio_from_mujoco]``.
        v_mujoco_from_pinocchio: index array for velocities (joint permutation only; the
            base's linear velocity is also rotated, see :meth:`mujoco_from_pinocchio_v`).
        v_pinocchio_from_mujoco: index array for velocities, the other way.
        joint_mujoco_from_actuated: MuJoCo-ordered joint values from Pinocchio-ordered ones,
            ``x_mj = x_pin[joint_mujoco_from_actuated]`` (length 32).
    """

    model: pin.Model
    data: pin.Data
    q_half_sitting: np.ndarray
    left_sole_frame: str
    right_sole_frame: str
    left_sole_frame_id: int
    right_sole_frame_id: int
    com_height_m: float
    mass_kg: float
    actuated_joint_names: tuple[str, ...]
    mujoco_actuated_joint_names: tuple[str, ...]
    q_mujoco_from_pinocchio: np.ndarray
    q_pinocchio_from_mujoco: np.ndarray
    v_mujoco_from_pinocchio: np.ndarray
    v_pinocchio_from_mujoco: np.ndarray
    joint_mujoco_from_actuated: np.ndarray

    def mujoco_from_pinocchio_q(self, q: np.ndarray) -> np.ndarray:
        """MuJoCo ``qpos`` (quaternion w x y z) from a Pinocchio ``q`` (x y z w)."""
        return np.asarray(q, dtype=float)[self.q_mujoco_from_pinocchio]

    def pinocchio_from_mujoco_q(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` from a MuJoCo ``qpos``."""
        return np.asarray(qpos, dtype=float)[self.q_pinocchio_from_mujoco]

    def mujoco_from_pinocchio_v(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """MuJoCo ``qvel`` from a Pinocchio ``v`` at configuration ``q`` (Pinocchio order).

        The base's linear velocity goes from the base frame (Pinocchio) to the world frame
        (MuJoCo); the angular velocity is in the base frame in both.
        """
        qvel = np.asarray(v, dtype=float)[self.v_mujoco_from_pinocchio]
        qvel[:3] = _rotation_xyzw(q[3:7]) @ qvel[:3]
        return qvel

    def pinocchio_from_mujoco_v(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio ``v`` from a MuJoCo ``qvel`` at configuration ``qpos`` (MuJoCo order)."""
        v = np.asarray(qvel, dtype=float)[self.v_pinocchio_from_mujoco]
        w, x, y, z = qpos[3:7]
        v[:3] = _rotation_xyzw(np.array([x, y, z, w])).T @ v[:3]
        return v

    def sole_placements(self, q: np.ndarray) -> tuple[pin.SE3, pin.SE3]:
        """World placements of the left and right sole frames at ``q`` (Pinocchio order)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return (
            self.data.oMf[self.left_sole_frame_id].copy(),
            self.data.oMf[self.right_sole_frame_id].copy(),
        )

    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass in the world frame at ``q`` (m)."""
        return pin.centerOfMass(self.model, self.data, q).copy()


def place_on_ground(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Translate the base so the soles rest on the ground z = 0.

    The base keeps its orientation; it moves so the lower sole frame is at z = 0 and the
    midpoint between the sole frames is at the world origin. At half-sitting (base upright,
    as in the SRDF) both sole frames are at the same height and the soles are flat to
    0.1 deg: the SRDF rolls both ankles by -0.0017 rad, which tilts each sole by +-0.1 mm
    across its width. Levelling the base instead would lift one foot by 0.3 mm.

    Args:
        model: Pinocchio model with a free-flyer root joint.
        q: configuration (Pinocchio order); its base position is ignored.

    Returns:
        A copy of ``q`` with the base position replaced.
    """
    data = model.createData()
    q = np.array(q, dtype=float)
    q[:3] = 0.0
    pin.framesForwardKinematics(model, data, q)
    left = data.oMf[model.getFrameId(LEFT_SOLE_FRAME)].translation
    right = data.oMf[model.getFrameId(RIGHT_SOLE_FRAME)].translation
    q[:2] = -0.5 * (left[:2] + right[:2])
    q[2] = -min(left[2], right[2])
    return q


def _index_maps(pin_names: tuple[str, ...], mj_names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Index arrays converting q and v between the two joint orders (see :class:`Robot`)."""
    if sorted(pin_names) != sorted(mj_names):
        raise SimError(
            "the Pinocchio and MuJoCo models have different joints: "
            f"{sorted(set(pin_names) ^ set(mj_names))}; run `python -m sim.robot.build_mjcf`"
        )
    joint_mj_from_pin = np.array([pin_names.index(name) for name in mj_names])
    joint_pin_from_mj = np.argsort(joint_mj_from_pin)
    q_mj_from_pin = np.concatenate([[0, 1, 2, 6, 3, 4, 5], 7 + joint_mj_from_pin])
    q_pin_from_mj = np.concatenate([[0, 1, 2, 4, 5, 6, 3], 7 + joint_pin_from_mj])
    v_mj_from_pin = np.concatenate([np.arange(6), 6 + joint_mj_from_pin])
    v_pin_from_mj = np.concatenate([np.arange(6), 6 + joint_pin_from_mj])
    return q_mj_from_pin, q_pin_from_mj, v_mj_from_pin, v_pin_from_mj, joint_mj_from_pin


@functools.cache
def load_robot() -> Robot:
    """Load Talos in Pinocchio (cached: every caller shares one :class:`Robot`).

    Raises:
        RobotDataNotFound: if example-robot-data is not installed.
        SimError: if the generated MJCF is missing or does not match the URDF.
    """
    model = pin.buildModelFromUrdf(str(urdf_path()), pin.JointModelFreeFlyer())
    if model.names[1] != ROOT_JOINT:
        raise SimError(f"expected the free-flyer to be named {ROOT_JOINT}, got {model.names[1]}")
    q_half_sitting = place_on_ground(model, half_sitting(model))
    data = model.createData()
    left = model.getFrameId(LEFT_SOLE_FRAME)
    right = model.getFrameId(RIGHT_SOLE_FRAME)
    pin.framesForwardKinematics(model, data, q_half_sitting)
    sole_z = 0.5 * (data.oMf[left].translation[2] + data.oMf[right].translation[2])
    com = pin.centerOfMass(model, data, q_half_sitting)
    pin_names = tuple(model.names[2:])
    mj_names = mujoco_joint_names()
    if mj_names[0] != ROOT_JOINT:
        raise SimError(f"{MJCF_PATH}: the first joint must be the free joint {ROOT_JOINT}")
    q_mj, q_pin, v_mj, v_pin, joint_mj = _index_maps(pin_names, mj_names[1:])
    return Robot(
        model=model,
        data=data,
        q_half_sitting=q_half_sitting,
        left_sole_frame=LEFT_SOLE_FRAME,
        right_sole_frame=RIGHT_SOLE_FRAME,
        left_sole_frame_id=left,
        right_sole_frame_id=right,
        com_height_m=float(com[2] - sole_z),
        mass_kg=float(pin.computeTotalMass(model)),
        actuated_joint_names=pin_names,
        mujoco_actuated_joint_names=mj_names[1:],
        q_mujoco_from_pinocchio=q_mj,
        q_pinocchio_from_mujoco=q_pin,
        v_mujoco_from_pinocchio=v_mj,
        v_pinocchio_from_mujoco=v_pin,
        joint_mujoco_from_actuated=joint_mj,
    )
