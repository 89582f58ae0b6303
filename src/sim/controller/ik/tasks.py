"""The walking IK's tasks: CoM, a 6D sole (left and right), torso orientation, posture.

Each is a :class:`~sim.controller.ik.task.Task` (rows of the least-squares problem) or a
:class:`~sim.controller.ik.task.JointTask` (the posture); see :mod:`sim.controller.ik.task`
for what the solver asks of them. Errors are target minus current, in world axes.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from sim.controller.ik.targets import IkConfig, IkTargets
from sim.controller.ik.task import LWA, JointTask, Task, frame_id, yaw_rotation
from sim.errors import BadInput
from sim.robot.model import Robot


class ComTask(Task):
    """Centre of mass position, world frame [m]; its feedforward is ``targets.com_vel_m_s``.

    The error fed back is clipped to ``max_error_m`` in norm, so an unreachable CoM target
    cannot drag the feet.

    Args:
        gain: gain K [1/s].
        weight: weight of each row [1 / (m/s)^2].
        max_error_m: norm the fed-back error is clipped to [m].
    """

    name = "com"
    dim = 3

    def __init__(self, gain: float, weight: float, max_error_m: float):
        self.gain = gain
        self.max_error_m = max_error_m
        self._weight = np.full(3, weight)

    def weight(self) -> np.ndarray:
        """See :meth:`Task.weight`."""
        return self._weight

    def jacobian(self, model: pin.Model, data: pin.Data, out: np.ndarray) -> None:
        """CoM Jacobian; also computes ``data.com[0]``, which :meth:`error` reads."""
        out[:] = pin.jacobianCenterOfMass(model, data, False)

    def error(
        self, model: pin.Model, data: pin.Data, q: np.ndarray, targets: IkTargets, out: np.ndarray
    ) -> None:
        """``targets.com_m`` minus the CoM [m]."""
        np.subtract(targets.com_m, data.com[0], out=out)

    def velocity(self, error: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """K times the clipped error, plus the feedforward [m/s]."""
        norm = math.sqrt(error.dot(error))  # as np.linalg.norm, without its overhead
        scale = min(1.0, self.max_error_m / norm) if norm > 0.0 else 1.0
        np.multiply(error, self.gain * scale, out=out)
        out += targets.com_vel_m_s


class _FrameTask(Task):
    """A task on one frame of the robot: binding, weights and the orientation error.

    Args:
        frame: the frame's name.
        gain: gain K [1/s].
        weight: (dim,) weight of each row.
    """

    def __init__(self, frame: str, gain: float, weight: np.ndarray):
        self.frame = frame
        self.gain = gain
        self._weight = weight
        self._frame_id = -1
        self._rotation_target = np.zeros((3, 3))
        self._rotation_target[2, 2] = 1.0
        self._rotation_error = np.zeros((3, 3))

    def bind(self, model: pin.Model) -> None:
        """See :meth:`Task.bind`."""
        self._frame_id = frame_id(model, self.frame, self.name)

    def weight(self) -> np.ndarray:
        """See :meth:`Task.weight`."""
        return self._weight

    def _orientation_error(self, target: np.ndarray, rotation: np.ndarray, out: np.ndarray):
        """``log(R* Rᵀ)`` of a target R* against the frame's rotation R, world axes [rad]."""
        target.dot(rotation.T, out=self._rotation_error)  # np.matmul's result, sooner
        out[:] = pin.log3(self._rotation_error)


