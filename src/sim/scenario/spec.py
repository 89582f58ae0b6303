"""What a scenario is: a velocity command over time and the parameters of a run.

A :class:`Scenario` is validated (see :mod:`sim.scenario.parse`) and immutable; it is
also a command source for the walker (:meth:`Scenario.velocity_at`).
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from sim.controller.config import ControlConfig
from sim.planner.command import held_over_horizon
from sim.planner.config import GeneratorConfig
from sim.world.perturbations import ModelErrors, Push
from sim.world.terrain import TerrainPiece


@dataclass(frozen=True)
class CommandLimits:
    """How fast the command given to the pattern generator may grow.

    A step in the command from standing plans a first step too long for the robot to
    keep its balance; ramped, the command reaches walking speed within the initial double
    support.

    Attributes:
        linear_accel_m_s2: largest increase of v_x, v_y per second [m/s²].
        yaw_accel_rad_s2: largest increase of ω_z per second [rad/s²].
    """

    linear_accel_m_s2: float = 0.25
    yaw_accel_rad_s2: float = 0.25


@dataclass(frozen=True)
class CommandSegment:
    """A constant velocity command over [start_s, end_s).

    Attributes:
        start_s: start time [s].
        end_s: end time [s].
        velocity: (v_x [m/s], v_y [m/s], ω_z [rad/s]) in the robot's heading frame.
    """

    start_s: float
    end_s: float
    velocity: tuple[float, float, float]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes:
        name: the file's stem.
        description: one line for humans.
        duration_s: simulated time [s].
        commands: the velocity command's segments, in time order.
        config: the pattern generator's parameters, defaults overridden by the file.
        limits: rate limits on the command the generator is given.
        pushes: external forces on the base, in time order.
        model_errors: how the simulated robot and its sensors differ from the nominal.
        control: loop-level choices (re-planning, estimation).
        terrain: unmodelled ground in the walking path, in the order along it (the
            simulator builds it; the controller is never told).
    """

    name: str
    description: str
    duration_s: float
    commands: tuple[CommandSegment, ...]
    config: GeneratorConfig
    limits: CommandLimits = CommandLimits()
    pushes: tuple[Push, ...] = ()
    model_errors: ModelErrors = ModelErrors()
    control: ControlConfig = ControlConfig()
    terrain: tuple[TerrainPiece, ...] = ()

    @property
    def walking_from_s(self) -> float:
        """Start of the first non-zero command segment (0 if it never walks) [s]."""
        starts = [s.start_s for s in self.commands if any(v != 0.0 for v in s.velocity)]
        return min(starts, default=0.0)

    @property
    def walking_until_s(self) -> float:
        """End of the last non-zero command segment (0 if it never walks) [s]."""
        ends = [s.end_s for s in self.commands if any(v != 0.0 for v in s.velocity)]
        return max(ends, default=0.0)

    @property
    def walks_s(self) -> tuple[tuple[float, float], ...]:
        """(start, end) of each maximal run of back-to-back non-zero command segments [s].

        The robot walks over each and stands between them (a zero segment, or a gap
        between segments, is a command to stand); the support schedule takes one walk
        per run (:func:`sim.planner.walks.walks_schedule`).
        """
        walks: list[tuple[float, float]] = []
        for seg in self.commands:
            if not any(v != 0.0 for v in seg.velocity):
                continue
            if walks and abs(seg.start_s - walks[-1][1]) < 1e-9:
                walks[-1] = (walks[-1][0], seg.end_s)
            else:
                walks.append((seg.start_s, seg.end_s))
        return tuple(walks)

    def with_horizon(self, horizon: int) -> "Scenario":
        """This scenario planned over ``horizon`` samples (N_p)."""
        if horizon == self.config.horizon:
            return self
        return dataclasses.replace(self, config=dataclasses.replace(self.config, horizon=horizon))

    def velocity_at(self, t_s: float) -> np.ndarray:
        """(3,) the command at time ``t_s``: the rate-limited command of the nearest MPC sample.

        This makes a scenario a :class:`sim.planner.command.CommandSource`.
        """
        return self.limited_command(int(round(t_s / self.config.period_s)))

    def target_at(self, t_s: float) -> np.ndarray:
        """(3,) the segment's command at the nearest MPC sample, before the ramp."""
        period = self.config.period_s
        return self.command_at([period * int(round(t_s / period))])[0]

    def horizon_command(self, sample: int, horizon: int) -> np.ndarray:
        """(horizon, 3) the command the generator sees at sample k: today's, held."""
        return held_over_horizon(self.limited_command(sample), horizon)

    def limited_command(self, sample: int) -> np.ndarray:
        """The command at MPC sample k (t = k T), rate-limited by ``limits``, (3,)."""
        period = self.config.period_s
        step = ramp_step(self.limits, period)
        raw = self.command_at(period * np.arange(sample + 1))
        command = np.zeros(3)
        for target in raw:
            command = ramped(command, target, step)
        return command

    def command_at(self, times_s: np.ndarray) -> np.ndarray:
        """The command at each time, (len(times), 3)."""
        times_s = np.asarray(times_s, dtype=float)
        out = np.zeros((times_s.size, 3))
        for seg in self.commands:
            active = (times_s >= seg.start_s - 1e-9) & (times_s < seg.end_s - 1e-9)
            out[active] = seg.velocity
        return out


def ramp_step(limits: CommandLimits, period_s: float) -> np.ndarray:
    """(3,) the largest increase of v_x, v_y, ω_z from one MPC sample to the next."""
    return period_s * np.array(
        [limits.linear_accel_m_s2, limits.linear_accel_m_s2, limits.yaw_accel_rad_s2]
    )


def ramped(command: np.ndarray, target: np.ndarray, step: np.ndarray) -> np.ndarray:
    """The command one MPC sample on, towards ``target``, rate-limited by ``step``.

    Speeding up is limited, slowing down is not: the steps end with the command;
    reversing (a sign change) is speeding up in the other direction. Every command
    source that ramps (a scenario, a keyboard) ramps with this, so a keyboard's session
    replayed as a scenario gets the same command bit for bit.
    """
    slowing = (np.abs(target) < np.abs(command)) & (target * command >= 0.0)
    return np.where(slowing, target, command + np.clip(target - command, -step, step))
