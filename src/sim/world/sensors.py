"""What the foot force/torque sensors tell: ground wrenches, CoP, ZMP.

Pure functions on arrays, used by :class:`sim.world.physics.Physics` every control tick; they write
into caller-owned buffers where a result is an array.

A MuJoCo ``force``/``torque`` sensor on a sole site reads the wrench the ankle applies to the
sole body, in the site frame, about the site. The sole body (10 g, its CoM on the site) is in
equilibrium, so the ground's wrench on it is the negative of the reading, minus its weight.
"""

from __future__ import annotations

import numpy as np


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
