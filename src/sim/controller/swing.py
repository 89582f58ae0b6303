"""Swing-foot trajectories: lift, travel, land flat at zero velocity, retargetable.

Horizontally (x, y, yaw) the foot follows a quintic from its current reference state to
the target foothold, re-planned whenever the MPC moves the target, so the reference
stays smooth (continuous position, velocity and acceleration). It stays still for a
short time after lift-off and before touchdown, so it leaves and meets the ground
vertically. Vertically it follows a bell (4 s (1 - s))³ of the single-support phase s:
zero velocity and acceleration at lift-off and touchdown.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SwingConfig:
    """Shape of a swing.

    Attributes:
        apex_m: lift height at mid-swing [m], high enough that the toes clear the ground.
        flat_s: time held still horizontally after lift-off and before touchdown [s].
    """

    apex_m: float = 0.05
    flat_s: float = 0.05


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


class SwingFoot:
    """One swing, from lift-off to touchdown; (x, y, yaw) horizontally and z vertically."""

    def __init__(self, config: SwingConfig, lift_s: float, land_s: float, start: np.ndarray):
        self.config = config
        self.lift_s = lift_s
        self.land_s = land_s
        self.target = np.array(start, dtype=float)
        self._start = np.array(start, dtype=float)
        self._t0 = lift_s + config.flat_s
        self._coefficients = None
        self._move_until = land_s - config.flat_s

    def retarget(self, t: float, target: np.ndarray) -> None:
        """Aim the foot at a new foothold (x, y, yaw) from time t on."""
        target = np.asarray(target, dtype=float)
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
        if self._coefficients is None or t <= self._t0:
            if self._coefficients is None:
                return self._start.copy(), zero, zero
            return evaluate(self._coefficients, 0.0)
        t = min(t, self._move_until)
        return evaluate(self._coefficients, t - self._t0)

    def height(self, t: float) -> tuple[float, float]:
        """Sole height [m] and vertical velocity [m/s] at t."""
        duration = self.land_s - self.lift_s
        s = np.clip((t - self.lift_s) / duration, 0.0, 1.0)
        bell = 4.0 * s * (1.0 - s)
        z = self.config.apex_m * bell**3
        dz = self.config.apex_m * 3.0 * bell**2 * 4.0 * (1.0 - 2.0 * s) / duration
        return float(z), float(dz)
