"""The walk reference at 1 kHz, between the walker's 10 Hz solves.

From the walker: the CoM (position, velocity, acceleration) and the waist yaw under the
committed plan's first jerk (:meth:`sim.planner.walker.Walker.com_at`), and the LIPM's
ZMP of that CoM. From the support sequence and the footholds: where each foot is, flat
on its foothold or swinging toward the planned one (re-targeted at every solve; the
generator freezes the target shortly before touchdown).

Touchdown is on contact when the caller passes the feet's measured contacts to :meth:`at`
(the walking controller does, from :class:`sim.controller.contact.ContactDetector`): a swing
foot that feels the ground from the apex on (and, before its planned land time, near its
target: see ``SwingConfig.arm_distance_m``) stops where its reference is and counts
as planned on the ground from then on, and its foothold in the walker's plan is put
there, so the plan supports the robot on the foot where it landed and the stance
reference that follows the planned land time does not jump to where the plan had since
been heading (a step adjustment); one that has felt nothing by the planned land time
keeps descending (to a bound) and stays a swing foot until it does. The support schedule,
and so the CoM and ZMP references, stay on the clock. Without contacts, landing is by the
clock.
"""

from dataclasses import dataclass, field

import numpy as np

from sim.controller.swing import SwingConfig, SwingFoot
from sim.maths import GRAVITY_M_S2
from sim.planner.steps import LEFT
from sim.planner.walker import Walker


@dataclass
class WalkReference:
    """What the 1 kHz layer should track at one instant (world frame, SI units).

    Attributes:
        com: (3, 3) CoM position, velocity, acceleration (rows) in x, y, z (columns).
        zmp: (2,) ZMP of the reference.
        waist_yaw: waist yaw [rad].
        sole_pose: (2, 4) left/right sole x, y, z, yaw.
        sole_velocity: (2, 4) their rates.
        in_contact: (2,) left/right foot on the ground for the controller: by the
            schedule, or from an early touchdown on.
        scheduled_contact: (2,) left/right foot on the ground by the schedule alone.
    """

    com: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    zmp: np.ndarray = field(default_factory=lambda: np.zeros(2))
    waist_yaw: float = 0.0
    sole_pose: np.ndarray = field(default_factory=lambda: np.zeros((2, 4)))
    sole_velocity: np.ndarray = field(default_factory=lambda: np.zeros((2, 4)))
    in_contact: np.ndarray = field(default_factory=lambda: np.ones(2, dtype=bool))
    scheduled_contact: np.ndarray = field(default_factory=lambda: np.ones(2, dtype=bool))


