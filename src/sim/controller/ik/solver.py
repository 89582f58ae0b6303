r"""Whole-body differential inverse kinematics of Talos, one 1 kHz tick at a time.

Every tick turns task targets into the next configuration of a *reference robot*: the IK's
own configuration q, integrated as q ← q ⊕ v dt, never reset to the measured state (the
stabiliser corrects the targets instead). Its joints are the position targets of MuJoCo's
actuators.

The velocity v solves a weighted, damped least-squares problem over a list of tasks
(:mod:`sim.controller.ik.tasks`; by default CoM, both soles in 6D, torso orientation and
posture),

.. math::

    \min_v \sum_i w_i \| J_i v - (K_i e_i + \dot{x}_i^*) \|^2
        + w_p \| v_j - K_p (q_j^{ref} - q_j) \|^2 + \lambda \| v \|^2
    \quad \text{s.t.} \quad v^- \le v_j \le v^+,

with e_i the task errors (world frame), J_i their Jacobians (Pinocchio, frames in
``LOCAL_WORLD_ALIGNED``: linear velocity of the frame's origin and angular velocity, both
in world axes), v_j the joint velocities and the bounds v^± the joint velocity limits
tightened so that q + v dt stays within the joint position limits
(:mod:`sim.controller.ik.limits`). The rows of the tasks are stacked, in list order, into
one matrix. The problem is strictly convex, so when the minimiser of the unconstrained
problem (the normal equations, one nv x nv solve) is within the bounds it is the solution;
only on the ticks where it is not is the box-constrained QP handed to proxsuite. Most ticks
of a walk take the first path.

Only the legs, the torso and the floating base are optimised (20 of 38 DoFs) by default:
the arms, grippers and head are locked at half-sitting in a reduced Pinocchio model, whose
bodies keep their masses, so the CoM still counts them. Walking does not need them to move,
and the reduction halves the kinematics and the linear algebra.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from sim.controller.ik.limits import JointVelocityBounds
from sim.controller.ik.targets import IkConfig, IkTargets
from sim.controller.ik.task import JointTask, Task
from sim.controller.ik.tasks import default_tasks
from sim.errors import BadInput
from sim.maths import yaw_of_rotation
from sim.robot.model import Robot

_UNBOUNDED = 1e10  # a box bound proxsuite treats as none

try:
    # the LAPACK gesv gufunc that np.linalg.solve calls, called directly (same result): the
    # normal equations are positive definite (damped), so the checks around it buy nothing
    from numpy.linalg._umath_linalg import solve1 as _gesv
except ImportError:  # another numpy layout: the public function

    def _gesv(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
        out[:] = np.linalg.solve(a, b)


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
        config: gains, weights, limits and the joints optimised.
        tasks: the tasks, in the order their rows are stacked; by default
            :func:`~sim.controller.ik.tasks.default_tasks` (CoM, left sole, right sole,
            torso, posture toward half-sitting). Each is bound to the reduced model here.
            The properties :attr:`com_error_m`, :attr:`left_sole_error`,
            :attr:`right_sole_error` and :attr:`torso_error_rad` need the tasks of those
            names, as does :meth:`current_targets` need the sole and torso frames.

    Raises:
        BadInput: if a task's frame is missing from the model, or two tasks share a name.
    """

    def __init__(
        self,
        robot: Robot,
        config: IkConfig | None = None,
        tasks: Sequence[Task | JointTask] | None = None,
    ):
        self.robot = robot
        self.config = config = config or IkConfig()
        self.model, self._full_index = reduced_model(robot, config.joint_prefixes)
        self.data = self.model.createData()
        model, c = self.model, config
        nv = model.nv
        # configuration of the reference robot, reduced and full
        self._q = robot.q_half_sitting[self._full_index].copy()
        self._q_full = robot.q_half_sitting.copy()
        if tasks is None:
            tasks = default_tasks(robot, c)
        self.tasks: tuple[Task | JointTask, ...] = tuple(tasks)
        names = [task.name for task in self.tasks]
        if len(set(names)) != len(names):
            raise BadInput(f"two IK tasks share a name: {names}")
        for task in self.tasks:
            task.bind(model)
        self._row_tasks = [task for task in self.tasks if isinstance(task, Task)]
        joint_tasks = [task for task in self.tasks if isinstance(task, JointTask)]
        # the stacked rows: each task's slice of the Jacobian, error and task velocity
        n_rows = sum(task.dim for task in self._row_tasks)
        self._jacobian = np.zeros((n_rows, nv))
        self._error = np.zeros(n_rows)
        self._task_velocity = np.zeros(n_rows)
        self.rows: dict[str, slice] = {}
        start = 0
        for task in self._row_tasks:
            self.rows[task.name] = slice(start, start + task.dim)
            start += task.dim
        self._views = [
            (task, self._jacobian[self.rows[task.name]], self._error[self.rows[task.name]],
             self._task_velocity[self.rows[task.name]])
            for task in self._row_tasks
        ]  # fmt: skip
        weights = [task.weight() for task in self._row_tasks]
        self._sqrt_weight = np.sqrt(np.concatenate(weights)) if weights else np.zeros(0)
        self._sqrt_weight_column = self._sqrt_weight[:, None]
        self._regulariser = np.full(nv, c.damping)
        for task in joint_tasks:
            self._regulariser[task.dofs] += task.weight()
        self._weighted_jacobian = np.zeros((n_rows, nv))
        self._weighted_jacobian_t = self._weighted_jacobian.T  # a view, made once
        self._hessian = np.zeros((nv, nv))
        self._hessian_diagonal = self._hessian.reshape(-1)[:: nv + 1]
        self._gradient = np.zeros(nv)
        self._joint_views = [(task, self._gradient[task.dofs]) for task in joint_tasks]
        self._v = np.zeros(nv)
        self._v_joints = self._v[6:]
        self._q_joints = self._q[7:]
        self._step = np.zeros(nv)
        self._frames = (
            model.getFrameId(robot.left_sole_frame),
            model.getFrameId(robot.right_sole_frame),
            model.getFrameId(c.torso_frame) if model.existFrame(c.torso_frame) else -1,
        )
        self.bounds = JointVelocityBounds(model, c.velocity_limit_scale)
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
        self._native = None
        if c.backend == "cpp":
            from sim.controller.ik.native import NativeTick

            self._native = NativeTick(self)
        elif c.backend != "python":
            raise BadInput(f"the IK's backend is 'python' or 'cpp', not {c.backend!r}")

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

        Base (7 entries) then the optimised joints; the other entries of :attr:`q` stay at
        half-sitting.
        """
        return self._full_index

    @property
    def v(self) -> np.ndarray:
        """Velocity of the last tick over the optimised DoFs (reduced model's order)."""
        return self._v

    @property
    def jacobian(self) -> np.ndarray:
        """The last tick's stacked task Jacobian (rows, nv) over the reduced model's DoFs.

        Task ``name``'s rows are ``jacobian[rows[name]]``. By default: CoM (3, world), left
        sole (6), right sole (6), torso angular velocity (3); the soles in
        ``LOCAL_WORLD_ALIGNED`` (origin velocity, then angular velocity, world axes).
        """
        return self._jacobian

    @property
    def error(self) -> np.ndarray:
        """The last tick's stacked task errors at the start of the tick (rows,)."""
        return self._error

    @property
    def com_error_m(self) -> np.ndarray:
        """CoM target minus CoM at the start of the last tick, world frame [m] (3,)."""
        return self._error[self.rows["com"]]

    @property
    def left_sole_error(self) -> np.ndarray:
        """Left sole error at the start of the last tick: position [m], rotation [rad] (6,).

        The rotation is ``log(R_target R^T)``, in world axes.
        """
        return self._error[self.rows["left_sole"]]

    @property
    def right_sole_error(self) -> np.ndarray:
        """Right sole error at the start of the last tick, as :attr:`left_sole_error`."""
        return self._error[self.rows["right_sole"]]

    @property
    def torso_error_rad(self) -> np.ndarray:
        """Torso orientation error at the start of the last tick, world axes [rad] (3,)."""
        return self._error[self.rows["torso"]]

    def current_targets(self, out: IkTargets | None = None) -> IkTargets:
        """Targets that hold the reference robot where it is (zero feedforward).

        Args:
            out: targets to overwrite (new ones by default).

        Raises:
            BadInput: if the model has no frame ``config.torso_frame``.
        """
        left_id, right_id, torso_id = self._frames
        if torso_id < 0:
            raise BadInput(f"the robot has no frame {self.config.torso_frame!r}")
        targets = out if out is not None else IkTargets()
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, self._q)
        targets.com_m[:] = pin.centerOfMass(model, data, self._q)
        targets.com_vel_m_s[:] = 0.0
        left, right = data.oMf[left_id], data.oMf[right_id]
        targets.left_sole_m[:] = left.translation
        targets.left_sole_yaw_rad = yaw_of_rotation(left.rotation)
        targets.left_sole_rotation = None
        targets.left_sole_twist[:] = 0.0
        targets.right_sole_m[:] = right.translation
        targets.right_sole_yaw_rad = yaw_of_rotation(right.rotation)
        targets.right_sole_rotation = None
        targets.right_sole_twist[:] = 0.0
        targets.torso_yaw_rad = yaw_of_rotation(data.oMf[torso_id].rotation)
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
        if self._native is not None:
            return self._solve_native(targets)
        model, data, q = self.model, self.data, self._q
        # kinematics once (joint placements and Jacobians); then each task's rows
        pin.computeJointJacobians(model, data, q)
        for task, jacobian, error, velocity in self._views:
            task.jacobian(model, data, jacobian)
            task.error(model, data, q, targets, error)
            task.velocity(error, targets, velocity)
        # normal equations: (Jᵀ W J + R) v = Jᵀ W (K e + ẋ*) + Σ joint tasks' w u
        weighted = np.multiply(
            self._jacobian, self._sqrt_weight_column, out=self._weighted_jacobian
        )
        # ndarray.dot: the BLAS calls of np.matmul (syrk, gemv), with less Python around them
        weighted_t = self._weighted_jacobian_t
        weighted_t.dot(weighted, out=self._hessian)
        self._hessian_diagonal += self._regulariser
        velocity = self._task_velocity
        velocity *= self._sqrt_weight
        weighted_t.dot(velocity, out=self._gradient)
        for task, gradient in self._joint_views:
            task.add_gradient(q, targets, gradient)
        self.bounds.update(self._q_joints, self.config.dt_s)
        self._solve_velocity()
        # integrate the reference robot
        np.multiply(self._v, self.config.dt_s, out=self._step)
        q[:] = pin.integrate(model, q, self._step)
        self._q_full[self._full_index] = q
        return self._q_full

    @property
    def flat_targets(self) -> np.ndarray | None:
        """The C++ tick's flat targets for :meth:`solve_flat`; None on the Python backend.

        30 floats, world frame: the CoM (3) and its feedforward velocity (3), then for the
        left and the right sole its origin (3) and twist (6, linear then angular), then the
        left and the right sole's yaw, roll and pitch (R = Rz(yaw) Ry(pitch) Rx(roll)).
        Written in one go by the caller, read by the library with no copy on the way.
        """
        return None if self._native is None else self._native.flat_targets

    def solve_flat(self, torso_yaw_rad: float, torso_yaw_rate_rad_s: float = 0.0) -> np.ndarray:
        """:meth:`solve` on the C++ backend from :attr:`flat_targets` and the torso's yaw.

        The same tick as :meth:`solve` with the same targets, the sole rotations made in
        C++ from their angles; the buffer :meth:`solve` returns.
        """
        native = self._native
        return self._after_native(native.tick_flat(torso_yaw_rad, torso_yaw_rate_rad_s))

    def _solve_native(self, targets: IkTargets) -> np.ndarray:
        """:meth:`solve` in C++ (:mod:`sim.controller.ik.native`); the box QP stays here."""
        return self._after_native(self._native.tick(targets))

    def _after_native(self, bound_active: bool) -> np.ndarray:
        """The box QP and the integration when the C++ tick found a bound active."""
        native = self._native
        if bound_active:
            self.limits_active = True
            self._solve_box_qp()
            native.integrate()
        else:
            self.limits_active = False
        return self._q_full

    def _solve_velocity(self) -> None:
        """The minimiser of the tick's QP: the normal equations' solution if it is in bounds.

        The QP is strictly convex, so when the unconstrained minimiser satisfies the bounds it
        is the QP's solution; only when it does not is the box-constrained QP handed to
        proxsuite (warm-started from its previous solution, as bounds tend to stay active
        over consecutive ticks).
        """
        v, v_joints, bounds = self._v, self._v_joints, self.bounds
        _gesv(self._hessian, self._gradient, out=v)
        if bounds.hold(v_joints):
            self.limits_active = False
            return
        self.limits_active = True
        self._solve_box_qp()

    def _solve_box_qp(self) -> None:
        """The velocity from the box-constrained QP (proxsuite), clipped into the bounds."""
        v, v_joints, bounds = self._v, self._v_joints, self.bounds
        qp = self._qp
        self._box_lo[6:] = bounds.lower
        self._box_hi[6:] = bounds.upper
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
        bounds.clip(v_joints)
