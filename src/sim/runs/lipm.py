"""The paper's own simulation: the pattern generator's loop closed on the LIPM itself.

The paper is described in docs/model.md. A run stopped by Ctrl-C or SIGTERM returns the
samples done, ending ``interrupted`` or ``terminated``.

Every T the generator plans from the LIPM's state; the first jerk of the plan is applied
for T; the state is advanced exactly. The trajectory is logged at 1 kHz from the exact
cubic CoM motion between samples.
"""

import time

import numpy as np

from sim import interrupts
from sim.maths import GRAVITY_M_S2
from sim.planner.plan import Bases
from sim.planner.steps import LEFT, SupportSchedule
from sim.planner.walker import Walker
from sim.planner.walks import walks_schedule
from sim.runs.results import RunResult
from sim.scenario.spec import Scenario

LOG_PERIOD_S = 0.001
#: ``RunResult.end`` of a run stopped by ``simulate_lipm``'s ``wall_limit_s``
WALL_LIMIT_END = "wall time limit"


def initial_footholds(schedule: SupportSchedule, stance_width_m: float) -> np.ndarray:
    """Footholds (x, y, yaw) for a robot standing at the origin facing +x.

    The future footholds get a nominal guess beside their predecessor; the generator
    only uses it to start its first solve.
    """
    footholds = np.zeros((schedule.n_footholds, 3))
    for i, side in enumerate(schedule.sides):
        footholds[i, 1] = stance_width_m / 2.0 * (1.0 if side == LEFT else -1.0)
    return footholds


def simulate_lipm(
    scenario: Scenario, bases: Bases, basis_label: str = "", wall_limit_s: float | None = None
) -> RunResult:
    """Run a scenario on the LIPM.

    Args:
        scenario: the command and the generator's parameters.
        bases: Φ for the x, y and yaw jerks.
        basis_label: name for the summary.
        wall_limit_s: stop once the loop has run this long (wall time, checked between
            solves); the result then ends :data:`WALL_LIMIT_END` and covers the samples
            done [s].
    """
    config = scenario.config
    period = config.period_s
    schedule = walks_schedule(config.timing, scenario.walks_s, period, config.horizon)
    walker = Walker(
        config,
        bases,
        schedule,
        initial_footholds(schedule, config.hull.stance_width_m),
        com_state=np.zeros((3, 2)),
    )
    n_samples = int(round(scenario.duration_s / period))
    per_sample = int(round(period / LOG_PERIOD_S))
    taus = np.arange(per_sample) * LOG_PERIOD_S
    n_log = n_samples * per_sample
    log_com = np.empty((n_log, 3, 2))
    log_yaw = np.empty((n_log, 3))
    log_zmp_ref = np.empty((n_log, 2))
    end = "completed"
    start = time.perf_counter()
    done = 0  # samples simulated
    try:
        with interrupts.interruptible():
            for k in range(n_samples):
                if wall_limit_s is not None and time.perf_counter() - start > wall_limit_s:
                    end = WALL_LIMIT_END
                    break
                com = walker.com_state
                plan = walker.step(scenario.velocity_at(k * period))
                rows = slice(k * per_sample, (k + 1) * per_sample)
                log_com[rows], log_yaw[rows] = walker.committed_states(taus)
                # the plan's CoP reference between samples: linear between its sampled CoPs
                zmp_now = com[0] - config.com_height_m / GRAVITY_M_S2 * com[2]
                log_zmp_ref[rows] = zmp_now + np.outer(taus / period, plan.zmp[0] - zmp_now)
                done = k + 1
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (interrupts.Terminated)
        end = interrupts.end_of(stop)
    n_samples = done

    footholds, plans = walker.footholds, walker.plans
    wall = time.perf_counter() - start
    n_log = n_samples * per_sample
    log_com, log_yaw, log_zmp_ref = log_com[:n_log], log_yaw[:n_log], log_zmp_ref[:n_log]

    t = np.arange(n_log) * LOG_PERIOD_S
    h = config.com_height_m
    com_pos = np.column_stack([log_com[:, 0, 0], log_com[:, 0, 1], np.full(n_log, h)])
    zmp = log_com[:, 0, :] - h / GRAVITY_M_S2 * log_com[:, 2, :]
    contact = np.array([schedule.in_contact(ti) for ti in t]).reshape(n_log, 2)
    landed = schedule.land_times_s <= n_samples * period + 1e-9
    footsteps = np.column_stack([schedule.land_times_s, footholds])[landed]
    if end == "completed" and not (np.all(np.isfinite(log_com)) and np.all(np.isfinite(log_yaw))):
        end = "error: the LIPM's state is not finite (NaN or inf): the plan diverged"
    trajectory = {
        "t": t,
        "com": com_pos,
        "com_ref": com_pos.copy(),
        "com_vel": np.column_stack([log_com[:, 1, 0], log_com[:, 1, 1], np.zeros(n_log)]),
        "zmp": zmp,
        "zmp_ref": log_zmp_ref,
        "waist_yaw": log_yaw[:, 0],
        "footsteps": footsteps,
        "footstep_side": schedule.sides[landed],
        "contact": contact,
    }
    return RunResult(
        scenario=scenario,
        basis=basis_label,
        model="lipm",
        fell=False,
        end=end,
        sim_time_s=n_samples * period,
        wall_time_s=wall,
        trajectory=trajectory,
        plans=plans,
        schedule=schedule,
        bases=bases,
    )
