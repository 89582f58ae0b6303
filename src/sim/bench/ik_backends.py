"""The IK's two backends side by side: ``python -m sim bench-ik-backends``.

The Python tick and the C++ tick (:mod:`sim.controller.ik.native`) alternate on
``bench-ik``'s stride in one process, one stride each, first one then the other first, so
the machine's load hits both alike; ``ratio`` is the median over the pairs of the Python
stride's median tick over the C++ one's. A second, untimed pass runs both in lockstep
from half-sitting and reports how far their configurations drift apart over the stride
(``max_abs_dq_rad``: each tick's worst |Δq| entry, the worst over the stride; nothing
resynchronises them), and how their task errors and bound activity differ.
"""

from __future__ import annotations

import time

import numpy as np

from sim.bench.ik import tick_summary, walking_motion
from sim.bench.timing_cli import timing_main
from sim.controller.ik import IkConfig, IkTargets, WholeBodyIk
from sim.robot.model import load_robot

BACKENDS = ("python", "cpp")


def _set(targets: IkTargets, motion: dict[str, np.ndarray], i: int) -> None:
    targets.com_m[:] = motion["com"][i]
    targets.com_vel_m_s[:] = motion["com_vel"][i]
    targets.left_sole_m[:] = motion["left"][i]
    targets.left_sole_twist[:3] = motion["left_vel"][i]
    targets.right_sole_m[:] = motion["right"][i]
    targets.right_sole_twist[:3] = motion["right_vel"][i]


def _stride(ik: WholeBodyIk, targets: IkTargets, motion: dict, out_ns: np.ndarray) -> np.ndarray:
    """One timed stride from half-sitting; returns each tick's (CoM, sole m, sole rad) errors."""
    clock = time.perf_counter_ns
    ik.reset(ik.robot.q_half_sitting)
    errors = np.zeros((out_ns.size, 3))
    for i in range(out_ns.size):
        _set(targets, motion, i)
        start = clock()
        ik.solve(targets)
        out_ns[i] = clock() - start
        left, right = ik.left_sole_error, ik.right_sole_error
        errors[i] = (
            np.linalg.norm(ik.com_error_m),
            max(np.linalg.norm(left[:3]), np.linalg.norm(right[:3])),
            max(np.linalg.norm(left[3:]), np.linalg.norm(right[3:])),
        )
    return errors


def lockstep_difference(iks: dict[str, WholeBodyIk], targets: IkTargets, motion: dict) -> dict:
    """Both backends from half-sitting through the stride, untimed: how far apart they get."""
    python, cpp = iks["python"], iks["cpp"]
    for ik in (python, cpp):
        ik.reset(ik.robot.q_half_sitting)
    dq = de = 0.0
    mismatched = active = 0
    for i in range(motion["com"].shape[0]):
        _set(targets, motion, i)
        q_python = python.solve(targets)
        q_cpp = cpp.solve(targets)
        dq = max(dq, float(np.abs(q_python - q_cpp).max()))
        de = max(de, float(np.abs(python.error - cpp.error).max()))
        mismatched += python.limits_active != cpp.limits_active
        active += python.limits_active
    return {
        "max_abs_dq_rad": dq,
        "max_abs_task_error_difference": de,
        "ticks_bound_active": int(active),
        "ticks_bound_activity_differs": int(mismatched),
    }


def measure_backends_us(repeats: int = 5) -> dict:
    """Time both backends, interleaved, ``repeats`` strides each (module docstring).

    Returns:
        Per backend: :func:`sim.bench.ik.tick_summary`'s keys (times over all its strides,
        errors of its last); ``ratio`` {median, per_pair} (Python over C++); ``lockstep``
        (:func:`lockstep_difference`).
    """
    robot = load_robot()
    iks = {name: WholeBodyIk(robot, IkConfig(backend=name)) for name in BACKENDS}
    targets = iks["python"].current_targets()
    dt_s = iks["python"].config.dt_s
    motion = walking_motion(targets, dt_s)
    n = motion["com"].shape[0]
    durations = {name: np.zeros((repeats, n)) for name in BACKENDS}
    errors = {}
    for r in range(repeats):
        order = BACKENDS if r % 2 == 0 else BACKENDS[::-1]
        for name in order:
            errors[name] = _stride(iks[name], targets, motion, durations[name][r])
    ratios = np.median(durations["python"], axis=1) / np.median(durations["cpp"], axis=1)
    return {
        **{name: tick_summary(durations[name], errors[name], dt_s) for name in BACKENDS},
        "ratio": {
            "median": float(np.median(ratios)),
            "per_pair": [round(float(r), 2) for r in ratios],
        },
        "lockstep": lockstep_difference(iks, targets, motion),
    }


def main(argv: list[str] | None = None) -> int:
    """Print the measurement as JSON."""
    return timing_main(
        argv,
        "python -m sim bench-ik-backends",
        "Time the IK's Python and C++ ticks interleaved on bench-ik's stride and compare "
        "their configurations; prints JSON.",
        measure_backends_us,
    )


if __name__ == "__main__":
    main()
