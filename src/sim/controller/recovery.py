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

from dataclasses import replace

import numpy as np

from sim.controller.config import ControlConfig
from sim.planner.config import MpcWeights
from sim.planner.constraints import FootHull
from sim.planner.steps import LEFT, RIGHT


def capture_hull(hull: FootHull, control: ControlConfig) -> FootHull:
    """The capture walk's foot hull: the gait's ``hull`` reaching further while it lasts.

    Forward by ``recovery_reach_scale``, back by ``recovery_backward_scale`` (0: the
    forward scale), the widest stance by ``recovery_width_scale``.
    """
    scale = control.recovery_reach_scale
    backward = control.recovery_backward_scale or scale
    return replace(
        hull,
        forward_max_m=scale * hull.forward_max_m,
        forward_min_m=backward * hull.forward_min_m,
        width_max_m=control.recovery_width_scale * hull.width_max_m,
    )


def capture_weights(weights: MpcWeights, control: ControlConfig) -> MpcWeights:
    """The capture walk's cost weights: the gait's ``weights`` with the capture keys'.

    The CoM velocity weights scaled by ``recovery_velocity_weight_scale``; the CoP
    centring weight β (walking and at rest alike) ``recovery_cop_weight`` unless 0.
    """
    speed = control.recovery_velocity_weight_scale
    weights = replace(
        weights, velocity=speed * weights.velocity, mean_velocity=speed * weights.mean_velocity
    )
    if control.recovery_cop_weight > 0.0:
        beta = control.recovery_cop_weight
        weights = replace(weights, cop=beta, cop_at_rest=beta)
    return weights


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
