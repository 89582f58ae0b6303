"""Where the walker's velocity command comes from: anything that gives one for a time.

A scenario file is one command source (:class:`sim.scenario.Scenario`); a keyboard, a
joystick or a sweep can be another. The walker holds the command it is given over its
horizon, as a joystick's is held: it is not told the future.
"""

from typing import Protocol

import numpy as np


class CommandSource(Protocol):
    """A velocity command over time.

    A source may also give ``target_at(t_s)``, the (3,) command it ramps towards (a
    scenario's segment, a keyboard's target): online stepping then stands only when the
    target is zero too, as a reversal ramps the command through zero.
    """

    def velocity_at(self, t_s: float) -> np.ndarray:
        """The command at time ``t_s``: (3,) v_x [m/s], v_y [m/s], ω_z [rad/s], heading frame."""
        ...


def held_over_horizon(velocity: np.ndarray, horizon: int) -> np.ndarray:
    """(horizon, 3) the command repeated at every horizon sample."""
    return np.repeat(np.asarray(velocity, dtype=float)[None, :], horizon, axis=0)
