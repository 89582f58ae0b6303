"""The rows as markdown: Tables 1-4 beside the paper's numbers, and the scaling table.

The paper's tables are described in docs/model.md.

Full-model rows get the robot's own columns after the solver's: fell, realtime factor,
IK tick, worst ZMP margin, stance slip, tilt.
"""

from sim.bench.cases import TABLES

#: the paper's section 6: (table, controller, basis) -> (inputs, error %, time ms, saving %)
PAPER: dict[tuple[str, str, str], tuple] = {
    ("1", "position", "pulse"): (16, -4.7, 21.9, None),
    ("1", "position", "haar"): (13, -0.2, 18.7, -14.6),
    ("1", "position", "laguerre"): (10, -7.5, 15.4, -29.7),
    ("2", "position", "pulse"): (16, -4.7, 21.9, None),
    ("2", "position", "haar"): (19, -0.2, 22.3, +1.8),
    ("2", "position", "laguerre"): ("infeasible", None, None, None),
    ("3", "position", "haar"): (None, None, None, -43.9),
    ("3", "position", "laguerre"): (None, None, None, -54.9),
    ("4", "orientation", "pulse"): (16, -4.8, 10.8, None),
    ("4", "orientation", "haar"): (14, -5.7, 8.8, -18.5),
    ("4", "orientation", "laguerre"): (None, -7.3, 5.8, -46.2),
}


def _num(value, fmt: str = ".3f", signed: bool = False) -> str:
    if value is None:
        return "—"
    if isinstance(value, str):
        return value
    return format(value, ("+" if signed else "") + fmt)


def _paper(row: dict) -> str:
    entry = PAPER.get((row["table"], row["controller"], row["basis"]))
    if entry is None:
        return ""
    inputs, error, ms, saving = entry
    if inputs == "infeasible":
        return "infeasible"
    parts = [
        _num(inputs, "d") if inputs is not None else "?",
        _num(error, ".1f", signed=True) + " %" if error is not None else "?",
        _num(ms, ".1f") + " ms" if ms is not None else "?",
        _num(saving, ".1f", signed=True) + " %" if saving is not None else "",
    ]
    return " / ".join(p for p in parts if p)


def _feasibility(row: dict) -> str:
    if row["status"].startswith("timed out"):
        return f"**{row['status']}**"
    return "all" if row["infeasible"] == 0 else f"**{row['infeasible']} failed** of {row['solves']}"


def _fell(row: dict) -> str:
    text = f"**yes, at {row['fell_at_s']:.2f} s**" if row["fell"] else "no"
    if row["falls"] not in (0, row["repeats"]):
        text += f" ({row['falls']} of {row['repeats']} runs fell)"
    return text


#: full model: (header, alignment, cell) of the robot's columns
ROBOT_COLUMNS = (
    ("fell", "---", _fell),
    ("realtime ×", "---:", lambda r: _num(r["realtime_factor_median"], ".2f")),
    ("IK tick µs median", "---:", lambda r: _num(r["ik_tick_us_median"], ".0f")),
    ("worst ZMP margin mm", "---:", lambda r: _num(r["worst_zmp_margin_mm"], ".1f")),
    ("max stance slip mm", "---:", lambda r: _num(r["max_stance_slip_mm"], ".1f")),
    ("max tilt °", "---:", lambda r: _num(r["max_tilt_deg"], ".2f")),
)


