"""Plain numpy geometry for the 3D scene: sole rectangles, support polygons, base attitude.

Everything is in the world frame, z up, SI units; quaternions are w-x-y-z as in the
trajectory NPZ (rerun wants x-y-z-w: :func:`xyzw`).
"""

import numpy as np

from sim import maths

#: Lift of ground drawings above the floor, so they are not hidden in it [m].
GROUND_LIFT_M = 1e-3


def rectangles(
    centres_xy: np.ndarray, yaws_rad: np.ndarray, half_extents_m: tuple[float, float]
) -> np.ndarray:
    """Closed outlines of yawed rectangles on the ground.

    Args:
        centres_xy: (k, 2) rectangle centres [m].
        yaws_rad: (k,) rotation about z of each rectangle [rad].
        half_extents_m: half length (along the yawed x axis) and half width [m].

    Returns:
        (k, 5, 3) corners, the first repeated last, at z = GROUND_LIFT_M.
    """
    hx, hy = half_extents_m
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
    cos, sin = np.cos(yaws_rad)[:, None], np.sin(yaws_rad)[:, None]
    x = centres_xy[:, None, 0] + cos * local[:, 0] - sin * local[:, 1]
    y = centres_xy[:, None, 1] + sin * local[:, 0] + cos * local[:, 1]
    return np.stack([x, y, np.full_like(x, GROUND_LIFT_M)], axis=-1)


def convex_hull(points_xy: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull of 2D points (Andrew's monotone chain), closed."""
    pts = sorted(set(map(tuple, np.round(points_xy, 12).tolist())))
    if len(pts) < 3:
        return np.array(pts + pts[:1])

    def half(points):
        chain = []
        for px, py in points:
            while len(chain) >= 2:
                (ax, ay), (bx, by) = chain[-2], chain[-1]
                if (bx - ax) * (py - ay) - (by - ay) * (px - ax) > 1e-15:
                    break
                chain.pop()
            chain.append((px, py))
        return chain

    lower, upper = half(pts), half(pts[::-1])
    hull = lower[:-1] + upper[:-1]
    return np.array(hull + hull[:1])


def support_polygon(feet_xyyaw: np.ndarray, half_extents_m: tuple[float, float]) -> np.ndarray:
    """The CoP region over the feet in contact: one foot's box, or the hull of both.

    Args:
        feet_xyyaw: (m, 3) x, y, yaw of the feet in contact (m = 1 or 2).
        half_extents_m: the CoP box around a foot centre (SupportPolygon.half_extents_m).

    Returns:
        (p, 3) closed outline at z = GROUND_LIFT_M.
    """
    corners = rectangles(feet_xyyaw[:, :2], feet_xyyaw[:, 2], half_extents_m)[:, :4, :2]
    hull = convex_hull(corners.reshape(-1, 2))
    return np.column_stack([hull, np.full(len(hull), GROUND_LIFT_M)])


def feet_over_time(t_s: np.ndarray, footsteps: np.ndarray, sides: np.ndarray) -> np.ndarray:
    """Index into ``footsteps`` of the foothold each foot stands on (or last stood on).

    Args:
        t_s: (n,) times [s].
        footsteps: (k, 4) t_land, x, y, yaw of the landed footholds.
        sides: (k,) side of each foothold (0 left, 1 right, as in sim.planner.steps).

    Returns:
        (n, 2) indices for the left and the right foot; -1 before a foot has landed.
    """
    index = np.full((len(t_s), 2), -1, dtype=np.int64)
    for side in (0, 1):
        rows = np.flatnonzero(sides == side)
        if rows.size == 0:
            continue
        rows = rows[np.argsort(footsteps[rows, 0], kind="stable")]
        found = np.searchsorted(footsteps[rows, 0], t_s + 1e-9, side="right") - 1
        index[:, side] = np.where(found >= 0, rows[np.clip(found, 0, None)], -1)
    return index


def change_points(keys: np.ndarray) -> np.ndarray:
    """Row indices where a (n, m) integer key differs from the previous row (0 included)."""
    if len(keys) == 0:
        return np.zeros(0, dtype=np.int64)
    changed = np.any(keys[1:] != keys[:-1], axis=1)
    return np.concatenate([[0], np.flatnonzero(changed) + 1])


def xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """Quaternions reordered from w-x-y-z to x-y-z-w."""
    return np.ascontiguousarray(quat_wxyz[..., [1, 2, 3, 0]])


def tilt_rad(quat_wxyz: np.ndarray) -> np.ndarray:
    """Angle between the body z axis and the world z axis [rad]."""
    qx, qy = quat_wxyz[..., 1], quat_wxyz[..., 2]
    return np.arccos(np.clip(1.0 - 2.0 * (qx**2 + qy**2), -1.0, 1.0))


yaw_rad = maths.yaw_rad  # the stack's one quaternion-to-heading
