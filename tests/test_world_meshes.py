"""Tests of sim.world.meshes: the visual meshes sit where MuJoCo puts its geoms."""

import mujoco
import numpy as np
import pytest

from sim.world import meshes
from sim.world.physics import load_model


@pytest.fixture(scope="module")
def model():
    return load_model()


def rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w x y z), written out."""
    w, x, y, z = quat_wxyz
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_meshes_placed_by_the_body_pose_match_mujocos_geom_placement(model):
    """Body-frame vertices, moved by (xpos, xquat) as link_poses log them, land on
    MuJoCo's own placement of the compiled mesh (geom_xpos, geom_xmat), in any pose."""
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    data.qpos[:3] = [0.4, -0.3, 1.1]
    quat = rng.normal(size=4)
    data.qpos[3:7] = quat / np.linalg.norm(quat)  # the base tumbled
    lo, hi = model.jnt_range[1:].T
    data.qpos[7:] = rng.uniform(lo, hi)
    mujoco.mj_kinematics(model, data)
    by_body = meshes.body_meshes(model)
    assert len(by_body) == 33  # Talos: every link but the soles, the IMU and the F/T sensors
    drawn = 0
    for name, mesh in by_body.items():
        body = model.body(name).id
        pose = np.concatenate([data.xpos[body], data.xquat[body]])  # as robot_loop logs it
        placed = mesh.vertices @ rotation(pose[3:]).T + pose[:3]
        geoms = [g for g in meshes.visual_geoms(model) if model.geom_bodyid[g] == body]
        expected, expected_normals = [], []
        for g in geoms:
            m = model.geom_dataid[g]
            v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
            xmat = data.geom_xmat[g].reshape(3, 3)
            expected.append(model.mesh_vert[v0 : v0 + nv] @ xmat.T + data.geom_xpos[g])
            expected_normals.append(model.mesh_normal[v0 : v0 + nv] @ xmat.T)  # per vertex here
        np.testing.assert_allclose(placed, np.concatenate(expected), rtol=0, atol=1e-9)
        normals = mesh.normals @ rotation(pose[3:]).T
        np.testing.assert_allclose(normals, np.concatenate(expected_normals), atol=1e-6)
        assert mesh.triangles.dtype == np.uint32 and mesh.triangles.max() < len(mesh.vertices)
        drawn += len(geoms)
    # every visual mesh geom (class visual: no contacts), no collision geom
    visual = (model.geom_type == mujoco.mjtGeom.mjGEOM_MESH) & (model.geom_contype == 0)
    assert drawn == visual.sum() == 47


def test_body_colours_are_the_geoms_rgba(model):
    by_body = meshes.body_meshes(model)
    np.testing.assert_array_equal(np.unique(by_body["base_link"].colors, axis=0), [[230] * 3])
    np.testing.assert_array_equal(np.unique(by_body["leg_left_4_link"].colors, axis=0), [[51] * 3])
    gripper = np.unique(by_body["arm_left_7_link"].colors, axis=0)  # dark, with orange fingers
    np.testing.assert_array_equal(gripper, [[51, 51, 51], [255, 128, 0]])
