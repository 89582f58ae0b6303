"""A pushed swing foot held level and at its height in the world, not in the IK's model.

Pushed forward or backward at mid swing, the robot rotates as a whole over its stance
sole's toe (heel): 0.13 rad of base pitch 0.2 s after a 0.675 m/s forward push. The IK
knows nothing of that rotation (its model's torso stays upright, its stance sole flat),
so the real swing foot turns with the body, toe down (heel down) by the body's pitch and
1-2 cm below its reference, meets the ground 0.15-0.2 s early and short of its target,
and lands on its toe, where it stays while the body goes on rotating; the next step,
lifted with the body pitched 0.2 rad, meets the ground early and short too.

This module measures the rotation of the IK's frame against the world at the swing foot
(the sole's measured tilt and height against what the IK was asked for) and asks the IK
for the swing sole turned and raised against it, so the real sole keeps its reference's
attitude and height. Only a pushed swing (its foothold moved by a DCM error: the swing
that lands on contact, and the step after an early landing) is corrected, so an unpushed
walk is unchanged.
"""

import math

from sim.controller.config import ControlConfig

#: time constant of the frame error's low-pass [s]
FILTER_S = 0.01
#: the largest tilt offset, per axis [rad]
MAX_TILT_RAD = 0.3
#: the largest height offset [m]
MAX_HEIGHT_M = 0.04
#: after touchdown a foot's offsets go back to 0 with this time constant [s], so it
#: does not slap down on its toe (at once it did, with 3 kN)
LEAK_S = 0.1
#: with ``sagittal_only``: a DCM error along the stance foot at least this many times its
#: lateral part is sagittal (within 27° of the foot's axis)
SAGITTAL_RATIO = 2.0


class SwingAttitude:
    """Per tick, the swing sole's pitch, roll and height offsets from its measured error.

    The measured sole is the IK's command turned by the frame error; the frame error is
    estimated as measured minus last commanded, low-passed, and ``gain`` of it is taken
    off the command.

    Args:
        gain: share of the frame error corrected (0: off; 1: all of it).
        filter_s: time constant of the frame error's low-pass [s].
        max_rad: the largest tilt offset, per axis [rad].
        max_height_m: the largest height offset [m].
        leak_s: after touchdown the offsets go back to 0 with this time constant [s]
            (0: at once).
        dt_s: the tick [s].
        roll: the roll is corrected too (False: pitch and height only).
        sagittal_only: only a swing whose DCM error, when its correction would start,
            points along the stance foot (its forward or backward component at least
            :data:`SAGITTAL_RATIO` times its lateral one) is corrected.
    """

    def __init__(
        self,
        gain: float,
        filter_s: float,
        max_rad: float,
        max_height_m: float,
        leak_s: float,
        dt_s: float,
        roll: bool = True,
        sagittal_only: bool = False,
    ):
        self.gain = gain
        self.max_rad = max_rad
        self.max_height_m = max_height_m
        self.max_roll_rad = max_rad if roll else 0.0
        self.sagittal_only = sagittal_only
        self._corrected = False  # this swing is corrected (decided at its first tick)
        self._alpha = 1.0 - math.exp(-dt_s / filter_s) if filter_s > 0.0 else 1.0
        self._leak = 1.0 - math.exp(-dt_s / leak_s) if leak_s > 0.0 else 1.0
        #: the offsets now, per side (left, right): roll, pitch [rad], height [m]
        self.offsets = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        self._frame = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]  # the low-passed frame errors
        self._swinging = -1

    @property
    def active(self) -> bool:
        """Some offset is not 0 (the IK targets need them)."""
        return (self._swinging >= 0 and self._corrected) or any(any(o) for o in self.offsets)

    def update(
        self,
        side: int,
        measured: tuple[float, float, float],
        commanded: tuple[float, float, float],
        sagittal: bool = True,
    ) -> list[list[float]]:
        """Both sides' offsets this tick: ``side``'s from its error, the other's leaking to 0.

        Args:
            side: the pushed swing foot's side, or -1 (none: both leak; a foot that
                touched down keeps its offsets for a while, so it does not slap down).
            measured: its sole's measured roll, pitch [rad] and height [m], world frame.
            commanded: what the IK is asked for without these offsets: roll, pitch
                [rad], height [m].
            sagittal: the DCM error points along the stance foot (read at a new
                swing's first tick, with ``sagittal_only``).
        """
        if side != self._swinging and side >= 0:
            self._frame[side] = [0.0, 0.0, 0.0]  # a new swing: its own error from now on
            self._corrected = not self.sagittal_only or sagittal
        self._swinging = side
        if not self._corrected:
            side = -1  # not corrected: both leak
        leak, alpha = self._leak, self._alpha
        limits = (self.max_roll_rad, self.max_rad, self.max_height_m)
        for s in (0, 1):
            offsets = self.offsets[s]
            if s != side:
                self.offsets[s] = [o - leak * o if abs(o) > 1e-9 else 0.0 for o in offsets]
                continue
            frame = self._frame[s]
            for i in range(3):
                # measured = commanded + offset + frame error
                error = measured[i] - commanded[i] - offsets[i]
                frame[i] += alpha * (error - frame[i])
                offsets[i] = min(limits[i], max(-limits[i], -self.gain * frame[i]))
        return self.offsets


def swing_attitude(control: ControlConfig, dt_s: float) -> SwingAttitude | None:
    """The correction ``control`` asks for, or None (``swing_attitude_gain`` = 0)."""
    if control.swing_attitude_gain <= 0.0:
        return None
    return SwingAttitude(
        control.swing_attitude_gain,
        FILTER_S,
        MAX_TILT_RAD,
        MAX_HEIGHT_M,
        LEAK_S,
        dt_s,
        control.swing_attitude_roll,
        control.swing_attitude_sagittal_only,
    )


def pushed_swing_offsets(
    attitude: SwingAttitude, interpolator, estimator, ref, correction, dcm_error_xy
):
    """Both sides' (roll, pitch, height) offsets this tick, or None when all are 0.

    The pushed swing (``interpolator.pushed_swing_side()``) is measured by the
    estimator: its sole's tilt, and its height above the ground the stance sole's lowest
    corner stands on (the stance sole rotating over its toe lifts its centre, which the
    leg odometry takes for the ground); it is compared with what the IK is asked for
    (the reference plus the stabiliser's corrections). ``dcm_error_xy`` (world, [m]) says
    whether the push is sagittal, in the stance foot's frame (its yaw the reference's).
    """
    side = interpolator.pushed_swing_side()
    if side < 0:
        offsets = attitude.update(-1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    else:
        soles, tilts = estimator.soles, estimator.sole_tilts
        stance = 1 - side
        ground_m = interpolator.ground.lowest_m(stance, soles, tilts)
        height_m = float(soles[side, 2]) - ground_m + float(ref.sole_pose[stance, 2])
        roll, pitch = tilts[side].tolist()
        commanded_roll, commanded_pitch = correction.foot_tilt[side].tolist()
        commanded_m = float(ref.sole_pose[side, 2] + correction.foot_height[side])
        yaw = float(ref.sole_pose[stance, 3])
        ex, ey = float(dcm_error_xy[0]), float(dcm_error_xy[1])
        along = math.cos(yaw) * ex + math.sin(yaw) * ey
        across = -math.sin(yaw) * ex + math.cos(yaw) * ey
        offsets = attitude.update(
            side,
            (roll, pitch, height_m),
            (commanded_roll, commanded_pitch, commanded_m),
            abs(along) >= SAGITTAL_RATIO * abs(across),
        )
    return offsets if attitude.active else None
