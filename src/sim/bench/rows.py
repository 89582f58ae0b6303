"""Pooled solves -> the Bench JSON rows of docs/interfaces.md.

Every row has ``scenario, controller, basis, inputs, error_pct, solve_ms_median,
time_saving_pct``; scaling rows add ``horizon`` and ``cycle_ms_median``. More keys:
``table``, ``solve_ms_p90``, ``cycle_ms_p90``, ``cycle_saving_pct``, ``iterations_median``,
``infeasible`` (solves that failed), ``solves``, ``repeats``, ``status``, ``model``. A row
whose solves failed, or whose runs timed out, is kept and says so in ``status``.

Full-model rows add what only the robot has (from the first run; runs are deterministic
up to floating-point summation order: ``error_spread_pct`` is the largest difference of
the row's error between runs, ``runs_agree`` says it is below the table's 0.05 precision):
``fell``, ``fell_at_s``, ``falls`` (runs that fell),
``worst_zmp_margin_mm`` (least distance of the measured ZMP inside the support polygon;
negative: outside), ``max_stance_slip_mm``, ``max_tilt_deg`` (base), and, pooled over the
runs, ``realtime_factor_median`` (simulated / wall time) and ``ik_tick_us_median`` / ``_p90``.

``time_saving_pct`` = (solve_ms_median - pulse's) / pulse's x 100 within a table and
controller (and horizon): negative is faster, as in the paper; None on the pulse row.
"""

import numpy as np

from sim.bench.measure import Pool

#: which velocity component a scenario's error is about: forward/turn x, sidewalk y
ERROR_AXIS = {"forward": 0, "sidewalk": 1, "turn": 0}
YAW_AXIS = 2


def _median(values) -> float | None:
    return float(np.median(values)) if len(values) else None


def _p90(values) -> float | None:
    return float(np.percentile(values, 90)) if len(values) else None


def _status(pool: Pool, infeasible: int, solves: int) -> str:
    if pool.timed_out and not solves:
        return f"timed out (no run finished within {pool.wall_s[-1]:g} s)"
    status = "feasible" if infeasible == 0 else f"infeasible ({infeasible} of {solves} solves)"
    return status + ("; a later run timed out" if pool.timed_out else "")


def _errors(pool: Pool) -> tuple[list, list]:
    summary = pool.summary or {}
    return (
        summary.get("velocity_error_pct", [None] * 3),
        summary.get("velocity_error_pct_whole", [None] * 3),
    )


def _inputs(pool: Pool, axes: tuple[str, ...]) -> int:
    bases = (
        pool.first.bases if pool.first is not None else pool.case.choice().build(pool.case.horizon)
    )
    return int(sum(getattr(bases, a).n_inputs for a in axes))


def _basis_names(pool: Pool) -> dict[str, str]:
    bases = pool.case.choice().build(pool.case.horizon)
    return {a: getattr(bases, a).name for a in ("x", "y", "yaw")}


def _mm(value: float | None) -> float | None:
    return None if value is None else 1000.0 * value


def _spread(pool: Pool, axis: int) -> float | None:
    """Largest difference of one velocity error between the runs [percentage points]."""
    values = [e[axis] for e in pool.velocity_error_pct if e is not None]
    if not values or all(v is None for v in values):
        return None
    if any(v is None for v in values):
        return float("inf")
    return float(max(values) - min(values))


def robot_keys(pool: Pool, axis: int) -> dict:
    """The full model's own columns (empty for the LIPM); ``axis``: the row's error."""
    if pool.case.model != "full":
        return {}
    summary = pool.summary or {}
    spread = _spread(pool, axis)
    fell = bool(summary.get("fell", False))
    return {
        "fell": fell,
        "fell_at_s": summary.get("sim_time_s") if fell else None,
        "falls": int(sum(pool.fell)),
        "realtime_factor_median": _median([f for f in pool.realtime_factor if f is not None]),
        "ik_tick_us_median": _median(pool.ik_tick_us),
        "ik_tick_us_p90": _p90(pool.ik_tick_us),
        "worst_zmp_margin_mm": _mm(summary.get("worst_zmp_margin_m")),
        "max_stance_slip_mm": _mm(summary.get("max_stance_slip_m")),
        "max_tilt_deg": summary.get("max_tilt_deg"),
        "error_spread_pct": spread,
        "runs_agree": spread is None or spread < 0.05,
    }


