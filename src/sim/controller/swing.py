"""Swing-foot trajectories: lift, travel, land flat at zero velocity, retargetable.

Horizontally (x, y, yaw) the foot follows a quintic from its current reference state to
the target foothold, re-planned whenever the MPC moves the target, so the reference
stays smooth (continuous position, velocity and acceleration). It stays still for a
short time after lift-off and before touchdown, so it leaves and meets the ground
vertically. Vertically it follows a bell (4 s (1 - s))³ of the single-support phase s:
zero velocity and acceleration at lift-off and touchdown.

Landing is on contact, not by the clock: :meth:`SwingFoot.touch_down` freezes the foot
where its reference is when the sole feels the ground (early or late), and past the
planned land time a foot that has felt nothing keeps descending, at a bounded speed, to a
bounded depth below the planned ground.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SwingConfig:
    """Shape of a swing.

    Attributes:
        apex_m: lift height at mid-swing [m], high enough that the toes clear the ground.
        flat_s: time held still horizontally after lift-off and before touchdown [s].
        arm_phase: contact is looked for only from this phase of the single support on
            (0.5: the apex), so the load still on the sole at lift-off is not taken for a
            touchdown.
        late_speed_m_s: a foot still in the air at the planned land time keeps descending
            at this speed, reached over ``late_ramp_s``: slow enough that the impact on
            an unexpectedly low floor stays gentle.
        late_ramp_s: time over which the late descent reaches its speed, so the
            reference's velocity stays continuous [s].
        late_depth_m: the late descent stops this far below the planned ground [m].
    """

    apex_m: float = 0.05
    flat_s: float = 0.05
    arm_phase: float = 0.5
    late_speed_m_s: float = 0.1
    late_ramp_s: float = 0.02
    late_depth_m: float = 0.02


def quintic(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, duration_s: float):
    """Coefficients (6, d) of the quintic from (p0, v0, a0) to (p1, 0, 0) over duration_s."""
    t = duration_s
    d = p1 - p0
    c3 = (20 * d - (12 * v0 + 3 * a0 * t) * t) / (2 * t**3)
    c4 = (-30 * d + (16 * v0 + 3 * a0 * t) * t) / (2 * t**4)
    c5 = (12 * d - (6 * v0 + a0 * t) * t) / (2 * t**5)
    return np.stack([p0, v0, a0 / 2.0, c3, c4, c5])


def evaluate(coefficients: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of a polynomial (ascending coefficients) at t."""
    c = coefficients
    powers = t ** np.arange(6)
    pos = powers @ c
    vel = (np.arange(1, 6) * powers[:5]) @ c[1:]
    acc = (np.array([2.0, 6.0, 12.0, 20.0]) * powers[:4]) @ c[2:]
    return pos, vel, acc


def smoothstep(s: float) -> tuple[float, float]:
    """10 s³ - 15 s⁴ + 6 s⁵ on [0, 1] and its derivative: 0 to 1, flat at both ends."""
    s = min(1.0, max(0.0, s))
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2


