"""Recovery steps from standing: which foot steps, and where it lands to capture the DCM.

A standing robot whose DCM ξ has left what its ankles can hold takes a step. Under the
LIPM with the CoP held at p on the stance foot the DCM diverges as

    ξ(t) = p + (ξ_0 - p) e^{ω t}                              (capture point dynamics)

so after the weight transfer and the single support, t = t_transfer + t_single, it is at
ξ_land. The swing foot lands there, set back towards the stance foot by a share of its
own CoP box, so the DCM ends inside the new support (Pratt et al. 2006, "Capture point";
Englsberger et al. 2011). A foothold beyond the foot's reach is clamped to it; the walk's
next steps then catch the rest.

Which foot: the one on the side the DCM goes when it leaves the feet sideways (a step
of the other foot would cross); otherwise, forward or backward, the less loaded one, as
its weight is the quicker to shift.
"""

from dataclasses import dataclass

import numpy as np

from sim.planner.steps import LEFT, RIGHT


@dataclass(frozen=True)
class CaptureStep:
    """A recovery step decided from the measured DCM.

    Attributes:
        swing_side: the foot that steps, ``LEFT`` or ``RIGHT``.
        target_xy: (2,) where it lands, world frame [m].
        dcm_at_landing_xy: (2,) the DCM predicted at its landing, world frame [m].
    """

    swing_side: int
    target_xy: np.ndarray
    dcm_at_landing_xy: np.ndarray


def feet_frame(feet_xy_yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The frame between two feet: origin (2,) at their centres' mean, rotation (2, 2) by their mean yaw."""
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


def capture_step(
    swing_side: int,
    dcm_xy: np.ndarray,
    feet_xy_yaw: np.ndarray,
    omega: float,
    time_to_land_s: float,
    cop_half_extents_m: tuple[float, float],
    reach_m: tuple[float, float, float, float],
    set_back: float = 0.5,
) -> CaptureStep:
    """Where ``swing_side`` lands to capture the DCM, ``time_to_land_s`` from now.

    Args:
        swing_side: the stepping foot.
        dcm_xy: (2,) the measured DCM, world frame [m].
        feet_xy_yaw: (2, 3) the feet (x, y, yaw), indexed by side.
        omega: the LIPM's natural frequency [1/s].
        time_to_land_s: transfer and single support left before the foot lands [s].
        cop_half_extents_m: half length and half width of a foot's CoP box [m].
        reach_m: (back, forward, inner, outer) bounds of the landing in the stance foot's
            frame: x in [-back, forward], |y| in [inner, outer] on the swing side [m].
        set_back: share of the CoP box the foothold is set back from the predicted DCM
            towards the stance foot, so the DCM lands inside the new support (0: on the
            foot's centre).
    """
    stance = feet_xy_yaw[1 - swing_side]
    c, s = np.cos(stance[2]), np.sin(stance[2])
    rotation = np.array([[c, -s], [s, c]])
    local = (dcm_xy - stance[:2]) @ rotation
    half = np.asarray(cop_half_extents_m)
    cop = np.clip(local, -half, half)  # the stance CoP nearest to the DCM
    xi_land = cop + (local - cop) * np.exp(omega * max(0.0, time_to_land_s))
    away = xi_land - cop
    norm = float(np.linalg.norm(away))
    target = xi_land - (set_back * half * away / norm if norm > 1e-9 else 0.0)
    back, forward, inner, outer = reach_m
    sign = 1.0 if swing_side == LEFT else -1.0
    target[0] = np.clip(target[0], -back, forward)
    target[1] = sign * np.clip(sign * target[1], inner, outer)
    return CaptureStep(
        swing_side,
        stance[:2] + rotation @ target,
        stance[:2] + rotation @ xi_land,
    )

