"""The plan and the balance drawn into a MuJoCo scene: footholds, support polygon, CoM, ZMP.

:func:`draw` fills a ``mujoco.MjvScene`` (the passive viewer's ``user_scn``, or any scene)
with decorative geoms; it needs no display, so it is tested headless. The CoM is inside the
torso: it is drawn as a vertical line from its ground projection up to it, with a disc on the
ground, so it is seen from any side.
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.controller.walking import WalkingController
from sim.planner.steps import LEFT
from sim.world.physics import Physics

#: Colours, RGBA.
LEFT_FOOTHOLD = (0.15, 0.75, 0.25, 0.55)
RIGHT_FOOTHOLD = (0.9, 0.3, 0.2, 0.55)
POLYGON = (1.0, 0.85, 0.1, 1.0)
COM = (1.0, 0.55, 0.0, 1.0)
COM_REF = (0.2, 0.45, 1.0, 1.0)
ZMP = (0.85, 0.1, 0.85, 1.0)
ZMP_REF = (0.1, 0.85, 0.9, 1.0)


@dataclass(frozen=True)
class MarkerSizes:
    """How big the markers are [m].

    Attributes:
        zmp_radius_m: the ZMP spheres.
        com_radius_m: the CoM spheres and ground discs.
        line_width_m: the polygon's edges and the CoM's vertical line.
        lift_m: height above the floor of what lies on it (no z-fighting with the floor).
    """

    zmp_radius_m: float = 0.022
    com_radius_m: float = 0.035
    line_width_m: float = 0.006
    lift_m: float = 0.004


def draw(
    scene: mujoco.MjvScene,
    physics: Physics,
    controller: WalkingController,
    t_s: float,
    sizes: MarkerSizes = MarkerSizes(),
) -> int:
    """Replace ``scene``'s geoms by the markers at time ``t_s``; returns how many there are.

    Drawn: the planned footholds from the one the robot last stood on to those landing
    within the horizon (left green, right red, sole-sized), the measured support polygon
    (yellow), the CoM measured (orange) and planned (blue), the ZMP measured (magenta) and
    planned (cyan).
    """
    scene.ngeom = 0
    lift = sizes.lift_m
    schedule = controller.schedule
    config = controller.config
    polygon = config.polygon
    horizon_s = config.horizon * config.period_s
    footholds = controller.footholds
    land = schedule.land_times_s
    # from the footholds stood on now to those the horizon plans
    shown = np.flatnonzero(land <= t_s + horizon_s)
    recent = shown[land[shown] <= t_s]
    shown = shown[shown >= (recent[-2] if len(recent) >= 2 else 0)]
    for i in shown:
        x, y, yaw = footholds[i]
        colour = LEFT_FOOTHOLD if schedule.sides[i] == LEFT else RIGHT_FOOTHOLD
        rotation = _yaw_matrix(yaw)
        half = (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0, 0.001)
        _geom(scene, mujoco.mjtGeom.mjGEOM_BOX, half, (x, y, lift / 2), rotation, colour)
    vertices = physics.support_polygon()
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        _line(scene, (*a, lift), (*b, lift), sizes.line_width_m, POLYGON)
    com = physics.com_position()
    com_ref = controller.reference.com[0]
    for point, colour in ((com, COM), (com_ref, COM_REF)):
        _line(scene, (point[0], point[1], 0.0), point, sizes.line_width_m / 2, colour)
        disc = (sizes.com_radius_m, sizes.com_radius_m, 0.001)
        _geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, disc, (point[0], point[1], lift), None, colour)
        radius = (sizes.com_radius_m,) * 3
        _geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, radius, point, None, colour)
    for point, colour in ((physics.zmp(), ZMP), (controller.reference.zmp, ZMP_REF)):
        radius = (sizes.zmp_radius_m,) * 3
        _geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, radius, (*point[:2], lift), None, colour)
    return scene.ngeom


def _yaw_matrix(yaw_rad: float) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0])


_IDENTITY = np.eye(3).ravel()


def _geom(scene, kind, size, pos, rotation, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        kind,
        np.asarray(size, dtype=float),
        np.asarray(pos, dtype=float),
        _IDENTITY if rotation is None else rotation,
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _line(scene, start, end, width_m: float, rgba) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    _geom(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, (width_m, width_m, width_m), start, None, rgba)
    mujoco.mjv_connector(
        geom,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        width_m,
        np.asarray(start, dtype=float),
        np.asarray(end, dtype=float),
    )
