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
and so the CoM and ZMP references, stay on the clock, but for a swing a push has moved
(``land_on_contact``, ``ControlConfig.landing_on_contact``): it is near enough anywhere
along its target's heading, and its landing moves to its touchdown. Without contacts,
landing is by the clock.

A stance foot's reference starts where its swing stopped. When the plan later moves its
foothold (the walking controller puts a landed foothold where the foot is measured), the
reference follows only while the other foot is in the air, and at a bounded rate
(``glide_m_s``, ``glide_rad_s``): with the robot on that foot alone, moving its reference
moves the body over the foot, not the foot on the ground; in double support it would
change the distance between two feet held by friction, and the lighter one would slide.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from sim.controller.ground import GroundFollower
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
        sole_tilt: (2, 2) left/right sole roll, pitch [rad] of the ground the foot stands
            on, where it is measured tilted (0: the plan's level ground).
        level: ``sole_tilt`` is all 0 (a flag, so the 1 kHz loop need not look).
        in_contact: (2,) left/right foot on the ground for the controller: by the
            schedule, or from an early touchdown on.
        scheduled_contact: (2,) left/right foot on the ground by the schedule alone.
    """

    com: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    zmp: np.ndarray = field(default_factory=lambda: np.zeros(2))
    waist_yaw: float = 0.0
    sole_pose: np.ndarray = field(default_factory=lambda: np.zeros((2, 4)))
    sole_velocity: np.ndarray = field(default_factory=lambda: np.zeros((2, 4)))
    sole_tilt: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    level: bool = True
    in_contact: np.ndarray = field(default_factory=lambda: np.ones(2, dtype=bool))
    scheduled_contact: np.ndarray = field(default_factory=lambda: np.ones(2, dtype=bool))


class ReferenceInterpolator:
    """Turns the walker's 10 Hz plan into 1 kHz references.

    Args:
        walker: the planner, whose committed plan and footholds are followed.
        swing: swing-foot shape.
        glide_m_s: how fast a stance foot's reference follows its moved foothold, in
            single support only [m/s]. 5 cm/s takes a 1 cm correction (the largest seen
            under realistic sensor noise) in 0.2 s, a quarter of a single support, so it
            is done before the next double support; its CoM acceleration relative to the
            foot (0.25 m/s² over 0.2 s) is small beside a step's.
        glide_rad_s: the same for its yaw [rad/s] (0.5 rad/s: 5 cm/s at the sole's 10 cm
            half length).
        ground_tilt_rad: a loaded stance sole measured tilted more than this (roll or
            pitch) stands on tilted ground: its reference tilt follows the measured one
            for the rest of the stance [rad]. The nominal walks' loaded soles stay within
            1.0°; 2° is well above that. With a level reference on a 5° slope the sole lay
            on the slope and the body tilted 5° with it: the CoM went 10 cm outward of its
            plan, and the sidewalk down a slope fell.
        ground_tilt_rate_rad_s: how fast that reference tilt follows [rad/s]; a swing
            foot's tilt goes back to level over its swing.
        ground_tilt_max_rad: bound on that tilt [rad].
    """

    def __init__(
        self,
        walker: Walker,
        swing: SwingConfig | None = None,
        glide_m_s: float = 0.05,
        glide_rad_s: float = 0.5,
        ground_tilt_rad: float = 0.035,
        ground_tilt_rate_rad_s: float = 0.2,
        ground_tilt_max_rad: float = 0.15,
    ):
        self.walker = walker
        self.schedule = walker.schedule
        self.com_height_m = walker.config.com_height_m
        self._zmp_per_acceleration_s2 = self.com_height_m / GRAVITY_M_S2  # LIPM: p = c - h/g c̈
        self.swing_config = swing or SwingConfig()
        self.reference = WalkReference()
        self.reference.com[0, 2] = self.com_height_m
        self._com_xy = self.reference.com[:, :2]  # a view: the walker writes the x, y columns
        self._swing: SwingFoot | None = None
        self._swing_foothold = -1
        self._swing_side = -1
        #: each foot's ground as its sole measures it: the stance height and tilt
        self.ground = GroundFollower(
            self.reference,
            self.swing_config.higher_ground_m,
            glide_m_s,
            walker.config.polygon,
            ground_tilt_rad,
            ground_tilt_rate_rad_s,
            ground_tilt_max_rad,
        )
        # each side's footholds in landing order, and which of them the foot is on
        self.on_new_walk()
        self._stance = {0: 0, 1: 0}
        self.glide_m_s = glide_m_s
        self.glide_rad_s = glide_rad_s
        # each stance foot's reference (x, y, yaw), and the foothold it is on (-1: none yet)
        self._stance_pose = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        self._stance_on = [-1, -1]
        # this tick's move of each stance reference
        self._glide = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        self._last_t: float | None = None
        #: a foothold whose swing a push has moved (``ControlConfig.landing_on_contact``):
        #: it touches down on contact wherever it is along its target's heading, and its
        #: landing moves to then (-1: none)
        self.land_on_contact = -1
        #: that swing touches down wherever it meets the ground, across its target's
        #: heading too (``ControlConfig.landing_on_contact_anywhere``)
        self.land_anywhere = False
        #: with ``land_anywhere``: how far across the heading [m]
        #: (``ControlConfig.landing_on_contact_across_m``)
        self.land_anywhere_across_m = math.inf
        #: the footholds that landed so (their next step's timing may be adapted)
        self.landed_on_contact: set[int] = set()
        #: a pushed swing foot carrying this vertical force [N] has landed wherever it is
        #: across its target (``ControlConfig.landing_load_n``; 0: never so)
        self.landing_load_n = 0.0
        #: (2,) left/right measured vertical force [N]; the walking controller shares its array
        self.normal_n = np.zeros(2)
        #: a stance foot bearing less than this bears nothing, for ``landing_load_n`` [N]
        self.unloaded_n = 50.0

    def pushed_swing_side(self) -> int:
        """The side of a pushed swing foot in the air, or -1.

        Pushed: its foothold was moved by a DCM error (``land_on_contact``), or it is the
        step after such a foot landed early.
        """
        swing = self._swing
        if swing is None or swing.touchdown_s is not None:
            return -1
        foothold = self._swing_foothold
        if foothold == self.land_on_contact or foothold - 1 in self.landed_on_contact:
            return self._swing_side
        return -1

    @property
    def footholds(self) -> np.ndarray:
        """(n_footholds, 3) the footholds of the committed plan."""
        return self.walker.footholds

    def on_plan(self, t: float) -> None:
        """Follow the plan the walker committed to at time t: re-target the swing foot."""
        if self._swing is not None:
            self._swing.retarget(t, self.footholds[self._swing_foothold])

    def on_new_walk(self) -> None:
        """Learn each side's footholds in landing order (at the start; again after a new walk)."""
        sides = self.schedule.sides
        self._side_footholds = {side: np.flatnonzero(sides == side) for side in (0, 1)}

    def retime_swing(self, t: float, foothold: int, land_s: float) -> None:
        """The swing foot landing ``foothold`` is to land at ``land_s`` (timing adapted)."""
        if self._swing is not None and self._swing_foothold == foothold:
            self._swing.retime(t, land_s)

    def at(
        self,
        t: float,
        touching: np.ndarray | None = None,
        soles: np.ndarray | None = None,
        tilts: np.ndarray | None = None,
    ) -> WalkReference:
        """The references at time t (the returned object is reused: copy what you keep).

        Args:
            t: time [s].
            touching: (2,) left/right sole measured on the ground (debounced), or None to
                land by the clock.
            soles: (2, 4) left/right sole x, y, z, yaw measured, in the references' frame:
                before its planned land time a contact is a touchdown only with the sole
                near its target (``SwingConfig.arm_distance_m``). None: no such check.
            tilts: (2, 2) left/right sole roll, pitch measured [rad]: a loaded stance sole
                tilted beyond ``ground_tilt_rad`` is followed. None: soles level.
        """
        ref = self.reference
        (x, y), _, (ax, ay) = self.walker.com_at(t, self._com_xy).tolist()
        zmp_per_acceleration = self._zmp_per_acceleration_s2
        ref.zmp[:] = (x - zmp_per_acceleration * ax, y - zmp_per_acceleration * ay)
        ref.waist_yaw = self.walker.yaw_at(t)
        self._update_feet(t, touching, soles, tilts)
        return ref

    @property
    def swing(self) -> SwingFoot | None:
        """The foot in the air (or landed early, before its planned land time), or None."""
        return self._swing

    def _update_feet(
        self,
        t: float,
        touching: np.ndarray | None,
        soles: np.ndarray | None,
        tilts: np.ndarray | None,
    ) -> None:
        ref = self.reference
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        swinging = self.schedule.swing_foothold(t)
        if swinging >= 0 and swinging != self._swing_foothold:
            self._end_swing(t, touching is None)  # a late foot still in the air: stance now
            side = int(self.schedule.sides[swinging])
            j = swinging - 1  # the step that lands this foothold
            # from where its stance reference is (a glide may not have finished)
            lifted = swinging - 2
            start = self._stance_pose[side] if self._stance_on[side] == lifted else None
            self._swing = SwingFoot(
                self.swing_config,
                float(self.schedule.lift_times_s[j - 1]),
                float(self.schedule.land_times_s[swinging]),
                self.footholds[lifted] if start is None else start,
                self.ground.stance_height_m[side],
            )
            self._swing.retarget(t, self.footholds[swinging])
            self._swing_foothold, self._swing_side = swinging, side
            self.ground.on_lift(side)
        swing = self._swing
        if swing is not None and touching is not None:
            side = self._swing_side
            sole = None if soles is None else soles[side]
            if (
                swing.touchdown_s is None
                and touching[side]
                and swing.phase(t) >= self.swing_config.arm_phase
                and (
                    swinging < 0
                    or self._near_target(swing, sole)
                    or self._loaded_pushed_swing(swinging, side, sole)
                    or self.ground.lowest_m(side, soles, tilts) > self.swing_config.higher_ground_m
                )
            ):
                self._touch_down(t, swing, None if sole is None else float(sole[2]))
                self.ground.on_touchdown(side, soles, tilts)
                if swinging >= 0 and swinging == self.land_on_contact:
                    self._landed_on_contact(t, swing, swinging)
        landed = touching is None or (swing is not None and swing.touchdown_s is not None)
        if swing is not None and swinging < 0 and landed:
            self._end_swing(t, touching is None)  # planned land time passed, foot down
        # each side's row as floats, written into the reference once (fewer NumPy calls)
        swing = self._swing
        poses, velocities, in_contact, scheduled = [], [], [], []
        for side in (LEFT, 1 - LEFT):
            if swing is not None and side == self._swing_side:
                (x, y, yaw), (vx, vy, v_yaw) = swing.horizontal_rate(t)
                z, dz = swing.height(t)
                poses.append((x, y, z, yaw))
                velocities.append((vx, vy, dz, v_yaw))
                in_contact.append(swing.touchdown_s is not None)
                scheduled.append(swinging < 0)
                if self.ground.lift_tilted:  # back to level over the swing
                    phase = swing.phase(t) if swing.touchdown_s is None else 1.0
                    self.ground.level_swing(side, phase)
            else:
                foothold = self._stance_foothold(t, side)
                alone = swing is not None and swing.touchdown_s is None
                x, y, yaw = self._stance_reference(side, foothold, alone, dt)
                if touching is not None and soles is not None and touching[side]:
                    self.ground.follow_height(side, float(soles[side, 2]), dt)
                    if tilts is not None:
                        self.ground.follow_tilt(side, tilts, dt)
                poses.append((x, y, self.ground.stance_height_m[side], yaw))
                if alone and dt > 0.0:
                    gx, gy, g_yaw = self._glide[side]
                    velocities.append((gx / dt, gy / dt, 0.0, g_yaw / dt))
                else:
                    velocities.append((0.0, 0.0, 0.0, 0.0))
                in_contact.append(True)
                scheduled.append(True)
        ref.sole_pose[:] = poses
        ref.sole_velocity[:] = velocities
        ref.in_contact[:] = in_contact
        ref.scheduled_contact[:] = scheduled

    def _stance_reference(self, side: int, foothold: int, alone: bool, dt: float) -> list[float]:
        """The stance foot's reference [x, y, yaw]: its foothold, or gliding toward it.

        A new stance starts on its foothold (where the swing stopped). Later moves of the
        foothold are followed only with ``alone`` (the other foot in the air), at most
        ``glide_m_s`` and ``glide_rad_s`` over ``dt``; ``self._glide[side]`` keeps the move.
        Floats throughout: it runs at 1 kHz on three numbers.
        """
        pose = self._stance_pose[side]
        target = self.footholds[foothold].tolist()
        self._glide[side] = [0.0, 0.0, 0.0]
        if self._stance_on[side] != foothold:
            pose[:] = target
            self._stance_on[side] = foothold
        elif alone and pose != target:
            move = [goal - now for goal, now in zip(target, pose, strict=True)]
            distance = float(np.hypot(move[0], move[1]))
            reach, turn = self.glide_m_s * dt, self.glide_rad_s * dt
            if distance <= reach and abs(move[2]) <= turn:
                pose[:] = target  # arrived: exactly on the foothold
            else:
                if distance > reach:
                    scale = reach / distance
                    move[0], move[1] = move[0] * scale, move[1] * scale
                move[2] = min(max(move[2], -turn), turn)
                pose[:] = [now + step for now, step in zip(pose, move, strict=True)]
            self._glide[side] = move
        return pose

    def _touch_down(self, t: float, swing: SwingFoot, sole_height_m: float | None) -> None:
        """Stop the swing foot at t where its reference is; its foothold in the plan goes there.

        Otherwise, when the plan moves the foothold after the touchdown (a step
        adjustment), the stance reference jumps to it at the planned land time, under a
        loaded foot, and the CoM plan leans on a support that is not there.
        """
        swing.touch_down(t, sole_height_m)
        x, y, yaw = swing.landed_pose
        self.walker.set_foothold(self._swing_foothold, x, y, yaw)

    def _landed_on_contact(self, t: float, swing: SwingFoot, foothold: int) -> None:
        """A pushed swing foot met the ground at t: it has landed, the walk goes on from now.

        Its landing, and the rest of its walk with it, moves to t (the double support
        starts at once), and it stands where it stopped: lowered to the planned ground
        under load, the leg would push the body up and lift the other foot (pushed
        forward, the robot pitches over its stance toe and the swing foot meets the
        ground 1-2 cm above where its reference is).
        """
        self.walker.retime_landing(foothold, t)
        swing.on_higher_ground = True
        self.landed_on_contact.add(foothold)

    def _near_target(self, swing: SwingFoot, sole: np.ndarray | None) -> bool:
        """The measured sole (None: its reference) is within ``arm_distance_m`` of its target.

        For a pushed swing (``land_on_contact``) only across the target's heading: short
        of it or past it along the heading is near enough.
        """
        if sole is None:
            return True
        dx, dy = sole[0] - swing.target[0], sole[1] - swing.target[1]
        if self._swing_foothold - 1 in self.landed_on_contact:
            return True  # the step after an early landing: wherever it meets the ground
        if self._swing_foothold == self.land_on_contact:
            yaw = swing.target[2]
            across = -math.sin(yaw) * dx + math.cos(yaw) * dy
            if self.land_anywhere:
                return abs(across) <= self.land_anywhere_across_m
            return across * across <= self.swing_config.arm_distance_m**2
        return dx * dx + dy * dy <= self.swing_config.arm_distance_m**2

    def _loaded_pushed_swing(self, swinging: int, side: int, sole: np.ndarray | None) -> bool:
        """A pushed swing foot carrying ``landing_load_n``, wide of its target or alone down.

        Pushed: ``land_on_contact``. Wider: on the far side of the target from the stance
        foot. Short of the target (towards the stance foot) it lands only once the stance
        foot bears nothing (``unloaded_n``): a short foot dragged on to its target while
        both feet bore weight was measured the better of the two (mid-swing
        backward-outward pushes).
        """
        if self.landing_load_n <= 0.0 or swinging != self.land_on_contact or sole is None:
            return False
        normal = self.normal_n
        if float(normal[side]) < self.landing_load_n:
            return False
        if float(normal[1 - side]) < self.unloaded_n:
            return True
        swing = self._swing
        yaw = swing.target[2]
        c, s = math.cos(yaw), math.sin(yaw)
        across = -s * (sole[0] - swing.target[0]) + c * (sole[1] - swing.target[1])
        stance = self._stance_pose[1 - side]
        stance_across = -s * (stance[0] - swing.target[0]) + c * (stance[1] - swing.target[1])
        return across * stance_across < 0.0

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
            self.ground.on_stance(self._swing_side, height_m)
            self._swing = None

    def _stance_foothold(self, t: float, side: int) -> int:
        """The last foothold of ``side`` that has landed by time t (time only moves on)."""
        order = self._side_footholds[side]
        k = self._stance[side]
        while k + 1 < len(order) and self.schedule.land_times_s[order[k + 1]] <= t + 1e-9:
            k += 1
        self._stance[side] = k
        return int(order[k])
