"""Cost of one 1 kHz whole-body IK tick over a walking-like motion: ``python -m sim bench-ik``.

The motion (one 1.6 s stride, from half-sitting): the CoM sways ±5 cm sideways and moves
16 cm forward; the right foot, then the left, lifts 5 cm and moves 16 cm forward over a
0.7 s swing (minimum-jerk in x, a degree-6 bump in z, landing at zero velocity), the CoM over
the stance foot. Targets carry their feedforward velocities, as the walking layer's do.
"""

from __future__ import annotations

import time

import numpy as np

from sim.bench.timing_cli import timing_main
from sim.controller.ik import IkConfig, IkTargets, WholeBodyIk
from sim.robot.model import load_robot

STRIDE_S = 1.6
SWING_S = 0.7
STEP_M = 0.16
LIFT_M = 0.05
SWAY_M = 0.05
SETTLE_S = 0.05  # errors are reported after this: half-sitting's soles are rolled 1.7 mrad


def _swing(t_s: np.ndarray, start_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Progress along x (0 to 1, minimum jerk) and height (0 to 1 to 0) of a swing."""
    tau = np.clip((t_s - start_s) / SWING_S, 0.0, 1.0)
    progress = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    height = 64.0 * tau**3 * (1.0 - tau) ** 3
    return progress, height


def walking_motion(start: IkTargets, dt_s: float) -> dict[str, np.ndarray]:
    """Targets of one stride, sampled every tick (world frame, SI units).

    Args:
        start: the targets at half-sitting (CoM and soles where they start).
        dt_s: tick period.

    Returns:
        ``com``, ``com_vel``, ``left``, ``left_vel``, ``right``, ``right_vel``, each (n, 3).
    """
    t = np.arange(round(STRIDE_S / dt_s)) * dt_s
    right_x, right_z = _swing(t, 0.05)
    left_x, left_z = _swing(t, 0.05 + STRIDE_S / 2)
    motion = {
        "com": np.tile(start.com_m, (t.size, 1)),
        "left": np.tile(start.left_sole_m, (t.size, 1)),
        "right": np.tile(start.right_sole_m, (t.size, 1)),
    }
    motion["com"][:, 0] += STEP_M * t / STRIDE_S
    motion["com"][:, 1] += SWAY_M * np.sin(2.0 * np.pi * t / STRIDE_S)  # over the left first
    motion["right"][:, 0] += STEP_M * right_x
    motion["right"][:, 2] += LIFT_M * right_z
    motion["left"][:, 0] += STEP_M * left_x
    motion["left"][:, 2] += LIFT_M * left_z
    for key in ("com", "left", "right"):
        motion[f"{key}_vel"] = np.gradient(motion[key], dt_s, axis=0)
    return motion


def measure_ik_us(repeats: int = 5, config: IkConfig | None = None) -> dict:
    """Time :meth:`WholeBodyIk.solve` over the walking-like stride, ``repeats`` times.

    Each repeat resets the IK to half-sitting and times every tick of the stride; the
    median and p90 are over all ticks of all repeats. Setting the targets is not timed.

    Args:
        repeats: number of strides.
        config: the IK's parameters (default: :class:`IkConfig`'s).

    Returns:
        ``{"tick_us": {"median", "p90"}}``, ``per_repeat_median_us``, the worst tracking
        errors over the last repeat's stride after ``SETTLE_S`` (start-of-tick errors: CoM,
        sole position in mm, sole orientation in mrad), the share of ticks where a joint
        bound was active, ``n_ticks`` and ``repeats``.
    """
    config = config if config is not None else IkConfig()
    robot = load_robot()
    ik = WholeBodyIk(robot, config)
    targets = ik.current_targets()
    motion = walking_motion(targets, config.dt_s)
    n = motion["com"].shape[0]
    durations_ns = np.zeros((repeats, n))
    errors = np.zeros((n, 3))
    limited = 0
    clock = time.perf_counter_ns
    for r in range(repeats):
        ik.reset(robot.q_half_sitting)
        for i in range(n):
            targets.com_m[:] = motion["com"][i]
            targets.com_vel_m_s[:] = motion["com_vel"][i]
            targets.left_sole_m[:] = motion["left"][i]
            targets.left_sole_twist[:3] = motion["left_vel"][i]
            targets.right_sole_m[:] = motion["right"][i]
            targets.right_sole_twist[:3] = motion["right_vel"][i]
            start = clock()
            ik.solve(targets)
            durations_ns[r, i] = clock() - start
            left, right = ik.left_sole_error, ik.right_sole_error
            errors[i] = (
                np.linalg.norm(ik.com_error_m),
                max(np.linalg.norm(left[:3]), np.linalg.norm(right[:3])),
                max(np.linalg.norm(left[3:]), np.linalg.norm(right[3:])),
            )
            limited += ik.limits_active
    return {
        **tick_summary(durations_ns, errors, config.dt_s),
        "limits_active_pct": 100.0 * limited / (repeats * n),
    }


def tick_summary(durations_ns: np.ndarray, errors: np.ndarray, dt_s: float) -> dict:
    """The JSON keys an IK timing shares, ours and a peer's, from its raw measurements.

    Args:
        durations_ns: (repeats, n) time of each tick [ns].
        errors: (n, 3) CoM, worst sole position and worst sole orientation error of each
            tick [m, m, rad]; reported after ``SETTLE_S``.
        dt_s: the stride's tick [s].
    """
    ticks_us = durations_ns / 1e3
    settled = errors[round(SETTLE_S / dt_s) :]
    return {
        "tick_us": {
            "median": float(np.median(ticks_us)),
            "p90": float(np.percentile(ticks_us, 90)),
        },
        "per_repeat_median_us": [round(float(m), 2) for m in np.median(ticks_us, axis=1)],
        "max_com_error_mm": float(settled[:, 0].max() * 1e3),
        "max_sole_position_error_mm": float(settled[:, 1].max() * 1e3),
        "max_sole_orientation_error_mrad": float(settled[:, 2].max() * 1e3),
        "n_ticks": durations_ns.shape[1],
        "repeats": durations_ns.shape[0],
    }


def measure_with_peers(repeats: int = 5) -> dict:
    """:func:`measure_ik_us`, plus ``peers``: pink on the same stride and tasks.

    After our own repeats, ours and pink alternate, one stride each, ``repeats`` times (so
    the machine's load hits both alike): pink's row is over its strides, and
    ``ratio_to_ours`` is the median over the pairs of pink's median tick over ours. The
    row says ``skipped`` when pink is not installed (:mod:`sim.bench.ik_pink`).
    """
    from sim.bench.ik_pink import measure_pink_us, pink_missing

    ours = measure_ik_us(repeats)
    missing = pink_missing()
    if missing:
        return {**ours, "peers": {"pink": {"skipped": missing}}}
    ratios, pink_medians, pink = [], [], {}
    for _ in range(repeats):
        mine = measure_ik_us(1)["tick_us"]["median"]
        pink = measure_pink_us(1)
        pink_medians.append(pink["tick_us"]["median"])
        ratios.append(pink_medians[-1] / mine)
    pink["tick_us"]["median"] = float(np.median(pink_medians))
    pink["per_repeat_median_us"] = [round(m, 2) for m in pink_medians]
    pink["repeats"] = repeats
    pink["ratio_to_ours"] = {
        "median": float(np.median(ratios)),
        "per_pair": [round(r, 2) for r in ratios],
    }
    return {**ours, "peers": {"pink": pink}}


def main(argv: list[str] | None = None) -> int:
    """Print the measurement as JSON."""
    return timing_main(
        argv,
        "python -m sim bench-ik",
        "Time the whole-body IK alone over a walking-like stride, and pink on the same "
        "stride when it is installed; prints JSON.",
        measure_with_peers,
    )


if __name__ == "__main__":
    main()