def table_markdown(table: str, rows: list[dict]) -> str:
    """One of Tables 1-4."""
    scenario, axes, title = TABLES[table]
    robot = ROBOT_COLUMNS if all(r.get("model") == "full" for r in rows) else ()
    lines = [
        f"### Table {table}: {title} ({scenario})",
        "",
        "| controller | basis | inputs | error % | solve ms median | p90 | time saving % "
        "| cycle ms median | cycle saving % | iterations | solved "
        + "".join(f"| {name} " for name, _, _ in robot)
        + "| paper: inputs / error / time / saving |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"
        + "".join(f"{align}|" for _, align, _ in robot)
        + "---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['controller']} | {r['basis']} | {r['inputs']} "
            f"| {_num(r['error_pct'], '.1f', True)} "
            f"| {_num(r['solve_ms_median'])} | {_num(r['solve_ms_p90'])} "
            f"| {_num(r['time_saving_pct'], '.1f', True)} | {_num(r['cycle_ms_median'])} "
            f"| {_num(r['cycle_saving_pct'], '.1f', True)} | {_num(r['iterations_median'], '.1f')} "
            f"| {_feasibility(r)} "
            + "".join(f"| {cell(r)} " for _, _, cell in robot)
            + f"| {_paper(r)} |"
        )
    spreads = [r["error_spread_pct"] for r in rows if r.get("error_spread_pct") is not None]
    if robot and spreads:
        lines += [
            "",
            f"The errors of a row's {rows[0]['repeats']} runs agree to {max(spreads):.1e} "
            "percentage points (the robot's columns come from its first run).",
        ]
    orientation = [r for r in rows if r["controller"] == "orientation"]
    if orientation:
        closed = sum(r["closed_form_solves"] for r in orientation)
        total = sum(r["solves"] for r in orientation)
        gap = max((r["resolve_max_coefficient_gap"] or 0.0) for r in orientation)
        lines += [
            "",
            f"Orientation rows: in {closed} of {total} solves the yaw limits were inactive and the "
            "loop took the yaw QP's closed-form optimum (iterations 0, no proxsuite call), so its "
            "loop cost is the *cycle* column (build + closed form). The *solve* column re-solves "
            "every recorded yaw QP with proxsuite, warm-started like the generator, to time it as "
            f"a QP; the re-solved coefficients match the loop's to {gap:.1e}. Error: the yaw-rate "
            "error in the steady window.",
        ]
    return "\n".join(lines)


def scaling_markdown(rows: list[dict]) -> str:
    """The horizon-scaling table."""
    lines = [
        "### Scaling: forward walking, basis on the x and y jerks, T = 0.1 s",
        "",
        "Laguerre keeps N = 10 functions per axis at every horizon (pole a = 0.3 at N_p = 16, "
        "0.5 beyond); Haar keeps 13/16 of N_p coefficients per axis (the paper's blocking "
        "resolution; a fixed 13 makes the loop fail at long horizons). Inputs = x + y "
        "coefficients. At every horizon the CoP rows hold over the first 16 samples (1.6 s) "
        "and the DCM at the horizon's end; past 1.6 s the cost alone shapes the CoP.",
        "",
        "| N_p | basis | inputs | QP variables | solve ms median | p90 | time saving % "
        "| cycle ms median | cycle saving % | iterations | solved | x error % | repeats |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['horizon']} | {r['basis']} | {r['inputs']} "
            f"| {_num(r['qp_variables_median'], '.0f')} "
            f"| {_num(r['solve_ms_median'])} | {_num(r['solve_ms_p90'])} "
            f"| {_num(r['time_saving_pct'], '.1f', True)} | {_num(r['cycle_ms_median'])} "
            f"| {_num(r['cycle_saving_pct'], '.1f', True)} | {_num(r['iterations_median'], '.1f')} "
            f"| {_feasibility(r)} | {_num(r['error_pct'], '.1f', True)} | {r['repeats']} |"
        )
    return "\n".join(lines)


def markdown(rows: list[dict], header: str, scaling_note: str | None = None) -> str:
    """All tables, Tables 1-4 then the scaling table (or ``scaling_note`` if not run)."""
    parts = [header]
    for table in TABLES:
        selected = [r for r in rows if r["table"] == table]
        if selected:
            parts.append(table_markdown(table, selected))
    scaling = [r for r in rows if r["table"] == "scaling"]
    if scaling:
        parts.append(scaling_markdown(scaling))
    elif scaling_note:
        parts.append(f"### Scaling\n\n{scaling_note}")
    return "\n\n".join(parts) + "\n"
