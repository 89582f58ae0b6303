"""The robot's visual meshes as plain arrays, one per body, in the body's frame.

MuJoCo compiles each mesh into its own frame (recentred on the mesh's inertia, axes on
its principal axes) and moves the geom's ``geom_pos`` / ``geom_quat`` to match. So a
vertex v of the compiled mesh sits at ``b = R(geom_quat) v + geom_pos`` in the frame of
the body ``geom_bodyid``, and at ``R(xquat) b + xpos`` in the world: the body pose the
trajectory's ``link_poses`` hold places it, as MuJoCo's ``geom_xmat v + geom_xpos`` does.

Only the visual mesh geoms are taken (geom group :data:`VISUAL_GROUP`, class ``visual``
of the packaged ``sim/robot/talos/talos.xml``); collision geoms and visual primitives (Talos:
four wrist disks and a 1 cm box) are not drawn.
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.maths import rotation_matrix

#: The geom group of the visual geoms (sim.robot.build_mjcf).
VISUAL_GROUP = 2


@dataclass(frozen=True)
class BodyMesh:
    """The visual geoms of one body, merged into one triangle mesh.

    Attributes:
        vertices: (V, 3) positions in the body frame [m], float64 (MuJoCo's float32
            vertices, placed by the geoms' float64 poses).
        triangles: (F, 3) vertex indices, uint32.
        normals: (V, 3) unit vertex normals in the body frame, float32.
        colors: (V, 3) RGB of each vertex's geom (its ``rgba``), uint8.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    colors: np.ndarray


def visual_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the visual mesh geoms, in model order."""
    return np.flatnonzero(
        (model.geom_type == mujoco.mjtGeom.mjGEOM_MESH)
        & (model.geom_group == VISUAL_GROUP)
        & (model.geom_dataid >= 0)
    )


def body_meshes(model: mujoco.MjModel) -> dict[str, BodyMesh]:
    """Every body's visual mesh, by body name (bodies without one are left out).

    A body's geoms are merged in model order: its vertices are those of its first geom,
    then its second's, ...
    """
    pieces: dict[int, list[BodyMesh]] = {}
    for g in visual_geoms(model):
        pieces.setdefault(int(model.geom_bodyid[g]), []).append(_geom_in_body(model, int(g)))
    return {model.body(body).name: _merged(parts) for body, parts in pieces.items()}


def _geom_in_body(model: mujoco.MjModel, g: int) -> BodyMesh:
    """The mesh of geom ``g`` in its body's frame."""
    mesh = int(model.geom_dataid[g])
    v0, nv = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    f0, nf = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
    rotation = rotation_matrix(model.geom_quat[g])
    vertices = model.mesh_vert[v0 : v0 + nv].astype(np.float64) @ rotation.T + model.geom_pos[g]
    faces = model.mesh_face[f0 : f0 + nf]
    # MuJoCo indexes normals per face corner; a vertex takes the normal of its corners
    # (one and the same on meshes with smooth normals, as Talos's)
    normal_index = np.zeros(nv, dtype=np.int64)
    normal_index[faces.ravel()] = model.mesh_facenormal[f0 : f0 + nf].ravel()
    normals = model.mesh_normal[model.mesh_normaladr[mesh] + normal_index] @ rotation.T
    rgb = np.round(np.clip(model.geom_rgba[g, :3], 0.0, 1.0) * 255.0).astype(np.uint8)
    return BodyMesh(
        vertices=vertices,
        triangles=faces.astype(np.uint32),
        normals=normals.astype(np.float32),
        colors=np.tile(rgb, (nv, 1)),
    )


def _merged(parts: list[BodyMesh]) -> BodyMesh:
    """One mesh of ``parts``, their triangles renumbered into the joined vertices."""
    if len(parts) == 1:
        return parts[0]
    offsets = np.cumsum([0] + [len(part.vertices) for part in parts[:-1]], dtype=np.uint32)
    triangles = [part.triangles + o for part, o in zip(parts, offsets, strict=True)]
    return BodyMesh(
        vertices=np.concatenate([part.vertices for part in parts]),
        triangles=np.concatenate(triangles),
        normals=np.concatenate([part.normals for part in parts]),
        colors=np.concatenate([part.colors for part in parts]),
    )
