"""Joint limits of the whole-body IK as bounds on the next tick's joint velocities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class JointVelocityBounds:
    """Bounds v⁻ ≤ v_j ≤ v⁺ on the joint velocities of one tick [rad/s].

    They are the model's velocity limits (scaled), tightened so that q + v dt stays within
    the joint position limits. A joint outside its position limits (a reset there) is
    brought back in at no more than its velocity limit. The floating base is not bounded.

    Args:
        model: the IK's (reduced) model; its joints' position and velocity limits are used.
        velocity_limit_scale: fraction of the model's velocity limits allowed.

    Attributes:
        q_min: lower joint position limits [rad] (nq - 7,).
        q_max: upper joint position limits [rad] (nq - 7,).
        v_max: joint velocity limits [rad/s] (nv - 6,).
        lower: the last :meth:`update`'s lower bounds v⁻ [rad/s] (nv - 6,).
        upper: the last :meth:`update`'s upper bounds v⁺ [rad/s] (nv - 6,).
    """

    def __init__(self, model: pin.Model, velocity_limit_scale: float = 1.0):
        self.q_min = model.lowerPositionLimit[7:].copy()
        self.q_max = model.upperPositionLimit[7:].copy()
        self.v_max = velocity_limit_scale * model.velocityLimit[6:].copy()
        self._minus_v_max = -self.v_max
        # lower and upper as the rows of one array: each step of update() is one call
        self._position_limits = np.stack([self.q_min, self.q_max])
        self._bounds = np.zeros((2, model.nv - 6))
        self.lower, self.upper = self._bounds

    def update(self, q_joints: np.ndarray, dt_s: float) -> None:
        """Set :attr:`lower` and :attr:`upper` for a tick starting at ``q_joints`` [rad].

        Args:
            q_joints: joint positions (the reduced q[7:]) [rad].
            dt_s: tick period [s].
        """
        bounds = self._bounds
        np.subtract(self._position_limits, q_joints, out=bounds)
        bounds /= dt_s
        # np.clip(bounds, -v_max, v_max)'s result, without its Python layers
        np.maximum(bounds, self._minus_v_max, out=bounds)
        np.minimum(bounds, self.v_max, out=bounds)

    def hold(self, v_joints: np.ndarray) -> bool:
        """Whether joint velocities ``v_joints`` [rad/s] are within the bounds."""
        return bool(((v_joints >= self.lower) & (v_joints <= self.upper)).all())

    def clip(self, v_joints: np.ndarray) -> None:
        """Clip ``v_joints`` [rad/s] into the bounds, in place."""
        np.clip(v_joints, self.lower, self.upper, out=v_joints)
