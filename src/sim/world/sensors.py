"""What the foot force/torque sensors tell: ground wrenches, CoP, ZMP.

Pure functions on arrays, used by :class:`sim.world.physics.Physics` every control tick; they write
into caller-owned buffers where a result is an array.

A MuJoCo ``force``/``torque`` sensor on a sole site reads the wrench the ankle applies to the
sole body, in the site frame, about the site. The sole body (10 g, its CoM on the site) is in
equilibrium, so the ground's wrench on it is the negative of the reading, minus its weight.
"""

from __future__ import annotations

import numpy as np

from sim.maths import zmp_on_ground  # noqa: F401 - the net ZMP is shared maths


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
    # ndarray.dot: np.matmul's BLAS call and result, with less Python around it
    rotation.dot(sensor_force, out=out[:3])
    rotation.dot(sensor_torque, out=out[3:])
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
