"""Run the cases interleaved, several times, and pool the cost of every solve.

The machine is shared and noisy, so the repeats are the outer loop: each repeat runs
every case once, the bases of one table one after the other (their order rotated from
repeat to repeat), and a slow drift of the machine hits all bases alike. Per-solve
times are pooled over the repeats before taking medians. A run is the LIPM loop
(``sim.runs.lipm``) or the full robot in MuJoCo (``sim.runs.full``), as the case says;
for the full robot the IK tick times, the realtime factor and the falls are kept too.

A repeat's runs can also go through the sweep engine (``run_batch``, e.g.
:func:`sim.sweep.runner.run_specs` with :func:`bench_task`): the same runs in the same
order, as Ray tasks, their costs pooled in that order, so every row but the timings is
the same as run here one after the other.

The yaw QP (eq. 9 of the paper, docs/model.md) is solved in closed form in the loop
whenever its limits are inactive (iterations 0, no proxsuite call), so its loop time
says nothing about a QP solver. :func:`resolve_yaw_qps` re-solves every recorded yaw QP
with proxsuite, warm started as the generator would, to time the orientation controller
as a QP.
"""

import dataclasses
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

import numpy as np

from sim import scenario as scenarios
from sim.bench.cases import Case
from sim.planner.condensed import followed_command
from sim.planner.lipm import Lipm
from sim.planner.orientation import OrientationQp
from sim.planner.qp import DenseQpSolver
from sim.runs.lipm import WALL_LIMIT_END, initial_footholds, simulate_lipm
from sim.runs.results import RunResult, summarise
from sim.scenario.spec import Scenario


@dataclass
class Pool:
    """Per-solve costs of one case, pooled over its repeats.

    Attributes:
        case: what was run.
        repeats: closed-loop runs done.
        wall_s: wall time of each run [s].
        solve_ms: proxsuite time of the position QP, per solve [ms].
        cycle_ms: build + both QPs, per solve [ms].
        iterations: proxsuite iterations of the position QP, per solve.
        feasible: both QPs solved, per solve.
        yaw_loop_ms: the yaw QP as solved in the loop (build + closed form or proxsuite) [ms].
        yaw_loop_iterations: its proxsuite iterations in the loop (0: closed form).
        yaw_solved: the yaw QP solved in the loop, per solve.
        yaw_resolve_ms: proxsuite re-solve of the recorded yaw QP, per solve [ms].
        yaw_resolve_iterations: its iterations.
        yaw_resolve_solved: the re-solve reported SOLVED.
        yaw_resolve_gap: largest |c_resolve - c_loop| over the solves of each run.
        qp_variables: size of the position QP, per solve.
        fell: the robot fell, per run.
        sim_time_s: simulated time, per run (the time of the fall if it fell) [s].
        realtime_factor: simulated / wall time of the loop, per run.
        velocity_error_pct: the summary's velocity errors, per run (runs are
            deterministic: they should agree).
        ik_tick_us: whole-body IK time per 1 kHz tick, pooled (full model only) [µs].
        first: the first run (trajectory, plans), for errors and plots.
        summary: its summary (``sim.runs.results.summarise``).
        timed_out: a run did not finish within the time limit.
    """

    case: Case
    repeats: int = 0
    wall_s: list[float] = field(default_factory=list)
    solve_ms: list[float] = field(default_factory=list)
    cycle_ms: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    feasible: list[bool] = field(default_factory=list)
    yaw_loop_ms: list[float] = field(default_factory=list)
    yaw_loop_iterations: list[int] = field(default_factory=list)
    yaw_solved: list[bool] = field(default_factory=list)
    yaw_resolve_ms: list[float] = field(default_factory=list)
    yaw_resolve_iterations: list[int] = field(default_factory=list)
    yaw_resolve_solved: list[bool] = field(default_factory=list)
    yaw_resolve_gap: list[float] = field(default_factory=list)
    qp_variables: list[int] = field(default_factory=list)
    fell: list[bool] = field(default_factory=list)
    sim_time_s: list[float] = field(default_factory=list)
    realtime_factor: list[float] = field(default_factory=list)
    velocity_error_pct: list[list] = field(default_factory=list)
    ik_tick_us: list[float] = field(default_factory=list)
    first: RunResult | None = None
    summary: dict | None = None

    timed_out: bool = False

    def add(self, stats: "RunStats", result: RunResult | None = None) -> None:
        """Pool one run's solves; keep ``result`` if it is the first one given."""
        self.repeats += 1
        self.wall_s.append(stats.wall_s)
        for name in RunStats.PER_SOLVE:
            getattr(self, name).extend(getattr(stats, name))
        self.ik_tick_us.extend(stats.ik_tick_us)
        self.fell.append(bool(stats.summary.get("fell", False)))
        self.sim_time_s.append(stats.summary.get("sim_time_s"))
        self.realtime_factor.append(stats.summary.get("realtime_factor"))
        self.velocity_error_pct.append(stats.summary.get("velocity_error_pct"))
        if stats.yaw_resolve_gap is not None:
            self.yaw_resolve_gap.append(stats.yaw_resolve_gap)
        if self.summary is None:
            self.summary = stats.summary
            self.first = result


