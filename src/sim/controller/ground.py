"""Each foot's ground as its sole measures it: the height and tilt its reference stands at.

The plan puts every foothold on level ground at z = 0; the simulator may not (a floor
step, a slope). A stance foot's height reference follows its measured sole once the two
differ by more than ``SwingConfig.higher_ground_m``, and its tilt reference follows the
sole's roll and pitch when it touched down off the planned ground and stands tilted, both
at bounded rates, so the IK holds the body upright over the foot instead of pressing the
foot to where the plan thought the ground was. A foot lifting off tilted ground levels
its tilt over its swing.
"""

import math
from typing import TYPE_CHECKING

import numpy as np

from sim.controller.swing import smoothstep
from sim.planner.constraints import SupportPolygon

if TYPE_CHECKING:
    from sim.controller.references import WalkReference


class GroundFollower:
    """The stance heights and the reference tilts of both feet.

    Args:
        reference: the walk reference whose ``sole_tilt`` (a view kept) and ``level`` are set.
        band_m: how far a sole may be from its reference height before the ground counts as
            off the plan's (``SwingConfig.higher_ground_m``) [m].
        height_rate_m_s: how fast a stance height follows its sole [m/s].
        polygon: the sole's size (for its lowest corner).
        tilt_band_rad: a sole measured tilted more than this stands on tilted ground [rad].
        tilt_rate_rad_s: how fast a reference tilt follows [rad/s].
        tilt_max_rad: bound on a reference tilt [rad].

    Attributes:
        stance_height_m: each foot's stance height [m]: where its last swing stopped (0:
            the planned ground), then following its sole.
        lift_tilted: the swing foot lifted with a non-level tilt reference.
    """

    def __init__(
        self,
        reference: "WalkReference",
        band_m: float,
        height_rate_m_s: float,
        polygon: SupportPolygon,
        tilt_band_rad: float,
        tilt_rate_rad_s: float,
        tilt_max_rad: float,
    ):
        self.reference = reference
        self.band_m = band_m
        self.height_rate_m_s = height_rate_m_s
        self.tilt_band_rad = tilt_band_rad
        self.tilt_rate_rad_s = tilt_rate_rad_s
        self.tilt_max_rad = tilt_max_rad
        self.stance_height_m = [0.0, 0.0]
        self._on_ground = [False, False]  # each stance height follows its sole
        self._tilt = reference.sole_tilt  # a view: the reference's
        self._tilt_on = [False, False]  # each tilt follows its sole's
        self._off_plan = [False, False]  # the foot touched down off the planned ground
        self._sole_half_m = (0.5 * polygon.sole_length_m, 0.5 * polygon.sole_width_m)
        self._lift_tilt = np.zeros(2)  # the swing foot's tilt at lift-off
        self.lift_tilted = False

    def on_lift(self, side: int) -> None:
        """The foot ``side`` lifts: its tilt at lift-off is kept, to level over the swing."""
        self._lift_tilt[:] = self._tilt[side]
        self._off_plan[side] = False
        self.lift_tilted = not self.reference.level and bool(self._lift_tilt.any())
        self._tilt_on[side] = False

    def on_touchdown(self, side: int, soles: np.ndarray | None, tilts: np.ndarray | None) -> None:
        """The foot ``side`` touched down: is it off the planned ground?

        Off it if even its sole's lowest corner is more than the band up, or even its
        centre as much down.
        """
        band = self.band_m
        self._off_plan[side] = self.lowest_m(side, soles, tilts) > band or (
            soles is not None and float(soles[side, 2]) < -band
        )

    def on_stance(self, side: int, height_m: float) -> None:
        """The foot ``side`` becomes a stance foot at ``height_m``, not yet following its sole."""
        self.stance_height_m[side] = height_m
        self._on_ground[side] = False

    def level_swing(self, side: int, phase: float) -> None:
        """The swing foot's tilt at ``phase`` of its swing: from its lift-off tilt to level."""
        self._tilt[side] = self._lift_tilt * (1.0 - smoothstep(phase)[0])
        self.reference.level = not self._tilt.any()

    def follow_height(self, side: int, sole_height_m: float, dt: float) -> None:
        """A stance foot's height reference glides to its measured sole height.

        Only once the two differ by more than the band in this stance (ground higher or
        lower than planned: a foot that met a slope down with its heel stood 2 cm below its
        reference once it had rolled flat, and the IK held the leg 2 cm short); below that,
        the few mm of the foot's own compliance, the reference stays. At
        ``height_rate_m_s``: the stance foot's reference does not jump under a loaded foot.
        """
        error = sole_height_m - self.stance_height_m[side]
        if not self._on_ground[side]:
            if abs(error) <= self.band_m:
                return
            self._on_ground[side] = True
        step = self.height_rate_m_s * dt
        self.stance_height_m[side] += min(step, max(-step, error))

    def follow_tilt(self, side: int, tilts: np.ndarray, dt: float) -> None:
        """A stance foot's reference tilt follows its measured sole's (roll, pitch).

        From the first tick in this stance its sole (``tilts[side]``) is measured tilted
        beyond ``tilt_band_rad``, at ``tilt_rate_rad_s``, within ``tilt_max_rad``: the IK
        then holds the body upright over a foot lying on tilted ground. Only a foot that
        touched down off the planned ground (:meth:`on_touchdown`): one that landed on it
        and is tilted is rolling on its edge (after a push), and following it rolled the
        foot on (a 33.75 N·s push to the right, survived without, fell).
        """
        if not self._tilt_on[side]:
            band = self.tilt_band_rad
            if abs(tilts[side, 0]) <= band and abs(tilts[side, 1]) <= band:
                return
            if not self._off_plan[side]:
                return
            self._tilt_on[side] = True
        self.reference.level = False
        tilt, measured = self._tilt[side], tilts[side]
        step, bound = self.tilt_rate_rad_s * dt, self.tilt_max_rad
        for axis in (0, 1):
            value = tilt[axis] + min(step, max(-step, float(measured[axis]) - tilt[axis]))
            tilt[axis] = min(bound, max(-bound, value))

    def lowest_m(self, side: int, soles: np.ndarray | None, tilts: np.ndarray | None) -> float:
        """Height of the measured sole's lowest corner [m] (0: no soles measured).

        More than the band up where the foot feels the ground, it has met higher ground (a
        floor step, a slope) wherever it is horizontally: it cannot go on down, and driving
        it on to its target's planned height pressed it into the ground and lifted the
        stance foot. The lowest corner, not the sole's centre: a foot tilted after a push
        touches the planned ground with its edge, its centre 1-2 cm up.
        """
        if soles is None:
            return 0.0
        z = float(soles[side, 2])
        if tilts is not None:
            half_length, half_width = self._sole_half_m
            z -= half_length * abs(math.sin(tilts[side, 1])) + half_width * abs(
                math.sin(tilts[side, 0])
            )
        return z
