r"""What a task of the whole-body IK is: one object with an error, a Jacobian and a weight.

A :class:`Task` is ``dim`` rows of the IK's weighted least-squares problem,

.. math::

    w \, \| J v - (K e + \dot{x}^*) \|^2,

with e its error (target minus current, world frame), J its Jacobian over the reduced
model's DoFs (Pinocchio frames in ``LOCAL_WORLD_ALIGNED``: the frame origin's linear
velocity, then the angular velocity, both in world axes), K e + ẋ* its commanded task
velocity and w its weight per row. The solver stacks the rows of every task of its list,
in list order, into one matrix; each tick it calls, task after task, :meth:`Task.jacobian`,
:meth:`Task.error` and :meth:`Task.velocity`, each writing into the task's own rows of the
solver's preallocated buffers (no per-tick allocation here).

A :class:`JointTask` (the posture) acts on joint coordinates directly: its Jacobian is a
selection of DoFs, so ``JᵀWJ`` is diagonal and the solver adds it to the Hessian's diagonal
and its term to the gradient instead of stacking rows.

The walking IK's tasks are in :mod:`sim.controller.ik.tasks`. To add one, subclass
:class:`Task` (in any file) and put an instance in the solver's task list; a task that
reads its target from its own attributes needs no field of
:class:`~sim.controller.ik.targets.IkTargets`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np
import pinocchio as pin

from sim.controller.ik.targets import IkTargets
from sim.errors import BadInput

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def yaw_rotation(yaw_rad: float, out: np.ndarray) -> np.ndarray:
    """Write Rz(yaw) into ``out`` (3, 3), whose third row and column must be (0, 0, 1)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    out[:2, :2] = ((c, -s), (s, c))  # one write: fewer NumPy calls than four
    return out


def frame_id(model: pin.Model, name: str, what: str) -> int:
    """The id of frame ``name`` in ``model``.

    Raises:
        BadInput: if the model has no such frame.
    """
    if not model.existFrame(name):
        raise BadInput(f"the robot has no frame {name!r} for the {what} task")
    return model.getFrameId(name)


class Task(ABC):
    """Rows of the IK's least-squares problem (see the module docstring).

    Attributes:
        name: what the solver calls the task (``ik.rows[name]``); unique in a task list.
        dim: number of rows.
    """

    name: str
    dim: int

    def bind(self, model: pin.Model) -> None:  # noqa: B027 - optional hook
        """Look up what the task needs in the solver's (reduced) model, once.

        Raises:
            BadInput: if the model lacks something the task needs.
        """

    @abstractmethod
    def weight(self) -> np.ndarray:
        """Weight of each row (dim,), cost per squared task velocity (e.g. 1 / (m/s)^2).

        Read once, when the solver is built (after :meth:`bind`).
        """

    @abstractmethod
    def jacobian(self, model: pin.Model, data: pin.Data, out: np.ndarray) -> None:
        """Write the task Jacobian (dim, nv) into ``out``.

        Called after ``computeJointJacobians`` at the tick's start-of-tick configuration
        (joint placements and Jacobians). Frame placements are not updated for all frames:
        ``getFrameJacobian`` updates its frame's ``data.oMf``, which :meth:`error` may read.
        """

    @abstractmethod
    def error(
        self, model: pin.Model, data: pin.Data, q: np.ndarray, targets: IkTargets, out: np.ndarray
    ) -> None:
        """Write the task error (dim,), target minus current, into ``out``.

        Called after :meth:`jacobian` of every task; ``q`` is the reduced configuration.
        """

    @abstractmethod
    def velocity(self, error: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """Write the commanded task velocity K e + ẋ* (dim,) into ``out``."""


class JointTask(ABC):
    """A task on joint coordinates, folded into the normal equations without rows.

    Its cost is ``Σ_j w_j (v_j - u_j)^2`` over the DoFs :attr:`dofs`, which adds ``w`` to
    the Hessian's diagonal and ``w u`` to the gradient.

    Attributes:
        name: what the task is called; unique in a task list.
        dofs: the DoFs it acts on (a slice of the reduced model's velocity vector).
    """

    name: str
    dofs: slice

    def bind(self, model: pin.Model) -> None:  # noqa: B027 - optional hook
        """Look up what the task needs in the solver's (reduced) model, once."""

    @abstractmethod
    def weight(self) -> np.ndarray:
        """Weight of each DoF in :attr:`dofs`, cost per squared velocity [1 / (rad/s)^2].

        Read once, when the solver is built (after :meth:`bind`).
        """

    @abstractmethod
    def add_gradient(self, q: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """Add ``w u`` to ``out``, the gradient's entries over :attr:`dofs`."""
