"""Unmodelled ground: floor steps, slopes and soft patches, known to the simulator only.

A scenario's ``[[terrain]]`` tables are pieces of one ground profile along a path
direction (``direction_deg``, world frame, 0: +x), each starting ``start_m`` along it from
the world origin (where the robot stands) and lasting ``length_m``:

- ``step``: the ground beyond ``start_m`` is ``height_m`` higher (negative: lower);
- ``slope``: over ``length_m`` the ground rises at ``angle_deg`` (negative: falls), and
  stays at the height reached beyond it;
- ``soft``: over ``length_m`` the ground keeps its height but is soft: its contacts have
  the spring time constant ``timeconst_s`` (the floor's is 0.02 s; larger is softer) and
  the damping ratio ``dampratio``.

Levels add up: a step up and a later step down make a plank. Across the path the ground
is ``WIDTH_M`` wide. With terrain, the ground is a row of boxes (their tops are the
profile) built into the MuJoCo model at load (:func:`compile_scene`), and the scene's
infinite floor sinks below them; the controller's model and planner are never told.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

KINDS = ("step", "slope", "soft")
#: the profile spans this far along the path, before and after the robot [m]
REACH_M = 20.0
#: the ground's extent across the path [m]
WIDTH_M = 20.0
#: thickness of the ground boxes [m]
THICKNESS_M = 0.5
#: terrain geoms are named ``terrain_<i>``
GEOM_PREFIX = "terrain_"


@dataclass(frozen=True)
class TerrainPiece:
    """One piece of the ground profile (see the module's docstring for each kind).

    Attributes:
        kind: ``step``, ``slope`` or ``soft``.
        start_m: where it begins, along the path from the world origin [m].
        direction_deg: the path's direction, world frame (0: +x, 90: +y) [deg].
        length_m: slope: its horizontal length; soft: the patch's length [m].
        height_m: step: the change of ground level [m].
        angle_deg: slope: its angle, positive rising along the path [deg].
        timeconst_s: soft: the contacts' spring time constant [s].
        dampratio: soft: the contacts' damping ratio.
    """

    kind: str
    start_m: float
    direction_deg: float = 0.0
    length_m: float = 0.0
    height_m: float = 0.0
    angle_deg: float = 0.0
    timeconst_s: float = 0.1
    dampratio: float = 1.0

    @property
    def end_m(self) -> float:
        """Where the piece ends along the path [m] (a step: where it starts)."""
        return self.start_m + (0.0 if self.kind == "step" else self.length_m)

    @property
    def rise_m(self) -> float:
        """The change of ground level over the piece [m]."""
        if self.kind == "step":
            return self.height_m
        if self.kind == "slope":
            return self.length_m * math.tan(math.radians(self.angle_deg))
        return 0.0


@dataclass(frozen=True)
class GroundBox:
    """One box of the ground, in the path's frame (u along it, z up).

    Attributes:
        u0_m, u1_m: its extent along the path [m].
        z0_m, z1_m: its top's height at u0 and u1 [m] (different on a slope).
        soft: the piece it belongs to when soft, else None.
    """

    u0_m: float
    u1_m: float
    z0_m: float
    z1_m: float
    soft: TerrainPiece | None = None


def profile(pieces: tuple[TerrainPiece, ...]) -> list[GroundBox]:
    """The ground boxes of ``pieces`` (sorted, not overlapping), from -REACH_M to +REACH_M."""
    boxes, u, z = [], -REACH_M, 0.0
    for piece in sorted(pieces, key=lambda p: p.start_m):
        if piece.start_m > u:
            boxes.append(GroundBox(u, piece.start_m, z, z))
        if piece.kind == "step":
            z += piece.height_m
        else:
            soft = piece if piece.kind == "soft" else None
            boxes.append(GroundBox(piece.start_m, piece.end_m, z, z + piece.rise_m, soft))
            z += piece.rise_m
        u = piece.end_m
    boxes.append(GroundBox(u, max(u, 0.0) + REACH_M, z, z))
    return boxes


def ground_height_m(pieces: tuple[TerrainPiece, ...], u_m: float) -> float:
    """The ground's height at ``u_m`` along the path [m] (0 without terrain)."""
    for box in profile(pieces):
        if box.u0_m <= u_m < box.u1_m:
            return box.z0_m + (box.z1_m - box.z0_m) * (u_m - box.u0_m) / (box.u1_m - box.u0_m)
    return 0.0


def add_terrain(spec: mujoco.MjSpec, pieces: tuple[TerrainPiece, ...]) -> None:
    """Build the ground boxes into a scene's spec, and sink its floor plane below them.

    Each box copies the floor's contact settings (friction, contact types, solver
    parameters); a soft one has its own ``solref`` and the higher ``priority``, so its
    contacts use its parameters alone.
    """
    if not pieces:
        return
    floor = spec.geom("floor")
    direction = math.radians(pieces[0].direction_deg)
    along = np.array([math.cos(direction), math.sin(direction), 0.0])
    boxes = profile(pieces)
    lowest = min(min(b.z0_m, b.z1_m) for b in boxes)
    floor.pos = [0.0, 0.0, lowest - THICKNESS_M]
    for i, box in enumerate(boxes):
        length = box.u1_m - box.u0_m
        pitch = math.atan2(box.z1_m - box.z0_m, length)  # rising along the path
        half = [0.5 * math.hypot(length, box.z1_m - box.z0_m), 0.5 * WIDTH_M, 0.5 * THICKNESS_M]
        # the top face's centre, then half the thickness down along its normal
        top = 0.5 * (box.u0_m + box.u1_m) * along + [0.0, 0.0, 0.5 * (box.z0_m + box.z1_m)]
        normal = math.cos(pitch) * np.array([0.0, 0.0, 1.0]) - math.sin(pitch) * along
        geom = spec.worldbody.add_geom()
        geom.name = f"{GEOM_PREFIX}{i}"
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = half
        geom.pos = top - half[2] * normal
        x_axis = math.cos(pitch) * along + [0.0, 0.0, math.sin(pitch)]
        rotation = np.column_stack([x_axis, np.cross(normal, x_axis), normal])
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, rotation.ravel())
        geom.quat = quat
        for name in (
            "friction",
            "contype",
            "conaffinity",
            "condim",
            "solimp",
            "solref",
            "material",
        ):
            setattr(geom, name, getattr(floor, name))
        if box.soft is not None:
            geom.solref = [box.soft.timeconst_s, box.soft.dampratio]
            geom.priority = floor.priority + 1
            geom.material = ""
            geom.rgba = [0.55, 0.4, 0.25, 1.0]


def compile_scene(scene_path: Path, pieces: tuple[TerrainPiece, ...]) -> mujoco.MjModel:
    """The scene with the terrain built in, compiled."""
    spec = mujoco.MjSpec.from_file(str(scene_path))
    add_terrain(spec, pieces)
    return spec.compile()
