"""Whole-body IK of Talos as a list of tasks: :class:`WholeBodyIk` and its targets.

- :mod:`.task`: what a task is (error, Jacobian, weight), for the solver.
- :mod:`.tasks`: the walking IK's tasks (CoM, sole 6D, torso orientation, posture).
- :mod:`.limits`: joint position and velocity limits as per-tick velocity bounds.
- :mod:`.solver`: the weighted least-squares solve, one 1 kHz tick at a time.
- :mod:`.targets`: :class:`IkTargets` (what is tracked) and :class:`IkConfig` (gains,
  weights, limits).
"""

from sim.controller.ik.limits import JointVelocityBounds
from sim.controller.ik.solver import WholeBodyIk, reduced_model
from sim.controller.ik.targets import IkConfig, IkTargets
from sim.controller.ik.task import JointTask, Task
from sim.controller.ik.tasks import (
    ComTask,
    PostureTask,
    SoleTask,
    TorsoOrientationTask,
    default_tasks,
)

__all__ = [
    "ComTask",
    "IkConfig",
    "IkTargets",
    "JointTask",
    "JointVelocityBounds",
    "PostureTask",
    "SoleTask",
    "Task",
    "TorsoOrientationTask",
    "WholeBodyIk",
    "default_tasks",
    "reduced_model",
]