class ReferenceInterpolator:
    """Turns the walker's 10 Hz plan into 1 kHz references.

    Args:
        walker: the planner, whose committed plan and footholds are followed.
        swing: swing-foot shape.
    """

    def __init__(self, walker: Walker, swing: SwingConfig | None = None):
        self.walker = walker
        self.schedule = schedule = walker.schedule
        self.com_height_m = walker.config.com_height_m
        self.swing_config = swing or SwingConfig()
        self.reference = WalkReference()
        self.reference.com[0, 2] = self.com_height_m
        self._com_xy = self.reference.com[:, :2]  # a view: the walker writes the x, y columns
        self._swing: SwingFoot | None = None
        self._swing_foothold = -1
        self._swing_side = -1
        # each foot's stance height [m]: where its last swing stopped (0: planned ground)
        self._stance_height_m = [0.0, 0.0]
        # each side's footholds in landing order, and which of them the foot is on
        self._side_footholds = {side: np.flatnonzero(schedule.sides == side) for side in (0, 1)}
        self._stance = {0: 0, 1: 0}

    @property
    def footholds(self) -> np.ndarray:
        """(n_footholds, 3) the footholds of the committed plan."""
        return self.walker.footholds

    def on_plan(self, t: float) -> None:
        """Follow the plan the walker committed to at time t: re-target the swing foot."""
        if self._swing is not None:
            self._swing.retarget(t, self.footholds[self._swing_foothold])

    def at(
        self, t: float, touching: np.ndarray | None = None, soles: np.ndarray | None = None
    ) -> WalkReference:
        """The references at time t (the returned object is reused: copy what you keep).

        Args:
            t: time [s].
            touching: (2,) left/right sole measured on the ground (debounced), or None to
                land by the clock.
            soles: (2, 4) left/right sole x, y, z, yaw measured, in the references' frame:
                before its planned land time a contact is a touchdown only with the sole
                near its target (``SwingConfig.arm_distance_m``). None: no such check.
        """
        ref = self.reference
        com = self.walker.com_at(t, self._com_xy)
        ref.zmp[:] = com[0] - self.com_height_m / GRAVITY_M_S2 * com[2]
        ref.waist_yaw = self.walker.yaw_at(t)
        self._update_feet(t, touching, soles)
        return ref

    @property
    def swing(self) -> SwingFoot | None:
        """The foot in the air (or landed early, before its planned land time), or None."""
        return self._swing

    def _update_feet(
        self, t: float, touching: np.ndarray | None, soles: np.ndarray | None
    ) -> None:
        ref = self.reference
        swinging = self.schedule.swing_foothold(t)
        if swinging >= 0 and swinging != self._swing_foothold:
            self._end_swing(t, touching is None)  # a late foot still in the air: stance now
            side = int(self.schedule.sides[swinging])
            j = swinging - 1  # the step that lands this foothold
            self._swing = SwingFoot(
                self.swing_config,
                float(self.schedule.lift_times_s[j - 1]),
                float(self.schedule.land_times_s[swinging]),
                self.footholds[swinging - 2],
                self._stance_height_m[side],
            )
            self._swing.retarget(t, self.footholds[swinging])
            self._swing_foothold, self._swing_side = swinging, side
        swing = self._swing
        if swing is not None and touching is not None:
            side = self._swing_side
            sole = None if soles is None else soles[side]
            if (
                swing.touchdown_s is None
                and touching[side]
                and swing.phase(t) >= self.swing_config.arm_phase
                and (swinging < 0 or self._near_target(swing, sole))
            ):
                self._touch_down(t, swing, None if sole is None else float(sole[2]))
        landed = touching is None or (swing is not None and swing.touchdown_s is not None)
        if swing is not None and swinging < 0 and landed:
            self._end_swing(t, touching is None)  # planned land time passed, foot down
        for side in (LEFT, 1 - LEFT):
            if self._swing is not None and side == self._swing_side:
                pose, velocity, _ = self._swing.horizontal(t)
                z, dz = self._swing.height(t)
                ref.sole_pose[side] = (pose[0], pose[1], z, pose[2])
                ref.sole_velocity[side] = (velocity[0], velocity[1], dz, velocity[2])
                ref.in_contact[side] = self._swing.touchdown_s is not None
                ref.scheduled_contact[side] = swinging < 0
            else:
                foothold = self._stance_foothold(t, side)
                x, y, yaw = self.footholds[foothold]
                ref.sole_pose[side] = (x, y, self._stance_height_m[side], yaw)
                ref.sole_velocity[side] = 0.0
                ref.in_contact[side] = True
                ref.scheduled_contact[side] = True

    def _touch_down(self, t: float, swing: SwingFoot, sole_height_m: float | None) -> None:
        """Stop the swing foot at t where its reference is; its foothold in the plan goes there.

        Otherwise, when the plan moves the foothold after the touchdown (a step
        adjustment), the stance reference jumps to it at the planned land time, under a
        loaded foot, and the CoM plan leans on a support that is not there.
        """
        swing.touch_down(t, sole_height_m)
        x, y, yaw = swing.landed_pose
        self.walker.set_foothold(self._swing_foothold, x, y, yaw)

    def _near_target(self, swing: SwingFoot, sole: np.ndarray | None) -> bool:
        """The measured sole (None: its reference) is within ``arm_distance_m`` of its target."""
        if sole is None:
            return True
        dx, dy = sole[0] - swing.target[0], sole[1] - swing.target[1]
        return dx * dx + dy * dy <= self.swing_config.arm_distance_m**2

    def landed_early(self) -> tuple[int, np.ndarray] | None:
        """(foothold, (x, y, yaw)) of a swing foot down before its planned land time, or None.

        The walking controller holds that foothold there in its solves until it lands by
        the plan, and makes no step adjustment to it.
        """
        swing = self._swing
        if swing is None or swing.touchdown_s is None:
            return None
        return self._swing_foothold, swing.landed_pose

    def _end_swing(self, t: float, by_clock: bool) -> None:
        """The swing foot becomes a stance foot, at the height its reference stopped at.

        Not above the planned ground: a foot stopped above it touched early because it
        tracks its reference a little low (compliance, ankle tilt), not because the floor
        is higher; holding it there would lower the robot relative to its references, and
        with the bell this flat, 1 mm lower makes the next touchdown some 20 ms earlier.
        A foot that stopped below it (late) stays there: the floor is lower; and so does
        one that stopped well above it (``SwingConfig.higher_ground_m``): the floor is
        higher, and pressing it down to the planned ground would lift the other foot.
        """
        if self._swing is not None:
            height_m = 0.0 if by_clock else self._swing.height(t)[0]
            if not self._swing.on_higher_ground:
                height_m = min(0.0, height_m)
            self._stance_height_m[self._swing_side] = height_m
            self._swing = None

    def _stance_foothold(self, t: float, side: int) -> int:
        """The last foothold of ``side`` that has landed by time t (time only moves on)."""
        order = self._side_footholds[side]
        k = self._stance[side]
        while k + 1 < len(order) and self.schedule.land_times_s[order[k + 1]] <= t + 1e-9:
            k += 1
        self._stance[side] = k
        return int(order[k])
