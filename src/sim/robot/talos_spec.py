"""Talos' MuJoCo model as a ``mujoco.MjSpec``: the URDF imported, and what the simulation adds.

:func:`build_robot_spec` is the model :mod:`sim.robot.build_mjcf` writes out: a free joint on
``base_link``, position actuators, a sole box under each foot and their contact pair, the F/T
sensors and the IMU, the start poses. What each addition is for is said in
:mod:`sim.robot.build_mjcf`'s docstring; this module only builds it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from sim.errors import SimError
from sim.robot.model import (
    LEFT_SOLE_FRAME,
    RIGHT_SOLE_FRAME,
    ROOT_JOINT,
    half_sitting,
    place_on_ground,
    urdf_mesh_dir,
    urdf_path,
)

#: How the URDF names its meshes; the MJCF names them relative to ``meshes/``.
URDF_MESH_PREFIX = "package://example-robot-data/robots/talos_data/meshes/"

#: contype / conaffinity bits: the floor (in scene.xml) has contype 1, conaffinity 1 | 2.
SOLE_CONTYPE = 1
BODY_CONTYPE = 2
FLOOR_CONAFFINITY = SOLE_CONTYPE | BODY_CONTYPE

FEET = {
    "left": ("leg_left_6_link", LEFT_SOLE_FRAME),
    "right": ("leg_right_6_link", RIGHT_SOLE_FRAME),
}
ANKLE_MESH = "ankle_X_collision.stl"


@dataclass(frozen=True)
class ModelParams:
    """Parameters of the generated model.

    Attributes:
        kp_nm_per_rad: position gain of every joint actuator (1e4 holds half-sitting; 1e3
            falls).
        kv_nms_per_rad: velocity gain of every joint actuator.
        armature_kg_m2: reflected rotor inertia added to every joint.
        sole_thickness_m: thickness of the sole boxes (their bottom is the sole plane).
        sole_patch_tolerance_m: vertices of the ankle mesh this close to its lowest point form
            the flat sole patch.
        friction: sliding friction coefficient of the soles (the floor uses the same).
        timestep_s: physics timestep (1 kHz control ticks take 1 ms / timestep_s steps).
    """

    kp_nm_per_rad: float = 1.0e4
    kv_nms_per_rad: float = 1.0e2
    armature_kg_m2: float = 0.1
    sole_thickness_m: float = 0.01
    sole_patch_tolerance_m: float = 0.003
    friction: float = 1.0
    timestep_s: float = 0.0005


def urdf_for_mujoco(path: Path) -> str:
    """The URDF as text MuJoCo can import: mesh paths relative to ``meshes/``, visuals kept.

    The ``<robot>`` tag carries namespace declarations, so it is edited as XML, not as text.

    Raises:
        SimError: if a mesh lies outside example-robot-data's ``talos_data/meshes``.
    """
    root = ET.parse(path).getroot()
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename")
        if not filename.startswith(URDF_MESH_PREFIX):
            raise SimError(f"{path}: mesh {filename} is not under {URDF_MESH_PREFIX}")
        mesh.set("filename", filename.removeprefix(URDF_MESH_PREFIX))
    extension = ET.SubElement(root, "mujoco")
    ET.SubElement(extension, "compiler", discardvisual="false", strippath="false")
    return ET.tostring(root, encoding="unicode")


def sole_patch(spec: mujoco.MjSpec, ankle_body: str, tolerance_m: float) -> np.ndarray:
    """Bounds of the flat bottom of the ankle's collision mesh, in the ankle frame.

    Args:
        spec: the imported robot (its meshes already resolvable).
        ankle_body: the body holding the foot (``leg_*_6_link``).
        tolerance_m: vertices within this height of the lowest one belong to the patch.

    Returns:
        ``[[x_min, y_min, z_min], [x_max, y_max, z_max]]`` (m).
    """
    geom = next(
        g for g in spec.body(ankle_body).geoms if spec.mesh(g.meshname).file.endswith(ANKLE_MESH)
    )
    probe = mujoco.MjSpec()
    probe.meshdir = spec.meshdir
    source = spec.mesh(geom.meshname)
    probe.add_mesh(name="ankle", file=source.file, scale=source.scale)
    probe.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_MESH, meshname="ankle", pos=geom.pos, quat=geom.quat
    )
    model = probe.compile()
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, model.geom_quat[0])
    vertices = model.mesh_vert.reshape(-1, 3) @ rotation.reshape(3, 3).T + model.geom_pos[0]
    bottom = vertices[vertices[:, 2] < vertices[:, 2].min() + tolerance_m]
    return np.stack([bottom.min(axis=0), bottom.max(axis=0)])


def add_sole(spec: mujoco.MjSpec, side: str, params: ModelParams) -> None:
    """Replace the ankle's collision mesh by a sole box; add the F/T site on the sole frame.

    The box spans the mesh's flat patch in x and y, and its bottom face is the URDF's sole
    plane (the sole frame, 0.107 m under the ankle; the mesh's lowest point is 0.4 mm lower).
    The site sits at the sole frame's origin, so the sensor frame is Pinocchio's sole frame.
    """
    ankle_body, sole_frame = FEET[side]
    patch = sole_patch(spec, ankle_body, params.sole_patch_tolerance_m)
    for geom in list(spec.body(ankle_body).geoms):
        if geom.contype != 0 or geom.conaffinity != 0:
            spec.delete(geom)
    sole = spec.body(sole_frame)
    half_x, half_y = np.round(0.5 * (patch[1, :2] - patch[0, :2]), 4)
    centre_x, centre_y = np.round(0.5 * (patch[1, :2] + patch[0, :2]), 4)
    half_z = 0.5 * params.sole_thickness_m
    sole.add_geom(
        name=f"{side}_sole_box",
        default=spec.find_default("sole"),
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half_x, half_y, half_z],
        pos=[centre_x, centre_y, half_z],
    )
    sole.add_site(name=f"{side}_sole")
    spec.add_sensor(
        name=f"{side}_sole_force",
        type=mujoco.mjtSensor.mjSENS_FORCE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=f"{side}_sole",
    )
    spec.add_sensor(
        name=f"{side}_sole_torque",
        type=mujoco.mjtSensor.mjSENS_TORQUE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=f"{side}_sole",
    )


def add_foot_contact(spec: mujoco.MjSpec, params: ModelParams) -> None:
    """The left and right sole boxes collide with each other (one ``<contact><pair>``).

    The soles' contype/conaffinity bits only meet the floor's; an explicit pair adds exactly
    this one geom pair, with the soles' friction, and nothing between other bodies.
    """
    spec.add_pair(
        name="sole_sole",
        geomname1="left_sole_box",
        geomname2="right_sole_box",
        condim=3,
        friction=[params.friction, params.friction, 0.005, 0.0001, 0.0001],
    )


def add_imu(spec: mujoco.MjSpec) -> None:
    """An IMU on the base frame: gyro and accelerometer (base frame), orientation (world)."""
    spec.body("base_link").add_site(name="imu")
    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name="imu_gyro", type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site, objname="imu")
    spec.add_sensor(
        name="imu_accelerometer",
        type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
        objtype=site,
        objname="imu",
    )
    spec.add_sensor(
        name="imu_orientation", type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site, objname="imu"
    )


def classify_geoms(spec: mujoco.MjSpec) -> None:
    """Put URDF visual meshes in class ``visual`` and collision meshes in ``collision``."""
    visual, collision = spec.find_default("visual"), spec.find_default("collision")
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            geom.classname, geom.group = visual, 2
        else:
            geom.classname, geom.group = collision, 3
            geom.contype, geom.conaffinity = BODY_CONTYPE, 0
            geom.rgba = [0.5, 0.5, 0.5, 1.0]
        geom.density = 0.0


def add_defaults(spec: mujoco.MjSpec, params: ModelParams) -> None:
    """Default classes: joint armature; visual, collision and sole geoms."""
    spec.default.joint.armature = params.armature_kg_m2
    visual = spec.add_default("visual", spec.default)
    visual.geom.contype, visual.geom.conaffinity, visual.geom.group = 0, 0, 2
    visual.geom.density = 0.0
    collision = spec.add_default("collision", spec.default)
    collision.geom.contype, collision.geom.conaffinity, collision.geom.group = BODY_CONTYPE, 0, 3
    collision.geom.density = 0.0
    collision.geom.rgba = [0.5, 0.5, 0.5, 1.0]
    sole = spec.add_default("sole", spec.default)
    sole.geom.contype, sole.geom.conaffinity, sole.geom.group = SOLE_CONTYPE, 0, 3
    sole.geom.friction = [params.friction, 0.005, 0.0001]
    sole.geom.rgba = [0.8, 0.3, 0.2, 1.0]


def add_actuators(spec: mujoco.MjSpec, params: ModelParams) -> None:
    """One position actuator per revolute joint, torque-limited by the URDF effort."""
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        joint.armature = params.armature_kg_m2
        actuator = spec.add_actuator(
            name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_position(kp=params.kp_nm_per_rad, kv=params.kv_nms_per_rad)
        actuator.forcelimited = True
        actuator.forcerange = joint.actfrcrange


def build_robot_spec(params: ModelParams) -> mujoco.MjSpec:
    """Import the URDF and add everything the simulation needs (see the module docstring)."""
    spec = mujoco.MjSpec.from_string(urdf_for_mujoco(urdf_path()))
    spec.meshdir = str(urdf_mesh_dir())
    spec.modelname = "talos"
    spec.body("base_link").add_freejoint(name=ROOT_JOINT)
    add_defaults(spec, params)
    classify_geoms(spec)
    for side in FEET:
        add_sole(spec, side, params)
    add_foot_contact(spec, params)
    add_imu(spec)
    add_actuators(spec, params)
    add_start_poses(spec)
    return spec


def add_start_poses(spec: mujoco.MjSpec) -> None:
    """Where stock MuJoCo starts the robot: standing, not through the floor.

    ``qpos0`` (what a viewer shows first, and where ``ctrl = 0`` holds it) stands on straight
    legs with the soles on the floor. The keyframe ``half_sitting`` is the walking start pose,
    with the position actuators' targets at it (a viewer's "Load key"; ``mj_resetDataKeyframe``).
    """
    model = pin.buildModelFromUrdf(str(urdf_path()), pin.JointModelFreeFlyer())
    straight = place_on_ground(model, pin.neutral(model))
    spec.body("base_link").pos = straight[:3]
    half = place_on_ground(model, half_sitting(model))
    angles = {model.names[j]: float(half[model.joints[j].idx_q]) for j in range(2, model.njoints)}
    hinges = [j.name for j in spec.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
    # MuJoCo's free joint is x y z, qw qx qy qz; Pinocchio's quaternion is qx qy qz qw
    base = [*half[:3], half[6], *half[3:6]]
    spec.add_key(
        name="half_sitting",
        qpos=base + [angles[name] for name in hinges],
        ctrl=[angles[name] for name in hinges],
    )