class SoleTask(_FrameTask):
    """A sole's 6D placement: position [m] then orientation [rad], world axes.

    The error is the position difference then ``log(R* Rᵀ)``; the target orientation R* is
    the targets' ``*_sole_rotation`` when set, else ``Rz(*_sole_yaw_rad)``. The feedforward
    is ``*_sole_twist``.

    Args:
        side: ``"left"`` or ``"right"``: which sole, and which fields of the targets.
        frame: the sole frame's name.
        gain: gain K of position and orientation [1/s].
        position_weight: weight of the position rows [1 / (m/s)^2].
        orientation_weight: weight of the orientation rows [1 / (rad/s)^2].
    """

    dim = 6

    def __init__(
        self,
        side: str,
        frame: str,
        gain: float,
        position_weight: float,
        orientation_weight: float,
    ):
        if side not in ("left", "right"):
            raise BadInput(f"a sole is 'left' or 'right', not {side!r}")
        self.name = f"{side}_sole"
        self._left = side == "left"
        weight = np.concatenate([np.full(3, position_weight), np.full(3, orientation_weight)])
        super().__init__(frame, gain, weight)

    def jacobian(self, model: pin.Model, data: pin.Data, out: np.ndarray) -> None:
        """The sole frame's Jacobian (6, nv), ``LOCAL_WORLD_ALIGNED``."""
        out[:] = pin.getFrameJacobian(model, data, self._frame_id, LWA)

    def error(
        self, model: pin.Model, data: pin.Data, q: np.ndarray, targets: IkTargets, out: np.ndarray
    ) -> None:
        """Position error [m] then rotation error [rad], world axes."""
        if self._left:
            position, yaw, rotation = (
                targets.left_sole_m,
                targets.left_sole_yaw_rad,
                targets.left_sole_rotation,
            )
        else:
            position, yaw, rotation = (
                targets.right_sole_m,
                targets.right_sole_yaw_rad,
                targets.right_sole_rotation,
            )
        placement = data.oMf[self._frame_id]
        np.subtract(position, placement.translation, out=out[0:3])
        if rotation is None:
            rotation = yaw_rotation(yaw, self._rotation_target)
        self._orientation_error(rotation, placement.rotation, out[3:6])

    def velocity(self, error: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """K e plus the sole's feedforward twist."""
        np.multiply(error, self.gain, out=out)
        out += targets.left_sole_twist if self._left else targets.right_sole_twist


class TorsoOrientationTask(_FrameTask):
    """Orientation of a trunk frame: pitch 0, yaw and roll from the targets.

    The yaw is ``targets.torso_yaw_rad``, the roll ``targets.torso_roll_rad`` about the
    heading's x axis (0 but for the hip strategy). The error is ``log(R* Rᵀ)`` in world
    axes [rad]; the feedforward is the yaw rate ``targets.torso_yaw_rate_rad_s`` about
    world z, and the roll rate about the heading's x axis.

    Args:
        frame: the frame's name (``base_link`` is the waist, where the IMU is).
        gain: gain K [1/s].
        weight: weight of each row [1 / (rad/s)^2].
    """

    name = "torso"
    dim = 3

    def __init__(self, frame: str, gain: float, weight: float):
        super().__init__(frame, gain, np.full(3, weight))

    def jacobian(self, model: pin.Model, data: pin.Data, out: np.ndarray) -> None:
        """The angular rows (3, nv) of the frame's ``LOCAL_WORLD_ALIGNED`` Jacobian."""
        out[:] = pin.getFrameJacobian(model, data, self._frame_id, LWA)[3:6]

    def error(
        self, model: pin.Model, data: pin.Data, q: np.ndarray, targets: IkTargets, out: np.ndarray
    ) -> None:
        """Rotation error, world axes [rad]."""
        target = yaw_rotation(targets.torso_yaw_rad, self._rotation_target)
        if targets.torso_roll_rad != 0.0:
            c, s = math.cos(targets.torso_roll_rad), math.sin(targets.torso_roll_rad)
            target = target @ np.array(((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)))
        self._orientation_error(target, data.oMf[self._frame_id].rotation, out)

    def velocity(self, error: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """K e plus the yaw rate about world z and the roll rate about the heading's x [rad/s]."""
        np.multiply(error, self.gain, out=out)
        out[2] += targets.torso_yaw_rate_rad_s
        if targets.torso_roll_rate_rad_s != 0.0:
            yaw = targets.torso_yaw_rad
            out[0] += targets.torso_roll_rate_rad_s * math.cos(yaw)
            out[1] += targets.torso_roll_rate_rad_s * math.sin(yaw)


class PostureTask(JointTask):
    """Every optimised joint toward a reference posture: ``u = K (q_ref - q)`` [rad/s].

    Settles the redundancy; its weight is small. The reference is given for the full
    robot and each optimised joint's entry is picked by name when the task is bound, so the
    same task serves any choice of optimised joints.

    Args:
        full_model: the full robot's model, the one ``q_full`` is ordered for.
        q_full: reference configuration of the full robot (e.g. half-sitting) [rad].
        gain: gain K [1/s].
        weight: weight per joint [1 / (rad/s)^2].

    Attributes:
        q_reference: the reference of the optimised joints (the reduced q[7:]) [rad], set
            by :meth:`bind`.
    """

    name = "posture"

    def __init__(self, full_model: pin.Model, q_full: np.ndarray, gain: float, weight: float):
        self.gain = gain
        self._full_model = full_model
        self._q_full = np.array(q_full, dtype=float)
        self._scaled_gain = weight * gain
        self._weight_per_joint = weight
        self.q_reference = np.zeros(0)
        self.dofs = slice(6, 6)
        self._weight = np.zeros(0)
        self._term = np.zeros(0)

    def bind(self, model: pin.Model) -> None:
        """Pick the reference of ``model``'s joints (1-DoF each) from the full one.

        Raises:
            BadInput: if a joint of ``model`` is not in the full model.
        """
        full = self._full_model
        missing = [name for name in model.names[2:] if not full.existJointName(name)]
        if missing:
            raise BadInput(f"the posture's model has no joints {missing}")
        index = [full.joints[full.getJointId(name)].idx_q for name in model.names[2:]]
        self.q_reference = self._q_full[index]
        self.dofs = slice(6, model.nv)
        self._weight = np.full(model.nv - 6, self._weight_per_joint)
        self._term = np.zeros(model.nv - 6)

    def weight(self) -> np.ndarray:
        """See :meth:`JointTask.weight`."""
        return self._weight

    def add_gradient(self, q: np.ndarray, targets: IkTargets, out: np.ndarray) -> None:
        """Add ``w K (q_ref - q)`` to ``out``."""
        np.subtract(self.q_reference, q[7:], out=self._term)
        self._term *= self._scaled_gain
        out += self._term


def default_tasks(robot: Robot, config: IkConfig) -> list[Task | JointTask]:
    """The walking IK's tasks: CoM, left sole, right sole, torso, posture (in this order).

    Args:
        robot: the robot (its sole frames, and half-sitting as the posture's reference).
        config: gains and weights.
    """
    c = config
    return [
        ComTask(c.com_gain, c.com_weight, c.com_max_error_m),
        SoleTask(
            "left",
            robot.left_sole_frame,
            c.sole_gain,
            c.sole_position_weight,
            c.sole_orientation_weight,
        ),
        SoleTask(
            "right",
            robot.right_sole_frame,
            c.sole_gain,
            c.sole_position_weight,
            c.sole_orientation_weight,
        ),
        TorsoOrientationTask(c.torso_frame, c.torso_gain, c.torso_weight),
        PostureTask(robot.model, robot.q_half_sitting, c.posture_gain, c.posture_weight),
    ]
