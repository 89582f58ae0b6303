"""Recovery steps from standing: which foot steps first.

A standing robot whose DCM ξ has left what its ankles can hold steps. Under the LIPM
with the CoP held at p on the stance foot the DCM diverges as ξ(t) = p + (ξ_0 - p) e^{ω t}
(the capture point, Pratt et al. 2006), so the step must be quick and land where the DCM
will be: the walking controller plans it with the MPC from the measured CoM, whose CoP
and terminal DCM constraints do exactly that, with the foot chosen here.

Which foot: the one on the side the DCM goes when it leaves the feet sideways (a step
of the other foot would have to cross); otherwise, forward or backward, the less loaded
one, as its weight is the quicker to shift onto the other.
"""

import numpy as np

from sim.planner.steps import LEFT, RIGHT


def feet_frame(feet_xy_yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The frame between two feet: its origin (2,) and rotation (2, 2), world frame.

    The origin is the mean of the feet's centres, the axes turned by their mean yaw.
    """
    yaw = 0.5 * (feet_xy_yaw[0, 2] + feet_xy_yaw[1, 2])
    c, s = np.cos(yaw), np.sin(yaw)
    return feet_xy_yaw[:, :2].mean(axis=0), np.array([[c, -s], [s, c]])


def choose_swing_side(
    dcm_xy: np.ndarray, feet_xy_yaw: np.ndarray, normal_forces_n: np.ndarray, half_width_m: float
) -> int:
    """The foot a standing robot steps with.

    Args:
        dcm_xy: (2,) the measured DCM, world frame [m].
        feet_xy_yaw: (2, 3) the standing feet, indexed by side (``LEFT``, ``RIGHT``).
        normal_forces_n: (2,) the vertical force on each foot, indexed by side [N].
        half_width_m: half the width of what the ankles hold around a foot [m].

    Returns:
        The side whose outer edge the DCM is beyond, or the less loaded foot.
    """
    origin, rotation = feet_frame(feet_xy_yaw)
    lateral = float(((dcm_xy - origin) @ rotation)[1])
    left_y = float(((feet_xy_yaw[LEFT, :2] - origin) @ rotation)[1])
    if abs(lateral) > abs(left_y) + half_width_m:
        return LEFT if (lateral > 0) == (left_y > 0) else RIGHT
    return LEFT if normal_forces_n[LEFT] < normal_forces_n[RIGHT] else RIGHT
