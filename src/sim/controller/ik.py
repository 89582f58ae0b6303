r"""Whole-body differential inverse kinematics of Talos, one 1 kHz tick at a time.

Every tick turns task targets (CoM, both soles in 6D, torso orientation) into the next
configuration of a *reference robot*: the IK's own configuration q, integrated as
q ← q ⊕ v dt, never reset to the measured state (the stabiliser corrects the targets
instead). Its joints are the position targets of MuJoCo's actuators.

The velocity v solves a weighted, damped least-squares problem over the tasks,

.. math::

    \min_v \sum_i w_i \| J_i v - (K_i e_i + \dot{x}_i^*) \|^2
        + w_p \| v_j - K_p (q_j^{ref} - q_j) \|^2 + \lambda \| v \|^2
    \quad \text{s.t.} \quad v^- \le v_j \le v^+,

with e_i the task errors (world frame), J_i their Jacobians (Pinocchio, frames in
``LOCAL_WORLD_ALIGNED``: linear velocity of the frame's origin and angular velocity, both
in world axes), v_j the joint velocities and the bounds v^± the joint velocity limits
tightened so that q + v dt stays within the joint position limits. The problem is strictly
convex, so when the minimiser of the unconstrained problem (the normal equations, one
20 x 20 solve) is within the bounds it is the solution; only on the ticks where it is not
is the box-constrained QP handed to proxsuite. Most ticks of a walk take the first path.

Only the legs, the torso and the floating base are optimised (20 of 38 DoFs): the arms,
grippers and head are locked at half-sitting in a reduced Pinocchio model, whose bodies
keep their masses, so the CoM still counts them. Walking does not need them to move, and
the reduction halves the kinematics and the linear algebra.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from sim.controller.ik_targets import IkConfig, IkTargets
from sim.errors import BadInput
from sim.maths import yaw_of_rotation
from sim.robot.model import Robot

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_UNBOUNDED = 1e10  # a box bound proxsuite treats as none


def _yaw_rotation(yaw_rad: float, out: np.ndarray) -> np.ndarray:
    """Write Rz(yaw) into ``out`` (3, 3)."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = c, -s, s, c
    return out


def reduced_model(robot: Robot, joint_prefixes: tuple[str, ...]) -> tuple[pin.Model, np.ndarray]:
    """Talos with only the joints named ``joint_prefixes*`` free, the rest at half-sitting.

    Args:
        robot: the full robot.
        joint_prefixes: name prefixes of the joints kept.

    Returns:
        The reduced model (free-flyer first) and, for each of its configuration entries,
        the index of the same entry in the full model's q.
    """
    model = robot.model
    kept = [name for name in robot.actuated_joint_names if name.startswith(joint_prefixes)]
    if not kept:
        raise BadInput(f"no joint of the robot starts with any of {joint_prefixes}")
    locked = [model.getJointId(name) for name in robot.actuated_joint_names if name not in kept]
    reduced = pin.buildReducedModel(model, locked, robot.q_half_sitting)
    full_index = [0, 1, 2, 3, 4, 5, 6]
    full_index += [model.joints[model.getJointId(name)].idx_q for name in reduced.names[2:]]
    return reduced, np.array(full_index)


