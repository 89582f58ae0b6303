"""Swing-foot trajectories: lift, travel, land flat at zero velocity, retargetable.

Horizontally (x, y, yaw) the foot follows a quintic from its current reference state to
the target foothold, re-planned whenever the MPC moves the target, so the reference
stays smooth (continuous position, velocity and acceleration). It stays still for a
short time after lift-off and before touchdown, so it leaves and meets the ground
vertically. Vertically it follows a bell (4 s (1 - s))³ of the single-support phase s,
plus a landing term v T s⁴ (1 - s) (v: ``late_speed_m_s``, T: the single support), so the
foot reaches the planned ground at its land time still descending at v instead of
creeping flat onto it: with the bell alone the reference is within a few mm of the floor
for its last ~65 ms, and a foot that tracks it a little low touches down that early.

Landing is on contact, not by the clock: :meth:`SwingFoot.touch_down` freezes the foot
where its reference is when the sole feels the ground (early or late), and past the planned land
time a foot that has felt nothing keeps descending at the landing speed, to a bounded
depth below the planned ground. A foot frozen above the planned ground (early, tracking
its reference a little low) is blended down to it by its planned land time, so no height
step is left for the stance that follows.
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
        arm_distance_m: before the planned land time, contact is a touchdown only with the
            measured sole within this horizontal distance of its target [m]. A foot put
            down short of a step the stabiliser moved outward after a push is dragged on
            toward it by the clock, as without landing on contact: stopping it there
            threw the step adjustment away and the robot fell (the 300 N push test).
        late_speed_m_s: the swing meets the planned ground at its land time descending at
            this speed, and a foot still in the air then keeps descending at it [m/s]:
            fast enough that the foot is not skimming the floor for long before the land
            time (so it touches down near it), slow enough that the impact stays gentle
            (and the three ticks of contact debounce cost 0.3 mm).
        late_cruise_m_s: past its planned land time a foot that has felt nothing speeds up
            from ``late_speed_m_s`` to this over ``late_ramp_s`` [m/s]: the ground is lower
            than planned (a floor step down, a slope down), and at ``late_speed_m_s`` a
            foot 2 cm short of it was still in the air when the other foot lifted, 0.1 s
            later, and the robot dropped onto it.
        late_ramp_s: time over which the late descent speeds up, and over which it comes
            to rest at its bound [s].
        late_depth_m: the late descent stops this far below the planned ground [m].
        higher_ground_m: a foot that touched down with its sole measured more than this
            above the planned ground has met higher ground (a floor step, a slope), not
            its own compliance (a few mm): it stands where it stopped [m].
        early_height_power: a swing whose landing a retime brings sooner follows its
            height profile from the retime on at the phase s_r + (1 - s_r) τᵖ (τ: the
            fraction of the time left then, p this power), so it stays up while the
            re-planned horizontal travel is under way and comes down in the last part:
            pushed outward, the sped-up profile brought the foot down with 4 cm of its
            sideways travel still to go. 1: the profile is only sped up.
    """

    apex_m: float = 0.05
    flat_s: float = 0.05
    arm_phase: float = 0.5
    arm_distance_m: float = 0.015
    late_speed_m_s: float = 0.1
    late_cruise_m_s: float = 0.3
    late_ramp_s: float = 0.02
    late_depth_m: float = 0.04
    higher_ground_m: float = 0.005
    early_height_power: float = 1.0


def quintic(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, p1: np.ndarray, duration_s: float):
    """Coefficients (6, d) of the quintic from (p0, v0, a0) to (p1, 0, 0) over duration_s."""
    t = duration_s
    d = p1 - p0
    c3 = (20 * d - (12 * v0 + 3 * a0 * t) * t) / (2 * t**3)
    c4 = (-30 * d + (16 * v0 + 3 * a0 * t) * t) / (2 * t**4)
    c5 = (12 * d - (6 * v0 + a0 * t) * t) / (2 * t**5)
    return np.stack([p0, v0, a0 / 2.0, c3, c4, c5])


_EXPONENTS = np.arange(6)  # of t in a quintic, ascending
_SECOND_DERIVATIVE_FACTORS = np.array([2.0, 6.0, 12.0, 20.0])  # k (k - 1), k = 2..5