@dataclass
class RunStats:
    """The per-solve costs of one run."""

    PER_SOLVE = (
        "solve_ms",
        "cycle_ms",
        "iterations",
        "feasible",
        "qp_variables",
        "yaw_loop_ms",
        "yaw_loop_iterations",
        "yaw_solved",
        "yaw_resolve_ms",
        "yaw_resolve_iterations",
        "yaw_resolve_solved",
    )

    wall_s: float
    summary: dict
    solve_ms: list[float] = field(default_factory=list)
    cycle_ms: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    feasible: list[bool] = field(default_factory=list)
    qp_variables: list[int] = field(default_factory=list)
    yaw_loop_ms: list[float] = field(default_factory=list)
    yaw_loop_iterations: list[int] = field(default_factory=list)
    yaw_solved: list[bool] = field(default_factory=list)
    yaw_resolve_ms: list[float] = field(default_factory=list)
    yaw_resolve_iterations: list[int] = field(default_factory=list)
    yaw_resolve_solved: list[bool] = field(default_factory=list)
    yaw_resolve_gap: float | None = None
    ik_tick_us: list[float] = field(default_factory=list)


def run_stats(case: Case, result: RunResult) -> RunStats:
    """The costs of every solve of a run (position QP; yaw QP in the loop and re-solved)."""
    stats = RunStats(result.wall_time_s, summarise(result))
    for plan in result.plans:
        s, yaw = plan.stats, plan.yaw
        stats.solve_ms.append(s.solver_ms - yaw.result.solve_ms)
        stats.cycle_ms.append(s.cycle_ms)
        stats.iterations.append(s.iterations)
        stats.feasible.append(bool(s.feasible))
        stats.qp_variables.append(s.n_variables)
        stats.yaw_loop_ms.append(yaw.build_ms + yaw.result.solve_ms)
        stats.yaw_loop_iterations.append(yaw.result.iterations)
        stats.yaw_solved.append(bool(yaw.result.solved))
    if case.orientation:
        ms, iterations, solved, gap = resolve_yaw_qps(result)
        stats.yaw_resolve_ms, stats.yaw_resolve_iterations = ms, iterations
        stats.yaw_resolve_solved, stats.yaw_resolve_gap = solved, gap
    if result.ik_tick_us is not None:
        stats.ik_tick_us = result.ik_tick_us.tolist()
    return stats


@cache
def scenario_for(name: str, horizon: int, duration_s: float | None = None) -> Scenario:
    """The named scenario at N_p = ``horizon``, shortened to ``duration_s`` if given."""
    scenario = scenarios.load(name).with_horizon(horizon)
    if duration_s is not None:
        scenario = dataclasses.replace(scenario, duration_s=duration_s)
    return scenario