class WholeBodyIk:
    """Differential IK of the legs, torso and base of Talos (see the module docstring).

    Call :meth:`reset` with the initial configuration, then :meth:`solve` once per tick.

    Args:
        robot: the robot (its model is reduced here; ``robot.data`` is not used).
        config: gains, weights and limits.
    """

    def __init__(self, robot: Robot, config: IkConfig | None = None):
        self.robot = robot
        self.config = config = config or IkConfig()
        self.model, self._full_index = reduced_model(robot, config.joint_prefixes)
        self.data = self.model.createData()
        model, c = self.model, config
        nv = model.nv
        self._left = model.getFrameId(robot.left_sole_frame)
        self._right = model.getFrameId(robot.right_sole_frame)
        if not model.existFrame(c.torso_frame):
            raise BadInput(f"the robot has no frame {c.torso_frame!r} for the torso task")
        self._torso = model.getFrameId(c.torso_frame)
        # configuration of the reference robot, reduced and full
        self._q = robot.q_half_sitting[self._full_index].copy()
        self._q_full = robot.q_half_sitting.copy()
        self._q_posture = robot.q_half_sitting[self._full_index][7:].copy()
        # joint bounds
        self._q_min = model.lowerPositionLimit[7:].copy()
        self._q_max = model.upperPositionLimit[7:].copy()
        self._v_max = c.velocity_limit_scale * model.velocityLimit[6:].copy()
        self._v_lo = np.zeros(nv - 6)
        self._v_hi = np.zeros(nv - 6)
        # stacked tasks: rows 0-2 CoM, 3-8 left sole, 9-14 right sole, 15-17 torso
        self._jacobian = np.zeros((18, nv))
        self._task_velocity = np.zeros(18)
        self._sqrt_weight = np.sqrt(
            np.concatenate(
                [
                    np.full(3, c.com_weight),
                    np.full(3, c.sole_position_weight),
                    np.full(3, c.sole_orientation_weight),
                    np.full(3, c.sole_position_weight),
                    np.full(3, c.sole_orientation_weight),
                    np.full(3, c.torso_weight),
                ]
            )
        )
        self._regulariser = np.full(nv, c.damping)
        self._regulariser[6:] += c.posture_weight
        self._error = np.zeros(18)
        self._weighted_jacobian = np.zeros((18, nv))
        self._hessian = np.zeros((nv, nv))
        self._gradient = np.zeros(nv)
        self._v = np.zeros(nv)
        self._rotation_target = np.zeros((3, 3, 3))  # left, right, torso
        self._rotation_target[:, 2, 2] = 1.0
        self._rotation_error = np.zeros((3, 3))
        # the box-constrained QP, for the ticks where a joint bound is active
        self._qp = proxqp.dense.QP(nv, 0, 0, True)
        self._qp.settings.eps_abs = c.qp_eps_abs
        self._qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._qp_initialised = False
        self._qp_gradient = np.zeros(nv)
        self._box_lo = np.zeros(nv)
        self._box_hi = np.zeros(nv)
        self._box_lo[:] = -_UNBOUNDED  # the base's velocity is not bounded
        self._box_hi[:] = _UNBOUNDED
        self.limits_active = False
        self.reset(robot.q_half_sitting)

    # --- state ---------------------------------------------------------------------------

    def reset(self, q: np.ndarray) -> None:
        """Restart the reference robot at ``q`` (full Pinocchio order; locked joints ignored).

        Raises:
            BadInput: if ``q`` has the wrong size.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.robot.model.nq,):
            raise BadInput(f"q must have {self.robot.model.nq} entries, got {q.shape}")
        self._q[:] = q[self._full_index]
        self._q[3:7] /= np.linalg.norm(self._q[3:7])
        self._q_full[self._full_index] = self._q
        self._v[:] = 0.0
        self._error[:] = 0.0
        self.limits_active = False

    @property
    def q(self) -> np.ndarray:
        """Configuration of the reference robot (full Pinocchio order; a buffer: copy it)."""
        return self._q_full

    @property
    def full_q_index(self) -> np.ndarray:
        """Where the optimised configuration sits in the full q: ``q[full_q_index]``.

        Base (7 entries) then the legs and torso joints; the other entries of :attr:`q`
        stay at half-sitting.
        """
        return self._full_index

    @property
    def v(self) -> np.ndarray:
        """Velocity of the last tick over the optimised DoFs (reduced model's order)."""
        return self._v

    @property
    def jacobian(self) -> np.ndarray:
        """The last tick's stacked task Jacobian (18, nv) over the reduced model's DoFs.

        Rows: CoM (3, world), left sole (6), right sole (6), torso angular velocity (3); the
        soles in ``LOCAL_WORLD_ALIGNED`` (origin velocity, then angular velocity, world axes).
        """
        return self._jacobian

    @property
    def com_error_m(self) -> np.ndarray:
        """CoM target minus CoM at the start of the last tick, world frame [m] (3,)."""
        return self._error[0:3]

    @property
    def left_sole_error(self) -> np.ndarray:
        """Left sole error at the start of the last tick: position [m], rotation [rad] (6,).

        The rotation is ``log(R_target R^T)``, in world axes.
        """
        return self._error[3:9]

    @property
    def right_sole_error(self) -> np.ndarray:
        """Right sole error at the start of the last tick, as :attr:`left_sole_error`."""
        return self._error[9:15]

    @property
    def torso_error_rad(self) -> np.ndarray:
        """Torso orientation error at the start of the last tick, world axes [rad] (3,)."""
        return self._error[15:18]

    def current_targets(self, out: IkTargets | None = None) -> IkTargets:
        """Targets that hold the reference robot where it is (zero feedforward).

        Args:
            out: targets to overwrite (new ones by default).
        """
        targets = out if out is not None else IkTargets()
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, self._q)
        targets.com_m[:] = pin.centerOfMass(model, data, self._q)
        targets.com_vel_m_s[:] = 0.0
        left, right = data.oMf[self._left], data.oMf[self._right]
        targets.left_sole_m[:] = left.translation
        targets.left_sole_yaw_rad = yaw_of_rotation(left.rotation)
        targets.left_sole_rotation = None
        targets.left_sole_twist[:] = 0.0
        targets.right_sole_m[:] = right.translation
        targets.right_sole_yaw_rad = yaw_of_rotation(right.rotation)
        targets.right_sole_rotation = None
        targets.right_sole_twist[:] = 0.0
        targets.torso_yaw_rad = yaw_of_rotation(data.oMf[self._torso].rotation)
        targets.torso_yaw_rate_rad_s = 0.0
        return targets

    # --- the tick ------------------------------------------------------------------------

    def solve(self, targets: IkTargets) -> np.ndarray:
        """One tick: task velocities from the targets, v from the QP, q ← q ⊕ v dt.

        Args:
            targets: this tick's targets.

        Returns:
            The new configuration (full Pinocchio order; the joint targets are ``q[7:]``).
            It is an internal buffer, overwritten by the next tick: copy what you keep.
        """
        c, model, data, q = self.config, self.model, self.data, self._q
        jacobian, error, velocity = self._jacobian, self._error, self._task_velocity
        # kinematics, once
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jacobian[0:3] = pin.jacobianCenterOfMass(model, data, False)
        jacobian[3:9] = pin.getFrameJacobian(model, data, self._left, _LWA)
        jacobian[9:15] = pin.getFrameJacobian(model, data, self._right, _LWA)
        jacobian[15:18] = pin.getFrameJacobian(model, data, self._torso, _LWA)[3:6]
        # errors
        np.subtract(targets.com_m, data.com[0], out=error[0:3])
        tg = targets
        self._sole_error(0, tg.left_sole_m, tg.left_sole_yaw_rad, tg.left_sole_rotation)
        self._sole_error(1, tg.right_sole_m, tg.right_sole_yaw_rad, tg.right_sole_rotation)
        torso_target = _yaw_rotation(targets.torso_yaw_rad, self._rotation_target[2])
        np.matmul(torso_target, data.oMf[self._torso].rotation.T, out=self._rotation_error)
        error[15:18] = pin.log3(self._rotation_error)
        # task velocities: K e + feedforward (the CoM error clipped)
        com_error = np.linalg.norm(error[0:3])
        com_scale = min(1.0, c.com_max_error_m / com_error) if com_error > 0.0 else 1.0
        np.multiply(error[0:3], c.com_gain * com_scale, out=velocity[0:3])
        velocity[0:3] += targets.com_vel_m_s
        np.multiply(error[3:15], c.sole_gain, out=velocity[3:15])
        velocity[3:9] += targets.left_sole_twist
        velocity[9:15] += targets.right_sole_twist
        np.multiply(error[15:18], c.torso_gain, out=velocity[15:18])
        velocity[17] += targets.torso_yaw_rate_rad_s
        # normal equations: (Jᵀ W J + R) v = Jᵀ W (K e + ẋ*) + w_p K_p (q_ref - q)
        weighted = np.multiply(jacobian, self._sqrt_weight[:, None], out=self._weighted_jacobian)
        hessian = np.matmul(weighted.T, weighted, out=self._hessian)
        hessian.flat[:: model.nv + 1] += self._regulariser
        velocity *= self._sqrt_weight
        gradient = np.matmul(weighted.T, velocity, out=self._gradient)
        gradient[6:] += (c.posture_weight * c.posture_gain) * (self._q_posture - q[7:])
        self._update_bounds()
        self._solve_velocity()
        # integrate the reference robot
        q[:] = pin.integrate(model, q, self._v * c.dt_s)
        self._q_full[self._full_index] = q
        return self._q_full

    def _sole_error(
        self, side: int, position_m: np.ndarray, yaw_rad: float, rotation: np.ndarray | None
    ) -> None:
        """Write a sole's 6D error (position, then log(R* Rᵀ)); side 0 is left, 1 right."""
        out = self._error[3 + 6 * side : 9 + 6 * side]
        placement = self.data.oMf[self._right if side else self._left]
        np.subtract(position_m, placement.translation, out=out[0:3])
        if rotation is None:
            rotation = _yaw_rotation(yaw_rad, self._rotation_target[side])
        np.matmul(rotation, placement.rotation.T, out=self._rotation_error)
        out[3:6] = pin.log3(self._rotation_error)

    def _update_bounds(self) -> None:
        """Joint velocity bounds: the velocity limits, tightened so q + v dt stays in limits.

        A joint outside its position limits (a reset there) is brought back in at no more
        than its velocity limit.
        """
        dt, q_joints, v_max = self.config.dt_s, self._q[7:], self._v_max
        np.subtract(self._q_min, q_joints, out=self._v_lo)
        np.subtract(self._q_max, q_joints, out=self._v_hi)
        for bound in (self._v_lo, self._v_hi):
            bound /= dt
            np.clip(bound, -v_max, v_max, out=bound)

    def _solve_velocity(self) -> None:
        """The minimiser of the tick's QP: the normal equations' solution if it is in bounds.

        The QP is strictly convex, so when the unconstrained minimiser satisfies the bounds it
        is the QP's solution; only when it does not is the box-constrained QP handed to
        proxsuite (warm-started from its previous solution, as bounds tend to stay active
        over consecutive ticks).
        """
        v, v_joints = self._v, self._v[6:]
        v[:] = np.linalg.solve(self._hessian, self._gradient)
        if ((v_joints >= self._v_lo) & (v_joints <= self._v_hi)).all():
            self.limits_active = False
            return
        self.limits_active = True
        qp = self._qp
        self._box_lo[6:] = self._v_lo
        self._box_hi[6:] = self._v_hi
        np.negative(self._gradient, out=self._qp_gradient)
        if self._qp_initialised:
            qp.update(
                H=self._hessian,
                g=self._qp_gradient,
                l_box=self._box_lo,
                u_box=self._box_hi,
                update_preconditioner=False,
            )
        else:
            qp.init(H=self._hessian, g=self._qp_gradient, l_box=self._box_lo, u_box=self._box_hi)
            self._qp_initialised = True
        qp.solve()
        if qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED:
            v[:] = qp.results.x
        np.clip(v_joints, self._v_lo, self._v_hi, out=v_joints)
