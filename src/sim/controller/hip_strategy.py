"""Hip strategy across the feet: the trunk rolls towards a sideways fall the soles cannot stop.

Pushed sideways, the DCM ξ can reach the outer edge of the soles: the ankles then have
no CoP left beyond it, the robot rolls over that edge and a DCM past it runs away. A
rate of change of the angular momentum about the CoM moves the centroidal moment pivot
(CMP) away from the CoP by L̇ / (m g), so accelerating the trunk's roll towards the fall
(its top moving the way the DCM goes) pushes the CMP past the edge, for as long as the
trunk may go on accelerating; the whole-body IK, whose CoM task weighs more than its
torso task, keeps the CoM where the plan wants it while the trunk turns, so the turn is
angular momentum, not a CoM shift.

:class:`TrunkRoll` integrates that roll at 1 kHz: while the estimated DCM is within
``margin_m`` of the soles' outer lateral edge (or past it), the trunk accelerates at
m g ``shift_m`` / I towards it (I: the upper body's roll inertia about the waist), braking
in time to stop at ``max_rad``; once the DCM is back inside, it returns upright with a
critically damped response at ``return_rate_rad_s`` (a slow return moves the CMP back
by a fraction of ``shift_m``). Its output is the torso task's roll, in the frame of the
robot's heading.
"""

import math

import numpy as np

#: the upper body's roll inertia about the waist frame's x axis at half-sitting
#: (Talos: 41.6 kg above the waist, Pinocchio's composite inertia) [kg m²]
UPPER_BODY_ROLL_INERTIA_KG_M2 = 5.3


def lateral_support(
    soles: np.ndarray, in_contact: np.ndarray, heading_rad: float, half_extents_m: tuple
) -> tuple[float, float, float, float]:
    """(lo, hi, c, s): the soles' lateral span in the heading frame, and cos, sin of the heading.

    Args:
        soles: (2, 4) x, y, z, yaw of the soles [m, rad].
        in_contact: (2,) which soles are on the ground.
        heading_rad: the robot's heading (waist yaw) [rad].
        half_extents_m: (half length, half width) of a sole [m].
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    a, b = half_extents_m
    lo, hi = math.inf, -math.inf
    for side in (0, 1):
        if not in_contact[side]:
            continue
        x, y, _, yaw = soles[side]
        lateral = -s * x + c * y
        turn = yaw - heading_rad
        extent = a * abs(math.sin(turn)) + b * abs(math.cos(turn))
        lo, hi = min(lo, lateral - extent), max(hi, lateral + extent)
    return lo, hi, c, s


class TrunkRoll:
    """The trunk's roll of the hip strategy across the feet.

    Args:
        max_rad: the largest roll [rad] (0: off, the trunk stays upright).
        shift_m: the CMP shift the trunk's acceleration gives [m].
        margin_m: the roll starts once the DCM is this close to the soles' edge [m].
        return_rate_rad_s: natural frequency of the return upright [rad/s].
        weight_n: the robot's weight m g [N].
        dt_s: tick period [s].
        half_extents_m: (half length, half width) of a sole [m].
        inner_m: on one foot, a DCM this far past the sole's inner edge (beyond the
            next foothold's side, as after an outward push) starts the roll too [m]
            (inf: only the outer edge counts).

    Attributes:
        lean_rad: the trunk's lean towards the heading's left (the roll about the
            heading's x axis is its opposite) [rad].
        rate_rad_s: its rate [rad/s].
        active_s: time spent leaning towards a fall [s].
    """

    def __init__(
        self,
        max_rad: float,
        shift_m: float,
        margin_m: float,
        return_rate_rad_s: float,
        weight_n: float,
        dt_s: float,
        half_extents_m: tuple,
        inner_m: float = math.inf,
    ):
        self.max_rad = max_rad
        self.inner_m = inner_m
        self.margin_m = margin_m
        self.return_rate = return_rate_rad_s
        self.dt_s = dt_s
        self.half_extents_m = half_extents_m
        self.acceleration = weight_n * shift_m / UPPER_BODY_ROLL_INERTIA_KG_M2
        self.lean_rad = 0.0
        self.rate_rad_s = 0.0
        self.active_s = 0.0

    def update(
        self, dcm_xy: np.ndarray, soles: np.ndarray, in_contact: np.ndarray, heading_rad: float
    ) -> float:
        """One tick: the lean [rad] for the DCM ``dcm_xy`` over these soles."""
        if self.max_rad <= 0.0:
            return 0.0
        lo, hi, c, s = lateral_support(soles, in_contact, heading_rad, self.half_extents_m)
        lateral = -s * float(dcm_xy[0]) + c * float(dcm_xy[1])
        # on one foot the DCM crosses its inner edge towards the next foothold as it
        # walks: only the outer edge (the left foot's left, the right foot's right) counts
        outer_only = bool(in_contact[0]) != bool(in_contact[1])
        towards = 0.0
        if lateral > hi - self.margin_m and (not outer_only or in_contact[0]):
            towards = 1.0
        elif lateral < lo + self.margin_m and (not outer_only or in_contact[1]):
            towards = -1.0
        elif outer_only and in_contact[0] and lateral < lo - self.inner_m:
            towards = -1.0  # on the left foot, the DCM far past its inner edge
        elif outer_only and in_contact[1] and lateral > hi + self.inner_m:
            towards = 1.0
        lean, rate, alpha = self.lean_rad, self.rate_rad_s, self.acceleration
        if towards != 0.0:
            self.active_s += self.dt_s
            left = self.max_rad - towards * lean  # angle left before the limit
            moving = towards * rate
            if moving > 0.0 and moving * moving >= 2.0 * alpha * max(left, 0.0):
                accel = -towards * alpha  # brake: stop at the limit
            else:
                accel = towards * alpha
        else:
            w = self.return_rate
            accel = -w * w * lean - 2.0 * w * rate
        rate += accel * self.dt_s
        lean += rate * self.dt_s
        if abs(lean) > self.max_rad:
            lean, rate = math.copysign(self.max_rad, lean), 0.0
        self.lean_rad, self.rate_rad_s = lean, rate
        return lean