def run_case(case: Case, wall_limit_s: float | None = None) -> RunResult:
    """One closed-loop run of a case: the LIPM, or Talos in MuJoCo (default stabiliser).

    ``wall_limit_s`` (LIPM only) stops the run between solves once it has taken that much
    wall time; it then ends ``WALL_LIMIT_END``.
    """
    scenario = scenario_for(case.scenario, case.horizon, case.duration_s)
    bases = case.choice().build(case.horizon)
    if case.model == "full":
        from sim.runs.full import simulate_full  # MuJoCo and the robot model: only here

        return simulate_full(scenario, bases, case.family)
    return simulate_lipm(scenario, bases, case.family, wall_limit_s)


def case_spec(case: Case, keep: bool) -> dict:
    """A bench run as a sweep run spec (plain data): the case, and whether to send the run back."""
    return {"bench_case": dataclasses.asdict(case), "keep": keep}


def bench_task(run: dict, timeout_s: float | None = None) -> dict:
    """One bench run from its :func:`case_spec`, as a sweep task (plain Python, no Ray).

    Returns:
        ``end``, ``wall_s``, ``stats`` (:class:`RunStats`, None when the run timed out)
        and ``result`` (the run without its link poses, when the spec keeps it).
    """
    fields = dict(run["bench_case"])
    fields["axes"] = tuple(fields["axes"])
    case = Case(**fields)
    result = run_case(case, timeout_s)
    out = {"end": result.end, "wall_s": result.wall_time_s, "stats": None, "result": None}
    if result.end != WALL_LIMIT_END:
        result.trajectory.pop("link_poses", None)  # the 3D view's; large
        result.link_meshes = None
        out["stats"] = run_stats(case, result)
        out["result"] = result if run["keep"] else None
    return out


def _groups(cases: list[Case]) -> list[list[Case]]:
    """Consecutive cases of one table (and horizon): the bases compared with each other."""
    groups: list[list[Case]] = []
    for case in cases:
        if groups and (groups[-1][0].table, groups[-1][0].horizon) == (case.table, case.horizon):
            groups[-1].append(case)
        else:
            groups.append([case])
    return groups


def measure(
    cases: list[Case],
    repeats: int,
    budget_s: float = float("inf"),
    keep_trajectories: bool = True,
    timeout_s: float | None = None,
    progress: Callable[[str], None] | None = None,
    total_budget_s: float = float("inf"),
    run_batch: Callable[[list[dict]], list[dict]] | None = None,
) -> dict[Case, Pool]:
    """Run every case ``repeats`` times, interleaved, and pool the solves.

    Args:
        cases: what to run; consecutive cases of one table are interleaved.
        repeats: closed-loop runs per case.
        budget_s: a case is not repeated once its runs took this much wall time in all
            (a long horizon with a failing basis can take tens of seconds per run); its
            row reports how many repeats it got.
        keep_trajectories: keep each case's first run for the plots.
        timeout_s: give up on a LIPM run after this long (wall time, checked between
            solves: one slow solve is not cut short); the case is not run again and its
            row says it timed out.
        progress: called with one line per run.
        total_budget_s: no repeat is started that would end after this much wall time in
            all, judged by the longest repeat so far (every case then has the same
            number of repeats, fewer than ``repeats``; the rows say how many).
        run_batch: runs a repeat's :func:`case_spec` specs and returns the
            :func:`bench_task` answers in order (the sweep engine); None: each run here,
            one after the other.
    """
    pools = {case: Pool(case) for case in cases}
    groups = _groups(cases)
    total = repeats * len(cases)
    done = 0
    start = time.perf_counter()
    longest = 0.0
    for r in range(repeats):
        elapsed = time.perf_counter() - start
        if r and elapsed + longest > total_budget_s:
            if progress:
                progress(
                    f"stopping after {r} of {repeats} repeats: another would end past the "
                    f"{total_budget_s:g} s budget ({elapsed:.0f} s so far)"
                )
            break
        todo = []  # (case, its progress line) in this repeat's order
        for group in groups:
            shift = r % len(group)
            for case in group[shift:] + group[:shift]:
                done += 1
                pool = pools[case]
                line = f"[{done}/{total}] {case.label} (repeat {r + 1}/{repeats})"
                if pool.timed_out or sum(pool.wall_s) >= budget_s:
                    if progress:
                        reason = (
                            "timed out before"
                            if pool.timed_out
                            else f"over its {budget_s:g} s budget"
                        )
                        progress(f"{line}: skipped, {reason}")
                    continue
                todo.append((case, line))
        if run_batch is None:
            for case, line in todo:
                if progress:
                    progress(line)
                keep = keep_trajectories and pools[case].first is None
                _pool_answer(
                    pools[case],
                    bench_task(case_spec(case, keep), timeout_s),
                    line,
                    timeout_s,
                    progress,
                )
        else:
            if progress:
                progress(f"repeat {r + 1}/{repeats}: {len(todo)} runs as sweep tasks")
            specs = [
                case_spec(case, keep_trajectories and pools[case].first is None) for case, _ in todo
            ]
            answers = run_batch(specs)
            for (case, line), answer in zip(todo, answers, strict=True):
                if answer.get("stats") is None and answer.get("end") != WALL_LIMIT_END:
                    raise RuntimeError(
                        f"{case.label}: the run ended {answer.get('end')}: "
                        f"{answer.get('error', '')}"
                    )
                _pool_answer(pools[case], answer, line, timeout_s, progress)
        longest = max(longest, time.perf_counter() - start - elapsed)
    return pools


