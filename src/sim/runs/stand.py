"""Hold half-sitting in MuJoCo with nothing but the joint actuators' PD: the physics check.

``run_stand`` is what ``python -m sim run stand`` runs. It logs every 1 kHz tick and returns
the numbers that say whether the model stands: tilt, the ground reactions' sum against the
weight, and where the measured ZMP / CoPs are in the support polygon / soles.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from sim import interrupts, maths
from sim.runs.results import RunResult
from sim.runs.trajectory import STAND_SERIES, TrajectoryLog
from sim.world.physics import Physics


@dataclass(frozen=True)
class StandResult:
    """Outcome of standing.

    Attributes:
        fell: the base went below / tilted past the fall thresholds (the run stops there).
        sim_time_s: simulated time.
        wall_time_s: wall-clock time of the loop.
        max_tilt_deg: largest base tilt from the vertical over the run.
        force_sum_error_pct: worst ``|sum f_z - m g| / (m g) x 100`` over the last second,
            ``f_z`` the vertical ground reactions measured by the sole F/T sensors (NaN if
            the run stopped before its last second).
        cop_margin_m: worst distance of the measured net ZMP inside the support polygon
            (convex hull of the soles in contact) over the run; negative if outside.
        foot_cop_margin_m: worst distance of a loaded foot's CoP inside its own sole.
        trajectory: per-tick logs, the series of ``sim.runs.trajectory.STAND_SERIES``: ``t (n)``,
            ``base_pos (n, 3)``, ``base_quat (n, 4, w x y z)``, ``com (n, 3)``,
            ``zmp (n, 2)``, ``left_sole (n, 3)``, ``right_sole (n, 3)``,
            ``contact (n, 2)`` (bool, left/right).
        end: ``completed``, ``fell``, ``interrupted`` (Ctrl-C) or ``terminated`` (SIGTERM).
    """

    fell: bool
    sim_time_s: float
    wall_time_s: float
    max_tilt_deg: float
    force_sum_error_pct: float
    cop_margin_m: float
    foot_cop_margin_m: float
    trajectory: dict[str, np.ndarray] = field(repr=False)
    end: str = "completed"


def run_stand(duration_s: float = 5.0, physics: Physics | None = None) -> StandResult:
    """Stand at half-sitting for ``duration_s``, joint targets held at half-sitting.

    Args:
        duration_s: simulated time (s).
        physics: the simulation to use (reset to half-sitting here); a new one by default.

    Returns:
        The :class:`StandResult`.
    """
    physics = physics if physics is not None else Physics()
    physics.reset()
    robot = physics.robot
    targets = robot.q_half_sitting[7:].copy()
    weight_n = robot.mass_kg * maths.GRAVITY_M_S2
    period_s = physics.config.control_period_s
    n_ticks = round(duration_s / period_s)
    last_second = max(0, n_ticks - round(1.0 / period_s))
    log = TrajectoryLog(n_ticks, STAND_SERIES)
    fell, max_tilt_rad, force_error, margin, foot_margin = False, 0.0, -1.0, np.inf, np.inf
    soles = np.zeros((2, 4, 2))
    start = time.perf_counter()
    end = "completed"
    n_logged = 0
    try:
        with interrupts.interruptible():
            for n in range(n_ticks):
                physics.step(targets)
                log["t"][n] = physics.time_s
                log["base_pos"][n] = physics.base_position()
                log["base_quat"][n] = physics.base_quaternion()
                log["com"][n] = physics.com_position()
                log["zmp"][n] = physics.zmp()
                log["left_sole"][n] = physics.sole_position("left")
                log["right_sole"][n] = physics.sole_position("right")
                contact = log["contact"][n]
                contact[:] = physics.contacts()
                max_tilt_rad = max(max_tilt_rad, physics.base_tilt_rad())
                if n >= last_second:
                    force_sum = physics.foot_wrenches()[:, 2].sum()
                    force_error = max(force_error, abs(force_sum - weight_n) / weight_n * 100.0)
                if contact.any():
                    polygon = physics.support_polygon()
                    margin = min(margin, maths.polygon_margin_m(log["zmp"][n], polygon))
                    soles[:] = physics.sole_corners()[:, :, :2]
                    cops = physics.foot_cops()
                    for i in np.flatnonzero(contact):
                        foot_margin = min(foot_margin, maths.polygon_margin_m(cops[i], soles[i]))
                else:
                    margin = foot_margin = -np.inf
                n_logged = n + 1
                if physics.has_fallen():
                    fell, end = True, "fell"
                    break
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (interrupts.Terminated)
        end = interrupts.end_of(stop)

    wall_time_s = time.perf_counter() - start
    return StandResult(
        fell=fell,
        end=end,
        sim_time_s=physics.time_s,
        wall_time_s=wall_time_s,
        max_tilt_deg=float(np.degrees(max_tilt_rad)),
        force_sum_error_pct=float(force_error) if force_error >= 0.0 else float("nan"),
        cop_margin_m=float(margin),
        foot_cop_margin_m=float(foot_margin),
        trajectory=log.trimmed(n_logged),
    )


def stand_result(scenario, bases, basis_label: str) -> RunResult:
    """A standing scenario's run as a :class:`RunResult`, with its standing checks as extras."""
    stand = run_stand(scenario.duration_s)
    return RunResult(
        scenario=scenario,
        basis=basis_label,
        model="full",
        fell=stand.fell,
        end=stand.end,
        sim_time_s=stand.sim_time_s,
        wall_time_s=stand.wall_time_s,
        trajectory=stand.trajectory,
        bases=bases,
        extra={
            "max_tilt_deg": stand.max_tilt_deg,
            "force_sum_error_pct": stand.force_sum_error_pct,
            "zmp_margin_m": stand.cop_margin_m,
            "foot_cop_margin_m": stand.foot_cop_margin_m,
        },
    )
