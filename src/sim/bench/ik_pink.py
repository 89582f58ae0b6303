"""The peer row of ``python -m sim bench-ik``: pink (PyPI ``pin-pink``) on the same stride.

pink (Stéphane Caron's differential IK on Pinocchio) is given our tasks, weights, gains,
damping and joints: the reduced 20-DoF model, CoM, both soles in 6D, the torso's
orientation, the posture toward half-sitting, and the joints' position and velocity limits
(pink's default limits, from the model). The objectives are the same up to a factor dt²:

- ours is ``w ‖J v − (K e + ẋ*)‖² + λ‖v‖²`` in velocities v;
- pink's is ``cost² ‖J Δq + α e‖² + λ‖Δq‖²`` in displacements Δq = v dt, with its error e
  of the opposite sign;

so pink's cost is √w, its gain α = K dt and its damping λ. pink has no feedforward
velocity: its targets are led by ẋ*/K (the point whose error, corrected at K, moves at ẋ*),
which is the feedforward written as a target. pink solves a QP with the limits as
inequalities every tick (proxsuite through qpsolvers), where ours solves the normal
equations and calls the QP only when a bound is active.

pink is not a dependency of ``sim``; the row is skipped when it is not installed.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from sim.bench.ik import tick_summary, walking_motion
from sim.controller.ik import IkConfig, WholeBodyIk, reduced_model
from sim.robot.model import load_robot


def pink_missing() -> str | None:
    """Why pink cannot be measured here (not installed), or None."""
    try:
        import pink  # noqa: F401
    except ImportError as error:
        return f"pink is not installed ({error}): see docs/benchmarks.md"
    return None


def measure_pink_us(repeats: int = 5, config: IkConfig | None = None) -> dict:
    """Time pink's tick (``solve_ik``, then ``integrate_inplace``) over bench-ik's stride.

    Args:
        repeats: number of strides.
        config: the IK's parameters, translated to pink's (module docstring).

    Returns:
        As :func:`sim.bench.ik.measure_ik_us` (times and worst tracking errors), plus
        ``pink_version``.

    Raises:
        ImportError: if pink is not installed (:func:`pink_missing` says so first).
    """
    import pink
    from pink.tasks import ComTask, FrameTask, PostureTask

    c = config if config is not None else IkConfig()
    dt = c.dt_s
    robot = load_robot()
    model, full_index = reduced_model(robot, c.joint_prefixes)
    q_start = robot.q_half_sitting[full_index].copy()
    start = WholeBodyIk(robot, c).current_targets()
    motion = walking_motion(start, dt)
    com_task = ComTask(cost=math.sqrt(c.com_weight), gain=c.com_gain * dt)
    soles = [
        FrameTask(
            frame,
            position_cost=math.sqrt(c.sole_position_weight),
            orientation_cost=math.sqrt(c.sole_orientation_weight),
            gain=c.sole_gain * dt,
        )
        for frame in (robot.left_sole_frame, robot.right_sole_frame)
    ]
    torso = FrameTask(
        c.torso_frame,
        position_cost=0.0,
        orientation_cost=math.sqrt(c.torso_weight),
        gain=c.torso_gain * dt,
    )
    posture = PostureTask(cost=math.sqrt(c.posture_weight), gain=c.posture_gain * dt)
    posture.set_target(q_start)
    tasks = [com_task, *soles, torso, posture]
    sole_rotations = [
        pin.utils.rpyToMatrix(0.0, 0.0, yaw)
        for yaw in (start.left_sole_yaw_rad, start.right_sole_yaw_rad)
    ]
    torso.set_target(pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, start.torso_yaw_rad), np.zeros(3)))
    n = motion["com"].shape[0]
    durations_ns = np.zeros((repeats, n))
    errors = np.zeros((n, 3))
    clock = time.perf_counter_ns
    for r in range(repeats):
        configuration = pink.Configuration(model, model.createData(), q_start)
        for i in range(n):
            # targets led by ẋ*/K: the feedforward as a target
            com_task.set_target(motion["com"][i] + motion["com_vel"][i] / c.com_gain)
            for task, key, rotation in zip(soles, ("left", "right"), sole_rotations, strict=True):
                lead = motion[key][i] + motion[f"{key}_vel"][i] / c.sole_gain
                task.set_target(pin.SE3(rotation, lead))
            errors[i] = _errors(configuration, motion, i, sole_rotations, robot)
            begin = clock()
            velocity = pink.solve_ik(configuration, tasks, dt, solver="proxqp", damping=c.damping)
            configuration.integrate_inplace(velocity, dt)
            durations_ns[r, i] = clock() - begin
    return {
        **tick_summary(durations_ns, errors, dt),
        "pink_version": getattr(pink, "__version__", "unknown"),
    }


def _errors(configuration, motion: dict, i: int, sole_rotations: list, robot) -> tuple:
    """Start-of-tick errors against the unled targets, as bench-ik measures ours.

    CoM [m], the worse sole's position [m] and orientation (``log(R* Rᵀ)``) [rad].
    """
    model, data = configuration.model, configuration.data
    com = pin.centerOfMass(model, data, configuration.q, False)
    position, orientation = 0.0, 0.0
    for frame, key, rotation in zip(
        (robot.left_sole_frame, robot.right_sole_frame), ("left", "right"), sole_rotations,
        strict=True,
    ):  # fmt: skip
        placement = configuration.get_transform_frame_to_world(frame)
        position = max(position, float(np.linalg.norm(motion[key][i] - placement.translation)))
        rotation_error = pin.log3(rotation @ placement.rotation.T)
        orientation = max(orientation, float(np.linalg.norm(rotation_error)))
    return float(np.linalg.norm(motion["com"][i] - com)), position, orientation
