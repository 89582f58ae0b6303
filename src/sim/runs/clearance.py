"""How close the two soles came: the 3D distance between the sole boxes, tick by tick.

The soles are the two boxes of the MJCF (``left_sole_box``, ``right_sole_box``), placed
from the measured sole frames of a trajectory (``left_sole``/``right_sole`` positions and
``*_sole_quat`` orientations). A two-box MuJoCo model replays them and
``mujoco.mj_geomDistance`` gives their signed distance: negative when the boxes
interpenetrate (the depth), positive when apart. It measures the feet whether or not the
simulated model lets them touch.
"""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from sim.robot.model import MJCF_PATH

#: The sole geoms of the MJCF, left then right.
SOLE_GEOMS = ("left_sole_box", "right_sole_box")
#: Distances beyond this are reported as this (mj_geomDistance's search bound) [m].
SEARCH_DISTANCE_M = 1.0


def sole_boxes(mjcf_path=MJCF_PATH) -> list[tuple[np.ndarray, np.ndarray]]:
    """(half sizes, centre in the sole frame) of the left and right sole boxes [m]."""
    root = ET.parse(mjcf_path).getroot()
    boxes = []
    for name in SOLE_GEOMS:
        geom = root.find(f".//geom[@name='{name}']")
        if geom is None:
            raise ValueError(f"{mjcf_path}: no geom named {name}")
        size = np.array(geom.get("size").split(), dtype=float)
        pos = np.array(geom.get("pos", "0 0 0").split(), dtype=float)
        boxes.append((size, pos))
    return boxes


def _two_box_model(boxes) -> mujoco.MjModel:
    """Two mocap bodies, each holding one sole box at its offset in the sole frame."""
    spec = mujoco.MjSpec()
    for name, (size, pos) in zip(SOLE_GEOMS, boxes, strict=True):
        body = spec.worldbody.add_body(name=name, mocap=True)
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos)
    return spec.compile()


def sole_distance_m(trajectory: dict[str, np.ndarray], every: int = 1) -> np.ndarray:
    """Signed 3D distance between the sole boxes at every ``every``-th tick [m].

    Args:
        trajectory: a full-model trajectory (``left_sole``, ``right_sole``,
            ``left_sole_quat``, ``right_sole_quat``; sole frame origins and w x y z).
        every: keep one tick in this many.

    Returns:
        (n,) distances; negative values are interpenetration depths.
    """
    model = _two_box_model(sole_boxes())
    data = mujoco.MjData(model)
    left, right = model.geom(SOLE_GEOMS[0]).id, model.geom(SOLE_GEOMS[1]).id
    pos = np.stack([trajectory["left_sole"], trajectory["right_sole"]], axis=1)[::every]
    quat = np.stack([trajectory["left_sole_quat"], trajectory["right_sole_quat"]], axis=1)[::every]
    distance = np.empty(len(pos))
    for n in range(len(pos)):
        data.mocap_pos[:] = pos[n]
        data.mocap_quat[:] = quat[n]
        mujoco.mj_kinematics(model, data)
        distance[n] = mujoco.mj_geomDistance(model, data, left, right, SEARCH_DISTANCE_M, None)
    return distance


def clearance_metrics(trajectory: dict[str, np.ndarray]) -> dict:
    """The closest the soles came [m], and for how long they interpenetrated [s]."""
    distance = sole_distance_m(trajectory)
    dt = float(np.median(np.diff(trajectory["t"]))) if len(trajectory["t"]) > 1 else 0.0
    return {
        "min_sole_distance_m": float(distance.min()) if distance.size else None,
        "sole_overlap_s": float(np.count_nonzero(distance < 0.0) * dt),
    }
