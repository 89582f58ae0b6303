"""Watching a full-model run while it goes: the seam for viewers, live streams, teleoperation.

A :class:`RunObserver` is called by the walking loop (:func:`sim.runs.full.simulate_full`)
at the start, around every 1 ms tick and at the end. It sees the simulated world and the
controller but must not change the controller's decisions, so a run with observers is the
same run bit for bit as one without, unless the observer acts on the world on purpose (a
viewer's mouse drag applies a force to a body before the step: ``before_step``).

An observer ends the run early by raising ``KeyboardInterrupt`` (the run then ends as
``interrupted``, its outputs written like after Ctrl-C): closing a viewer window does this.
"""

from typing import Protocol

import numpy as np

from sim.controller.walking import WalkingController
from sim.world.physics import Physics


class RunObserver(Protocol):
    """What the walking loop calls; every method may be a no-op."""

    def started(self, physics: Physics, controller: WalkingController) -> None:
        """Before the first tick, once the robot stands where the run starts."""

    def before_step(self, n: int, physics: Physics, controller: WalkingController) -> None:
        """After the controller's tick ``n``, before MuJoCo steps (pushes applied)."""

    def after_step(
        self,
        n: int,
        physics: Physics,
        controller: WalkingController,
        log: dict[str, np.ndarray],
    ) -> None:
        """After tick ``n`` is stepped and logged (``log[name][n]`` holds its values)."""

    def finished(self, end: str) -> None:
        """Once, after the last tick, whatever the end (``completed``, ``fell``, ...)."""


class NoObserver:
    """An observer that does nothing: the base to subclass for one that uses a few hooks."""

    def started(self, physics: Physics, controller: WalkingController) -> None:
        """Nothing."""

    def before_step(self, n: int, physics: Physics, controller: WalkingController) -> None:
        """Nothing."""

    def after_step(self, n, physics, controller, log) -> None:
        """Nothing."""

    def finished(self, end: str) -> None:
        """Nothing."""