def evaluate(coefficients: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration of a polynomial (ascending coefficients) at t."""
    c = coefficients
    powers = t**_EXPONENTS
    pos, vel = _position_velocity(c, powers)
    acc = (_SECOND_DERIVATIVE_FACTORS * powers[:4]).dot(c[2:])
    return pos, vel, acc


def _position_velocity(c: np.ndarray, powers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of a polynomial ``c`` from the powers (1, t, ..., t⁵)."""
    pos = powers.dot(c)  # ndarray.dot: the BLAS call of @, with less Python around it
    vel = (_EXPONENTS[1:] * powers[:5]).dot(c[1:])
    return pos, vel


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
        self.on_higher_ground = False  # it touched down well above the planned ground
        self._frozen: tuple[np.ndarray, float] | None = None  # (x, y, yaw), z at touchdown
        self._landing_m = config.late_speed_m_s * (land_s - lift_s)  # v T of the landing term
        self.target = np.array(start, dtype=float)
        self._start = np.array(start, dtype=float)
        self._t0 = lift_s + config.flat_s
        self._coefficients = None
        self._move_until = land_s - config.flat_s
        # the phase s(t) runs from (t_w, s_w) to (land_s, 1): (lift_s, 0) until retimed
        self._warp = (lift_s, 0.0)
        # the height profile's phase: from (t_h, s_h) to (land_s, 1) as τᵖ (p: 1 unless
        # a retime brought the landing sooner, ``early_height_power``)
        self._height_warp = (lift_s, 0.0, 1.0)
        self._height_held = False

    def retime(self, t: float, land_s: float) -> None:
        """Land at ``land_s`` instead (step timing adaptation), re-planned from time t.

        The phase of the single support from t on runs to 1 at the new land time, so the
        height profile is sped up or slowed down from where it is, continuously; the
        horizontal quintic is re-planned from the foot's current state to end
        ``flat_s`` before the new land time. No effect once the foot has touched down.
        """
        if self._frozen is not None or land_s == self.land_s:
            return
        s_now = self.phase(t)
        sooner = land_s < self.land_s
        if t > self.lift_s:
            s_height, _ = self._height_phase(t)
            power = self.config.early_height_power if sooner else 1.0
            self._height_warp = (t, min(max(s_height, 0.0), 1.0), power)
            self._height_held = self._height_held or power != 1.0
        self._warp = (t, min(max(s_now, 0.0), 1.0)) if t > self.lift_s else (self.lift_s, 0.0)
        self.land_s = land_s
        move_until = land_s - self.config.flat_s
        t0 = max(t, self.lift_s + self.config.flat_s)
        if self._coefficients is not None and t0 < move_until - 1e-6:
            p, v, a = self.horizontal(t0)
            self._coefficients = quintic(p, v, a, self.target, move_until - t0)
            self._t0 = t0
        self._move_until = move_until

    def retarget(self, t: float, target: np.ndarray) -> None:
        """Aim the foot at a new foothold (x, y, yaw) from time t on."""
        # a copy: the caller's row (the walker's footholds) may be written in place later
        target = np.array(target, dtype=float)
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

    def horizontal_rate(self, t: float) -> tuple[list[float], list[float]]:
        """(x, y, yaw) reference and its velocity at t, as floats: :meth:`horizontal` at 1 kHz."""
        if self._frozen is not None:
            return self._frozen[0].tolist(), [0.0, 0.0, 0.0]
        if self._coefficients is None:
            return self._start.tolist(), [0.0, 0.0, 0.0]
        tau_s = 0.0 if t <= self._t0 else min(t, self._move_until) - self._t0
        pos, vel = _position_velocity(self._coefficients, tau_s**_EXPONENTS)
        return pos.tolist(), vel.tolist()

    def height(self, t: float) -> tuple[float, float]:
        """Sole height [m] and vertical velocity [m/s] at t.

        The bell and the landing term up to the planned land time (plus the blend from
        the start height); after it, while no contact has stopped the foot, the late
        descent: on at ``late_speed_m_s``, then to rest over ``late_ramp_s`` at
        ``late_depth_m`` below the planned ground. Once touched down: where it stopped, or
        if that was above the planned ground and not on higher ground (:meth:`touch_down`),
        blended down to it by the planned land time.
        """
        cfg = self.config
        if self._frozen is not None:
            z = self._frozen[1]
            if z <= 0.0 or self.on_higher_ground or self.touchdown_s >= self.land_s:
                return z, 0.0
            window = self.land_s - self.touchdown_s
            blend, rate = smoothstep((t - self.touchdown_s) / window)
            return z * (1.0 - blend), -z * rate / window
        if t > self.land_s:
            return self._late_descent(t - self.land_s)
        if self._height_held:
            s, rate = self._height_phase(t)  # rate: ds/dt
            span = 1.0 / rate if rate > 0.0 else np.inf
        else:
            s = self.phase(t)
            span = self._phase_span()  # dt/ds: the single support's duration unless retimed
        s = min(1.0, max(0.0, s))
        # the landing term's slope at land, -v unless retimed (then v times the speed-up)
        landing = cfg.late_speed_m_s if self._warp[1] == 0.0 else self._landing_m / span
        bell = 4.0 * s * (1.0 - s)
        z = cfg.apex_m * bell**3
        dz = cfg.apex_m * 3.0 * bell**2 * 4.0 * (1.0 - 2.0 * s) / span
        # landing term v T s⁴ (1 - s): 0 with zero slope at lift-off, 0 with slope -v at land
        z += self._landing_m * s**4 * (1.0 - s)
        dz += landing * s**3 * (4.0 - 5.0 * s)
        if self.start_height_m != 0.0:
            blend, rate = smoothstep(s)
            z += self.start_height_m * (1.0 - blend)
            dz -= self.start_height_m * rate / span
        return float(z), float(dz)

    def _height_phase(self, t: float) -> tuple[float, float]:
        """The height profile's phase at t and its rate [1/s].

        :meth:`phase` until a retime brings the landing sooner with ``early_height_power``
        above 1; from then on s_r + (1 - s_r) τᵖ from that retime's (t_r, s_r).
        """
        if not self._height_held:
            return self.phase(t), 1.0 / self._phase_span()
        t_h, s_h, power = self._height_warp
        left_s = self.land_s - t_h
        tau = min(1.0, max(0.0, (t - t_h) / left_s))
        return s_h + (1.0 - s_h) * tau**power, (1.0 - s_h) * power * tau ** (power - 1.0) / left_s

    def phase(self, t: float) -> float:
        """Phase of the single support at t: 0 at lift-off, 1 at the planned land time."""
        t_w, s_w = self._warp
        return s_w + (t - t_w) / self._phase_span()

    def _phase_span(self) -> float:
        """dt/ds of the phase [s]: constant from lift-off (or the last retime) to land."""
        t_w, s_w = self._warp
        return (self.land_s - t_w) / (1.0 - s_w)

    def touch_down(self, t: float, sole_height_m: float | None = None) -> None:
        """The sole felt the ground at t: freeze the foot where its reference is from now on.

        The reference, not the measured sole: a foot that lags its reference (sideways
        steps lag by 5-10 mm) would otherwise keep that shortfall, and the sidewalk's
        steps came out short (velocity error -1.8 % → -5.0 %).

        Args:
            t: time [s].
            sole_height_m: the sole's measured height then [m] (None: its reference's).
                More than ``higher_ground_m`` up, the foot is on higher ground: it is
                not lowered to the planned ground.
        """
        if self._frozen is None:
            pose, _, _ = self.horizontal(t)
            z, _ = self.height(t)
            measured = z if sole_height_m is None else sole_height_m
            self.on_higher_ground = measured > self.config.higher_ground_m
            self._frozen = (pose, z)
            self.touchdown_s = t

    @property
    def landed_pose(self) -> np.ndarray | None:
        """(x, y, yaw) where the foot touched down, or None if it has not."""
        return None if self._frozen is None else self._frozen[0].copy()

    def _late_descent(self, tau_s: float) -> tuple[float, float]:
        """Height [m] and vertical velocity [m/s] tau_s after the planned land time.

        From ``late_speed_m_s`` (the speed the swing met the planned ground with) up to
        ``late_cruise_m_s`` over ``late_ramp_s``, on at it, then to rest with constant
        deceleration over ``late_ramp_s``, at ``late_depth_m`` below the planned ground.
        A bound too shallow for the speed-up: on at ``late_speed_m_s`` alone.
        """
        cfg = self.config
        start, depth, ramp = cfg.late_speed_m_s, cfg.late_depth_m, cfg.late_ramp_s
        speed = max(start, cfg.late_cruise_m_s)
        speed_up_m = 0.5 * (start + speed) * ramp
        if speed_up_m + 0.5 * speed * ramp > depth:
            speed, speed_up_m = start, start * min(ramp, depth / start)
            ramp = min(ramp, 2.0 * depth / speed)  # a bound too shallow: no cruise
        accel = (speed - start) / ramp
        if tau_s < ramp and accel > 0.0:
            return -(start * tau_s + 0.5 * accel * tau_s * tau_s), -(start + accel * tau_s)
        brake_m = 0.5 * speed * ramp  # depth covered while coming to rest
        stop_s = (depth - brake_m) / speed  # start of the deceleration, from 0 at the speed
        # the speed-up covered speed_up_m in ramp s: the cruise at speed, shifted by that
        tau_s -= (speed * ramp - speed_up_m) / speed if accel > 0.0 else 0.0
        if tau_s < stop_s:
            return -speed * tau_s, -speed
        tau_s = min(tau_s - stop_s, ramp)
        z = -(depth - brake_m) - speed * tau_s + 0.5 * speed * tau_s * tau_s / ramp
        return float(z), -speed * (1.0 - tau_s / ramp)