class SwingFoot:
    """One swing, from lift-off to touchdown; (x, y, yaw) horizontally and z vertically.

    Args:
        config: the swing's shape.
        lift_s: planned lift-off time [s].
        land_s: planned touchdown time [s].
        start: (x, y, yaw) of the foothold it leaves.
        start_height_m: sole height it leaves from [m] (not 0 after a landing on contact
            above or below the planned ground); blended to the planned ground (0) by
            touchdown.
    """

    def __init__(
        self,
        config: SwingConfig,
        lift_s: float,
        land_s: float,
        start: np.ndarray,
        start_height_m: float = 0.0,
    ):
        self.config = config
        self.lift_s = lift_s
        self.land_s = land_s
        self.start_height_m = float(start_height_m)
        self.touchdown_s: float | None = None  # when the sole felt the ground (None: not yet)
        self._frozen: tuple[np.ndarray, float] | None = None  # (x, y, yaw), z at touchdown
        self.target = np.array(start, dtype=float)
        self._start = np.array(start, dtype=float)
        self._t0 = lift_s + config.flat_s
        self._coefficients = None
        self._move_until = land_s - config.flat_s

    def retarget(self, t: float, target: np.ndarray) -> None:
        """Aim the foot at a new foothold (x, y, yaw) from time t on."""
        target = np.asarray(target, dtype=float)
        if self._frozen is not None:
            return  # on the ground: it stays where it landed
        if np.array_equal(target, self.target) and self._coefficients is not None:
            return
        t0 = max(t, self.lift_s + self.config.flat_s)
        if t0 >= self._move_until - 1e-6:
            return  # too late to move: land where the foot is heading
        p, v, a = self.horizontal(t0)
        self._coefficients = quintic(p, v, a, target, self._move_until - t0)
        self._t0 = t0
        self.target = target

    def horizontal(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, yaw) reference, its velocity and acceleration at t."""
        zero = np.zeros(3)
        if self._frozen is not None:
            return self._frozen[0].copy(), zero, zero
        if self._coefficients is None or t <= self._t0:
            if self._coefficients is None:
                return self._start.copy(), zero, zero
            return evaluate(self._coefficients, 0.0)
        t = min(t, self._move_until)
        return evaluate(self._coefficients, t - self._t0)

    def height(self, t: float) -> tuple[float, float]:
        """Sole height [m] and vertical velocity [m/s] at t.

        The bell up to the planned land time (plus the blend from the start height);
        after it, while no contact has stopped the foot, the late descent: speed
        ``late_speed_m_s`` reached with constant deceleration over ``late_ramp_s``, down
        to ``late_depth_m`` below the planned ground.
        """
        cfg = self.config
        if self._frozen is not None:
            return self._frozen[1], 0.0
        if t > self.land_s:
            return self._late_descent(t - self.land_s)
        duration = self.land_s - self.lift_s
        s = np.clip((t - self.lift_s) / duration, 0.0, 1.0)
        bell = 4.0 * s * (1.0 - s)
        z = cfg.apex_m * bell**3
        dz = cfg.apex_m * 3.0 * bell**2 * 4.0 * (1.0 - 2.0 * s) / duration
        if self.start_height_m != 0.0:
            blend, rate = smoothstep(float(s))
            z += self.start_height_m * (1.0 - blend)
            dz -= self.start_height_m * rate / duration
        return float(z), float(dz)

    def phase(self, t: float) -> float:
        """Phase of the single support at t: 0 at lift-off, 1 at the planned land time."""
        return (t - self.lift_s) / (self.land_s - self.lift_s)

    def touch_down(self, t: float) -> None:
        """The sole felt the ground at t: freeze the reference where it is from now on."""
        if self._frozen is None:
            pose, _, _ = self.horizontal(t)
            z, _ = self.height(t)
            self._frozen = (pose, z)
            self.touchdown_s = t

    def _late_descent(self, tau_s: float) -> tuple[float, float]:
        """Height [m] and vertical velocity [m/s] tau_s after the planned land time.

        A trapezoidal velocity: up to ``late_speed_m_s`` over ``late_ramp_s``, then down to
        rest over ``late_ramp_s`` again, at ``late_depth_m`` below the planned ground.
        """
        cfg = self.config
        speed, ramp, depth = cfg.late_speed_m_s, cfg.late_ramp_s, cfg.late_depth_m
        ramp = min(ramp, depth / speed)  # a bound shallower than both ramps: no cruise
        accel_m = 0.5 * speed * ramp  # depth covered by each ramp
        stop_s = ramp + (depth - 2.0 * accel_m) / speed  # start of the deceleration
        if tau_s < ramp:
            return -0.5 * speed * tau_s * tau_s / ramp, -speed * tau_s / ramp
        if tau_s < stop_s:
            return -accel_m - speed * (tau_s - ramp), -speed
        tau_s = min(tau_s - stop_s, ramp)
        z = -(depth - accel_m) - speed * tau_s + 0.5 * speed * tau_s * tau_s / ramp
        return float(z), -speed * (1.0 - tau_s / ramp)
