"""A pushed robot's stance sole modelled as tilted as it is, so the IK's upright is the world's.

Pushed forward or backward at mid swing, the robot rotates as a whole over its stance
sole's toe (heel): the stance sole pitches 0.08 rad within 0.1 s. The IK's model keeps
that sole flat, so its upright torso is pitched by the sole's tilt in the world, and so is
every target it places relative to the stance leg. This module measures the stance sole's
tilt (the estimator's, against what the IK is asked for) and adds ``gain`` of it to the
stance sole's IK target, so the IK's model stands on the sole as it really is and the
torso task brings the body back upright in the world.

Only while a pushed swing is in the air (its foothold moved by a DCM error, and the step
after an early landing) and for ``hold_s`` after it touched down (the new stance foot,
landed with the body still pitched) is a stance sole followed, so an unpushed walk is
unchanged.
"""

import math

from sim.controller.config import ControlConfig

#: time constant of the measured tilt error's low-pass [s]
FILTER_S = 0.01
#: the largest tilt offset, per axis [rad]
MAX_TILT_RAD = 0.25
#: once no foot is followed, the offsets go back to 0 with this time constant [s]
LEAK_S = 0.1


class StanceAttitude:
    """Per tick, each followed stance sole's roll and pitch offsets from its measured tilt.

    Args:
        gain: share of the measured tilt error (measured minus commanded) added to the
            stance sole's IK target (0: off; 1: all of it).
        hold_s: after a pushed swing touches down, the feet on the ground are followed
            this much longer [s].
        filter_s: time constant of the tilt error's low-pass [s].
        max_rad: the largest offset, per axis [rad].
        leak_s: the offsets' return to 0 when nothing is followed [s].
        dt_s: the tick [s].
        roll: the roll is followed too (False: pitch only).
    """

    def __init__(
        self,
        gain: float,
        hold_s: float,
        filter_s: float,
        max_rad: float,
        leak_s: float,
        dt_s: float,
        roll: bool = False,
    ):
        self.gain = gain
        self.hold_s = hold_s
        self.dt_s = dt_s
        self.max_rad = max_rad
        self.max_roll_rad = max_rad if roll else 0.0
        self._alpha = 1.0 - math.exp(-dt_s / filter_s) if filter_s > 0.0 else 1.0
        self._leak = 1.0 - math.exp(-dt_s / leak_s) if leak_s > 0.0 else 1.0
        #: the offsets now, per side (left, right): roll, pitch [rad]
        self.offsets = [[0.0, 0.0], [0.0, 0.0]]
        self._since_s = math.inf  # time since the last pushed swing's tick

    @property
    def active(self) -> bool:
        """Some offset is not 0 (the IK targets need them)."""
        return any(any(o) for o in self.offsets)

    def update(
        self,
        pushed_swing: int,
        stance: tuple[bool, bool],
        measured: list[list[float]],
        commanded: list[list[float]],
    ) -> list[list[float]]:
        """Both sides' (roll, pitch) offsets this tick.

        Args:
            pushed_swing: the pushed swing foot's side, or -1 (none).
            stance: each foot is on the ground (left, right).
            measured: each sole's measured roll, pitch [rad], world frame.
            commanded: what the IK is asked for without these offsets [rad].
        """
        self._since_s = 0.0 if pushed_swing >= 0 else self._since_s + self.dt_s
        following = self._since_s <= self.hold_s
        limits = (self.max_roll_rad, self.max_rad)
        for s in (0, 1):
            offsets = self.offsets[s]
            if not following or not stance[s] or s == pushed_swing:
                self.offsets[s] = [o - self._leak * o if abs(o) > 1e-9 else 0.0 for o in offsets]
                continue
            for i in range(2):
                error = measured[s][i] - commanded[s][i]
                target = min(limits[i], max(-limits[i], self.gain * error))
                offsets[i] += self._alpha * (target - offsets[i])
        return self.offsets


def stance_attitude(control: ControlConfig, dt_s: float) -> StanceAttitude | None:
    """The stance-sole following ``control`` asks for, or None (``stance_attitude_gain`` = 0)."""
    if control.stance_attitude_gain <= 0.0:
        return None
    return StanceAttitude(
        control.stance_attitude_gain,
        control.stance_attitude_hold_s,
        FILTER_S,
        MAX_TILT_RAD,
        LEAK_S,
        dt_s,
        control.stance_attitude_roll,
    )


def stance_offsets(attitude: StanceAttitude, interpolator, estimator, correction, touching):
    """Both sides' (roll, pitch) offsets this tick, or None when all are 0."""
    measured = estimator.sole_tilts.tolist()
    commanded = correction.foot_tilt.tolist()
    stance = (bool(touching[0]), bool(touching[1]))
    attitude.update(interpolator.pushed_swing_side(), stance, measured, commanded)
    return attitude.offsets if attitude.active else None