def _pool_answer(pool: Pool, answer: dict, line: str, timeout_s, progress) -> None:
    """Add one :func:`bench_task` answer to its case's pool (or mark the case timed out)."""
    if answer["stats"] is None:
        pool.timed_out = True
        pool.wall_s.append(answer["wall_s"])
        if progress:
            progress(f"{line}: timed out after {timeout_s:g} s")
        return
    pool.add(answer["stats"], answer["result"])


def stderr_progress(line: str) -> None:
    """One progress line on stderr, overwritten in place on a terminal."""
    if sys.stderr.isatty():
        sys.stderr.write(f"\r\x1b[K{line}")
    else:
        sys.stderr.write(line + "\n")
    sys.stderr.flush()


def resolve_yaw_qps(result: RunResult) -> tuple[list[float], list[int], list[bool], float]:
    """Re-solve every yaw QP of a run with proxsuite, even where the closed form held.

    The inputs of each solve (yaw state, command, footholds) are replayed from the run;
    the warm start is the loop's previous coefficients shifted, as in the generator.

    Returns:
        Per solve: proxsuite time [ms], iterations, solved; and the largest difference
        between the re-solved and the loop's coefficients (a check: ~0 when both solve
        the same QP).
    """
    scenario = result.scenario
    config = scenario.config
    period, horizon = config.period_s, config.horizon
    lipm = Lipm(config.com_height_m, period, horizon)
    basis = result.bases.yaw
    solver = DenseQpSolver(config.solver)
    w = config.weights
    qp = OrientationQp(lipm, basis, w.yaw_rate, w.yaw_jerk, config.hull.max_step_yaw_rad, solver)
    footholds = initial_footholds(result.schedule, config.hull.stance_width_m)
    ms, iterations, solved = [], [], []
    gap = 0.0
    previous = None
    for k, plan in enumerate(result.plans):
        command = scenario.horizon_command(k, horizon)
        rate_ref = followed_command(command, result.schedule.first_standing_sample(k))[:, 2]
        limits = qp.limits(result.schedule.layout(k))
        h, g, c, lower, upper = qp.problem(plan.start_yaw, rate_ref, limits, footholds[:, 2])
        x0 = None if previous is None else basis.shift @ previous
        if c.shape[0] == 0:  # proxsuite needs a row; an always-true one costs nothing
            c, lower, upper = np.zeros((1, basis.n_inputs)), np.array([-1.0]), np.array([1.0])
        out = solver.solve(h, g, c, lower, upper, x0)
        ms.append(out.solve_ms)
        iterations.append(out.iterations)
        solved.append(out.solved)
        if out.solved and plan.stats.feasible:
            gap = max(gap, float(np.max(np.abs(out.x - plan.yaw.coefficients))))
        previous = plan.yaw.coefficients
        footholds = plan.footholds
    return ms, iterations, solved, gap
