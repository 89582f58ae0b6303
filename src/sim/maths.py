"""Maths every layer shares: g, headings, tilts, rotations, planar hulls, the ZMP.

Quaternions are w-x-y-z, rotations world-from-body, angles in radians, lengths in metres.
"""

import math

import numpy as np

#: Gravity [m/s²], one value for the whole stack.
GRAVITY_M_S2 = 9.81


def yaw_rad(quat_wxyz: np.ndarray) -> np.ndarray:
    """Heading (rotation about the world's z) of w-x-y-z quaternions, (..., 4) -> (...) [rad]."""
    w, x, y, z = np.moveaxis(np.asarray(quat_wxyz), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_of_rotation(rotation: np.ndarray) -> float:
    """Heading of a rotation matrix [rad]."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


def tilt_rad(quat_wxyz: np.ndarray) -> float:
    """Angle between a frame's z axis and the world's vertical (rad)."""
    _, x, y, _ = quat_wxyz.tolist() if isinstance(quat_wxyz, np.ndarray) else quat_wxyz
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)
    return math.acos(min(1.0, max(-1.0, cos_tilt)))


def sole_rotation(yaw: float, roll: float, pitch: float, out: np.ndarray) -> np.ndarray:
    """World-from-sole rotation Rz(yaw) Ry(pitch) Rx(roll), written into ``out``."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    out[:] = (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )
    return out


def rotation_matrix(quat_wxyz: np.ndarray) -> np.ndarray:
    """The (3, 3) world-from-body rotation of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=np.float64)
    return np.array(
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    )


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain).

    Args:
        points: (n, 2) points.

    Returns:
        (k, 2) hull vertices, counter-clockwise, no repeated first vertex.
    """
    pts = sorted(map(tuple, np.asarray(points, dtype=float).tolist()))  # floats: faster

    def half(sequence: list[tuple[float, float]]) -> list[tuple[float, float]]:
        chain: list[tuple[float, float]] = []
        for p in sequence:
            while len(chain) >= 2:
                (ax, ay), (bx, by) = chain[-2], chain[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0.0:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def polygon_margin_m(point: np.ndarray, polygon: np.ndarray) -> float:
    """Signed distance from a point to the edges of a convex polygon (m).

    Positive inside (the distance to the nearest edge), negative outside (the largest
    violation of an edge's half-plane, a lower bound of the distance near a corner).

    Args:
        point: (2,) point.
        polygon: (k, 2) vertices, counter-clockwise.
    """
    return edges_margin_m(point, polygon_edges(polygon))


def polygon_edges(polygon: np.ndarray) -> list[tuple[float, float, float, float, float]]:
    """Each edge of a polygon (k, 2) as (a_x, a_y, e_x, e_y, |e|): its start a, and e = b - a.

    What :func:`edges_margin_m` needs, split once for a polygon that stays put.
    """
    vertices = np.asarray(polygon, dtype=float).tolist()
    edges = []
    for (ax, ay), (bx, by) in zip([*vertices[-1:], *vertices[:-1]], vertices, strict=True):
        ex, ey = bx - ax, by - ay
        edges.append((ax, ay, ex, ey, float(np.hypot(ex, ey))))
    return edges


def edges_margin_m(
    point: np.ndarray, edges: list[tuple[float, float, float, float, float]]
) -> float:
    """:func:`polygon_margin_m` of a point against the edges of :func:`polygon_edges` (m)."""
    px, py = float(point[0]), float(point[1])
    margin = math.inf
    for ax, ay, ex, ey, length in edges:
        # outward normal of a counter-clockwise edge: (e_y, -e_x) / |e|
        margin = min(margin, ((ax - px) * ey - (ay - py) * ex) / length)
    return margin


def zmp_on_ground(
    sole_positions: np.ndarray, wrenches_world: np.ndarray, min_force_n: float, out: np.ndarray
) -> np.ndarray:
    """Net ZMP of the feet's ground wrenches on the ground plane z = 0.

    The wrenches are summed about the world origin, ``tau_O = sum(s_i x f_i + tau_i)``, and
    the ZMP is the point of z = 0 where the net moment is vertical:
    ``p = (-tau_Oy / f_z, tau_Ox / f_z)``.

    Args:
        sole_positions: (2, 3) world positions of the sole frames (m).
        wrenches_world: (2, 6) ground wrenches about the sole origins, world frame.
        min_force_n: below this total normal force the ZMP is undefined (NaN).
        out: (2,) buffer (m, world frame).

    Returns:
        ``out``.
    """
    # floats: faster than NumPy on a dozen numbers
    out[:] = zmp_of_wrenches(sole_positions.tolist(), wrenches_world.tolist(), min_force_n)
    return out


def zmp_of_wrenches(
    sole_positions: list[list[float]], wrenches_world: list[list[float]], min_force_n: float
) -> tuple[float, float]:
    """:func:`zmp_on_ground` on nested lists of floats: the ZMP (x, y), NaN below the force."""
    force_z = wrenches_world[0][2] + wrenches_world[1][2]
    if force_z < min_force_n:
        return math.nan, math.nan
    torque_x = torque_y = 0.0
    for (sx, sy, sz), (fx, fy, fz, tx, ty, _) in zip(sole_positions, wrenches_world, strict=True):
        torque_x += tx + sy * fz - sz * fy  # (s x f)_x = s_y f_z - s_z f_y
        torque_y += ty + sz * fx - sx * fz  # (s x f)_y = s_z f_x - s_x f_z
    return -torque_y / force_z, torque_x / force_z
