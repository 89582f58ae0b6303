"""The plan and the balance drawn into a MuJoCo scene: footholds, support polygon, CoM, ZMP.

:func:`shapes` makes them from the run's state, as plain data (the viewer's process draws
them); :func:`draw` puts them into a ``mujoco.MjvScene`` (the passive viewer's ``user_scn``,
or any scene). Neither needs a display, so both are tested headless. The CoM is inside the
torso: it is drawn as a vertical line from its ground projection up to it, with a disc on the
ground, so it is seen from any side.
"""

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from sim.planner.steps import LEFT

if TYPE_CHECKING:  # the viewer's process draws markers without loading the controller
    from sim.controller.walking import WalkingController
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


@dataclass(frozen=True)
class Shape:
    """One marker: a MuJoCo geom (``kind`` a ``mjtGeom``) or a line (``kind`` None).

    Attributes:
        kind: the geom type, or None for a capsule from ``pos`` to ``end``.
        size: the geom's size (a line's: its radius first) [m].
        pos: its centre (a line's start) [m].
        rgba: its colour.
        yaw_rad: its rotation about z.
        end: a line's end [m].
    """

    kind: int | None
    size: tuple[float, float, float]
    pos: tuple[float, float, float]
    rgba: tuple[float, float, float, float]
    yaw_rad: float = 0.0
    end: tuple[float, float, float] | None = None


def shapes(
    physics: "Physics",
    controller: "WalkingController",
    t_s: float,
    sizes: MarkerSizes = MarkerSizes(),
) -> list[Shape]:
    """The markers at time ``t_s`` (plain data: they can be sent to another process).

    The planned footholds from the one the robot last stood on to those landing within the
    horizon (left green, right red, sole-sized), the measured support polygon (yellow), the
    CoM measured (orange) and planned (blue), the ZMP measured (magenta) and planned (cyan).
    """
    out: list[Shape] = []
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
    half = (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0, 0.001)
    for i in shown:
        x, y, yaw = (float(v) for v in footholds[i])
        colour = LEFT_FOOTHOLD if schedule.sides[i] == LEFT else RIGHT_FOOTHOLD
        out.append(Shape(int(mujoco.mjtGeom.mjGEOM_BOX), half, (x, y, lift / 2), colour, yaw))
    vertices = physics.support_polygon()
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        out.append(_line((a[0], a[1], lift), (b[0], b[1], lift), sizes.line_width_m, POLYGON))
    com = physics.com_position()
    com_ref = controller.reference.com[0]
    sphere, cylinder = int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)
    for point, colour in ((com, COM), (com_ref, COM_REF)):
        p = tuple(float(v) for v in point)
        out.append(_line((p[0], p[1], 0.0), p, sizes.line_width_m / 2, colour))
        disc = (sizes.com_radius_m, sizes.com_radius_m, 0.001)
        out.append(Shape(cylinder, disc, (p[0], p[1], lift), colour))
        out.append(Shape(sphere, (sizes.com_radius_m,) * 3, p, colour))
    for point, colour in ((physics.zmp(), ZMP), (controller.reference.zmp, ZMP_REF)):
        pos = (float(point[0]), float(point[1]), lift)
        out.append(Shape(sphere, (sizes.zmp_radius_m,) * 3, pos, colour))
    return out


def draw(scene: mujoco.MjvScene, markers: list[Shape]) -> int:
    """Replace ``scene``'s geoms by ``markers`` (as many as fit); returns how many it holds."""
    scene.ngeom = 0
    for shape in markers[: scene.maxgeom]:
        geom = scene.geoms[scene.ngeom]
        kind = mujoco.mjtGeom.mjGEOM_CAPSULE if shape.kind is None else shape.kind
        c, s = np.cos(shape.yaw_rad), np.sin(shape.yaw_rad)
        mujoco.mjv_initGeom(
            geom,
            kind,
            np.asarray(shape.size, dtype=float),
            np.asarray(shape.pos, dtype=float),
            np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]),
            np.asarray(shape.rgba, dtype=np.float32),
        )
        if shape.kind is None:
            mujoco.mjv_connector(
                geom,
                mujoco.mjtGeom.mjGEOM_CAPSULE,
                shape.size[0],
                np.asarray(shape.pos, dtype=float),
                np.asarray(shape.end, dtype=float),
            )
        scene.ngeom += 1
    return scene.ngeom


def _line(start, end, radius_m: float, rgba) -> Shape:
    return Shape(None, (radius_m, radius_m, radius_m), tuple(start), rgba, end=tuple(end))