def position_row(pool: Pool) -> dict:
    """The position controller's row (eq. 7-11)."""
    case = pool.case
    infeasible = int(np.sum(~np.asarray(pool.feasible, dtype=bool)))
    solves = len(pool.feasible)
    position_axes = tuple(a for a in case.axes if a in ("x", "y")) or ("x",)
    errors, errors_whole = _errors(pool)
    row = {
        "table": case.table,
        "scenario": case.scenario if case.table != "scaling" else "scaling",
        "controller": "position",
        "basis": case.family,
        "inputs": _inputs(pool, position_axes),
        "error_pct": errors[ERROR_AXIS.get(case.scenario, 0)],
        "solve_ms_median": _median(pool.solve_ms),
        "time_saving_pct": None,
        "solve_ms_p90": _p90(pool.solve_ms),
        "cycle_ms_median": _median(pool.cycle_ms),
        "cycle_ms_p90": _p90(pool.cycle_ms),
        "cycle_saving_pct": None,
        "iterations_median": _median(pool.iterations),
        "infeasible": infeasible,
        "solves": solves,
        "repeats": pool.repeats,
        "status": _status(pool, infeasible, solves),
        "qp_variables_median": _median(pool.qp_variables),
        "basis_axes": list(position_axes),
        "bases": _basis_names(pool),
        "velocity_error_pct": errors,
        "velocity_error_pct_whole": errors_whole,
        "model": case.model,
        **robot_keys(pool, ERROR_AXIS.get(case.scenario, 0)),
    }
    if case.table == "scaling":
        row["horizon"] = case.horizon
        row["source_scenario"] = case.scenario
    return row


def orientation_row(pool: Pool) -> dict:
    """The orientation controller's row (eq. 9): yaw-rate error, yaw QP solve time.

    ``solve_ms_*`` and ``iterations_median`` are proxsuite's on the recorded yaw QPs,
    re-solved; ``cycle_ms_*`` is the yaw QP as the loop solves it (build, then its
    closed-form optimum, or proxsuite when a yaw limit is active);
    ``closed_form_solves`` counts the loop's solves that needed no proxsuite call.
    """
    case = pool.case
    errors, errors_whole = _errors(pool)
    loop_failed = int(np.sum(~np.asarray(pool.yaw_solved, dtype=bool)))
    resolve_failed = int(np.sum(~np.asarray(pool.yaw_resolve_solved, dtype=bool)))
    solves = len(pool.yaw_solved)
    loop_iterations = np.asarray(pool.yaw_loop_iterations)
    return {
        "table": case.table,
        "scenario": case.scenario,
        "controller": "orientation",
        "basis": case.family,
        "inputs": _inputs(pool, ("yaw",)),
        "error_pct": errors[YAW_AXIS],
        "solve_ms_median": _median(pool.yaw_resolve_ms),
        "time_saving_pct": None,
        "solve_ms_p90": _p90(pool.yaw_resolve_ms),
        "cycle_ms_median": _median(pool.yaw_loop_ms),
        "cycle_ms_p90": _p90(pool.yaw_loop_ms),
        "cycle_saving_pct": None,
        "iterations_median": _median(pool.yaw_resolve_iterations),
        "loop_iterations_median": _median(loop_iterations),
        "closed_form_solves": int(np.sum(loop_iterations == 0)),
        "infeasible": loop_failed,
        "resolve_infeasible": resolve_failed,
        "resolve_max_coefficient_gap": max(pool.yaw_resolve_gap, default=None),
        "solves": solves,
        "repeats": pool.repeats,
        "status": _status(pool, loop_failed, solves),
        "basis_axes": ["yaw"],
        "bases": _basis_names(pool),
        "velocity_error_pct": errors,
        "velocity_error_pct_whole": errors_whole,
        "model": case.model,
        **robot_keys(pool, YAW_AXIS),
    }


def _saving(value: float | None, reference: float | None) -> float | None:
    if value is None or reference is None or reference <= 0.0:
        return None
    return (value - reference) / reference * 100.0


def add_time_savings(rows: list[dict]) -> None:
    """Fill ``time_saving_pct`` / ``cycle_saving_pct`` against the pulse row of each group."""

    def group(row: dict) -> tuple:
        return row["table"], row["controller"], row.get("horizon")

    pulse = {group(r): r for r in rows if r["basis"] == "pulse"}
    for row in rows:
        reference = pulse.get(group(row))
        if reference is None or reference is row:
            continue
        row["time_saving_pct"] = _saving(row["solve_ms_median"], reference["solve_ms_median"])
        row["cycle_saving_pct"] = _saving(row["cycle_ms_median"], reference["cycle_ms_median"])


def build_rows(pools: list[Pool]) -> list[dict]:
    """All rows, in table order: position rows, then orientation rows where there is one."""
    rows = []
    for pool in pools:
        if pool.repeats == 0 and not pool.timed_out:
            continue
        rows.append(position_row(pool))
    for pool in pools:
        if (pool.repeats or pool.timed_out) and pool.case.orientation:
            rows.append(orientation_row(pool))
    add_time_savings(rows)
    order = {t: i for i, t in enumerate(["1", "2", "3", "4", "scaling"])}
    rows.sort(
        key=lambda r: (order.get(r["table"], 9), r.get("horizon", 0), r["controller"] != "position")
    )
    return rows
