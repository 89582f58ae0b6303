"""What the foot force/torque sensors and the IMU tell: ground wrenches, CoP, ZMP, tilt.

Pure functions on arrays, used by :class:`sim.world.physics.Physics` every control tick; they write
into caller-owned buffers where a result is an array.

A MuJoCo ``force``/``torque`` sensor on a sole site reads the wrench the ankle applies to the
sole body, in the site frame, about the site. The sole body (10 g, its CoM on the site) is in
equilibrium, so the ground's wrench on it is the negative of the reading, minus its weight.
"""

from __future__ import annotations

import numpy as np

from sim.planner.lipm import GRAVITY_M_S2  # noqa: F401 - one value of g for the whole stack


def ground_wrench_world(
    rotation: np.ndarray,
    sensor_force: np.ndarray,
    sensor_torque: np.ndarray,
    sole_weight_n: float,
    out: np.ndarray,
) -> np.ndarray:
    """Ground reaction on one foot, in the world frame, about the sole frame's origin.

    Args:
        rotation: world-from-sole rotation matrix (3, 3).
        sensor_force: the F/T sensor's force in the sole frame (N), ankle on sole.
        sensor_torque: the F/T sensor's torque in the sole frame (N m), about the sole origin.
        sole_weight_n: weight of the body below the sensor (N), added back to f_z.
        out: (6,) buffer for ``[force (N), torque (N m)]``.

    Returns:
        ``out``.
    """
    np.matmul(rotation, sensor_force, out=out[:3])
    np.matmul(rotation, sensor_torque, out=out[3:])
    np.negative(out, out=out)
    out[2] += sole_weight_n
    return out


def cop_world(
    sole_position: np.ndarray, wrench_world: np.ndarray, min_force_n: float, out: np.ndarray
) -> np.ndarray:
    """Centre of pressure of one foot on the horizontal plane through its sole frame.

    With the ground wrench ``(f, tau)`` about the sole origin ``s`` (world frame), the point
    ``p = s + (-tau_y / f_z, tau_x / f_z, 0)`` is where ``tau - (p - s) x f`` has no horizontal
    moment (exact for a level sole).

    Args:
        sole_position: world position of the sole frame (m).
        wrench_world: ground wrench ``[f, tau]`` about the sole origin, world frame.
        min_force_n: below this normal force the CoP is undefined; ``out`` becomes NaN.
        out: (3,) buffer (m, world frame).

    Returns:
        ``out``.
    """
    force_z = wrench_world[2]
    if force_z < min_force_n:
        out[:] = np.nan
        return out
    out[0] = sole_position[0] - wrench_world[4] / force_z
    out[1] = sole_position[1] + wrench_world[3] / force_z
    out[2] = sole_position[2]
    return out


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
    force_z = wrenches_world[0, 2] + wrenches_world[1, 2]
    if force_z < min_force_n:
        out[:] = np.nan
        return out
    torque_x = torque_y = 0.0
    for (sx, sy, sz), (fx, fy, fz, tx, ty, _) in zip(sole_positions, wrenches_world, strict=True):
        torque_x += tx + sy * fz - sz * fy  # (s x f)_x = s_y f_z - s_z f_y
        torque_y += ty + sz * fx - sx * fz  # (s x f)_y = s_z f_x - s_x f_z
    out[0] = -torque_y / force_z
    out[1] = torque_x / force_z
    return out


def yaw_rad(quat_wxyz: np.ndarray) -> np.ndarray:
    """Heading (rotation about the world's z) of w-x-y-z quaternions, (..., 4) -> (...) [rad]."""
    w, x, y, z = np.moveaxis(np.asarray(quat_wxyz), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_of_rotation(rotation: np.ndarray) -> float:
    """Heading of a rotation matrix [rad]."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def tilt_rad(quat_wxyz: np.ndarray) -> float:
    """Angle between a frame's z axis and the world's vertical (rad)."""
    _, x, y, _ = quat_wxyz
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)
    return float(np.arccos(min(1.0, max(-1.0, cos_tilt))))


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points, counter-clockwise (Andrew's monotone chain).

    Args:
        points: (n, 2) points.

    Returns:
        (k, 2) hull vertices, counter-clockwise, no repeated first vertex.
    """
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))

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
    px, py = float(point[0]), float(point[1])
    margin = np.inf
    ax, ay = polygon[-1]
    for bx, by in polygon:
        ex, ey = bx - ax, by - ay
        # outward normal of a counter-clockwise edge: (e_y, -e_x) / |e|
        margin = min(margin, ((ax - px) * ey - (ay - py) * ex) / np.hypot(ex, ey))
        ax, ay = bx, by
    return float(margin)
