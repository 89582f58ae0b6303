"""The IK's C++ tick against the Python one: same configurations, errors and bound ticks."""

import numpy as np
import pinocchio as pin
import pytest

from sim.bench.ik import walking_motion
from sim.bench.ik_backends import lockstep_difference
from sim.controller.ik import IkConfig, WholeBodyIk, default_tasks, native
from sim.controller.ik.native import library_path, resolve_backend
from sim.errors import BadInput
from sim.robot.model import load_robot

needs_library = pytest.mark.skipif(
    library_path() is None, reason="the IK's C++ tick is not built (native/ik/build.sh)"
)


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def pair(robot):
    return {name: WholeBodyIk(robot, IkConfig(backend=name)) for name in ("python", "cpp")}


def lockstep(pair, targets, ticks):
    """Both ticks ``ticks`` times on the same targets; the worst |Δq| and |Δ error|."""
    dq = de = 0.0
    for _ in range(ticks):
        q_python = pair["python"].solve(targets).copy()
        q_cpp = pair["cpp"].solve(targets)
        dq = max(dq, float(np.abs(q_python - q_cpp).max()))
        de = max(de, float(np.abs(pair["python"].error - pair["cpp"].error).max()))
        assert pair["python"].limits_active == pair["cpp"].limits_active
    return dq, de


@needs_library
def test_the_cpp_tick_follows_the_python_one_over_the_bench_stride(pair):
    targets = pair["python"].current_targets()
    motion = walking_motion(targets, 0.001)
    difference = lockstep_difference(pair, targets, motion)
    assert difference["max_abs_dq_rad"] < 1e-11
    assert difference["max_abs_task_error_difference"] < 1e-12
    assert difference["ticks_bound_activity_differs"] == 0
    np.testing.assert_allclose(pair["cpp"].jacobian, pair["python"].jacobian, atol=1e-13)
    np.testing.assert_allclose(pair["cpp"].v, pair["python"].v, rtol=1e-9, atol=1e-10)


@needs_library
def test_the_cpp_tick_follows_tilted_soles_and_a_turning_torso(robot, pair):
    for ik in pair.values():
        ik.reset(robot.q_half_sitting)
    targets = pair["python"].current_targets()
    targets.left_sole_rotation = pin.utils.rpyToMatrix(0.05, -0.03, 0.0)  # rolled, pitched
    targets.right_sole_yaw_rad = 0.1
    targets.torso_yaw_rad = 0.05
    targets.torso_yaw_rate_rad_s = 0.2
    targets.com_m[1] += 0.03
    dq, de = lockstep(pair, targets, 200)
    assert dq < 1e-11 and de < 1e-12
    assert np.linalg.norm(pair["cpp"].left_sole_error[3:]) < 1e-3  # the tilt was tracked


@needs_library
def test_the_cpp_tick_hands_the_bounded_ticks_to_the_qp(robot, pair):
    for ik in pair.values():
        ik.reset(robot.q_half_sitting)
    targets = pair["python"].current_targets()
    targets.com_m[0] += 1.0  # unreachable: the joints run into their bounds
    dq, _ = lockstep(pair, targets, 300)
    assert pair["cpp"].limits_active  # the QP path was taken
    assert dq < 1e-9  # the QP's own tolerance is 1e-9


def test_the_cpp_backend_refuses_tasks_it_does_not_implement(robot):
    tasks = default_tasks(robot, IkConfig())[:4]  # no posture
    with pytest.raises(BadInput, match="default tasks"):
        WholeBodyIk(robot, IkConfig(backend="cpp"), tasks)


def test_an_unknown_backend_is_refused(robot):
    with pytest.raises(BadInput, match="backend"):
        WholeBodyIk(robot, IkConfig(backend="fortran"))


@needs_library
def test_auto_runs_the_compiled_tick_when_it_is_built():
    assert resolve_backend("auto") == "cpp"
    assert resolve_backend("python") == "python"


def test_auto_falls_back_to_the_python_tick_without_the_library(monkeypatch):
    monkeypatch.setattr(native, "library_path", lambda: None)
    assert resolve_backend("auto") == "python"
    with pytest.raises(BadInput, match="not built"):
        resolve_backend("cpp")  # asked for by name: an error that says how to build it
    with pytest.raises(BadInput, match="ik_backend"):
        resolve_backend("fortran")


@needs_library
def test_the_flat_targets_give_the_targets_tick(robot):
    """solve_flat (the sole rotations from their angles, in C++) and solve (the rotations
    made by sim.maths.sole_rotation) on the same numbers: the same q."""
    from sim.maths import sole_rotation

    flat, full = (WholeBodyIk(robot, IkConfig(backend="cpp")) for _ in range(2))
    targets = full.current_targets()
    rng = np.random.default_rng(11)
    rotations = np.zeros((2, 3, 3))
    for _ in range(200):
        targets.com_m += rng.normal(0.0, 2e-4, 3)
        targets.left_sole_m += rng.normal(0.0, 1e-4, 3)
        targets.right_sole_twist[:] = rng.normal(0.0, 0.05, 6)
        targets.right_sole_twist[3:5] = 0.0
        angles = rng.normal(0.0, 0.05, (2, 3))
        for side in (0, 1):
            sole_rotation(*angles[side], rotations[side])
        targets.left_sole_rotation, targets.right_sole_rotation = rotations
        targets.torso_yaw_rad = float(rng.normal(0.0, 0.05))
        flat.flat_targets[:] = np.concatenate(
            (targets.com_m, targets.com_vel_m_s, targets.left_sole_m, targets.left_sole_twist,
             targets.right_sole_m, targets.right_sole_twist, angles.reshape(-1))
        )  # fmt: skip
        q_flat = flat.solve_flat(targets.torso_yaw_rad).copy()
        np.testing.assert_array_equal(q_flat, full.solve(targets))
        np.testing.assert_array_equal(flat.error, full.error)
    assert WholeBodyIk(robot).flat_targets is None  # the Python backend has none
