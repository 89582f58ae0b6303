"""``python -m sim bench-accuracy``: the bases compared at equal accuracy.

The paper's claim is "fewer inputs, similar accuracy". At our default weights Haar and
Laguerre track the forward command 2-3 points worse than pulse at N_p = 16: the CoP weight
β = 10 with the horizon-mean velocity term pulls a basis that cannot shape the jerk
sample by sample away from the command. This mode runs the Tables 1-4 cases (the bases
side by side) under named weight sets and reports, per table, each basis's velocity error
over the steady window and their spread (max - min, in points), so that a weight set can
be judged by both: the bases within 0.5 points of each other, and the robot still walking.

Runs are deterministic, so each case runs once. On the full model (``--model full``) the
three scenarios run (Tables 1, 3, 4: forward, sidewalk, turn; Table 2 is forward again
with the basis on y too), with falls, the worst tilt and the infeasible solves.
"""

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from sim.bench.cases import BASES, table_cases
from sim.bench.measure import scenario_for
from sim.runs.lipm import simulate_lipm
from sim.runs.results import summarise

#: name -> MpcWeights fields changed from the defaults (docs/benchmarks.md)
WEIGHT_SETS: dict[str, dict[str, float]] = {
    "default": {},
    # Herdt et al. 2010 as the issue gives them: α = 1, no mean term, β = 1e-6, γ = 1e-5
    "herdt": {"velocity": 1.0, "mean_velocity": 0.0, "cop": 1e-6, "jerk": 1e-5},
    "cop1": {"cop": 1.0},
    "cop3": {"cop": 3.0},
    "cop0.3": {"cop": 0.3},
    "cop0.1": {"cop": 0.1},
}
#: the axis whose error a table reports: forward x, sidewalk y, turn x
AXIS = {"forward": 0, "sidewalk": 1, "turn": 0}
FULL_TABLES = ("1", "3", "4")


def with_weights(scenario, changes: dict[str, float]):
    """The scenario with these MpcWeights fields changed."""
    config = scenario.config
    weights = dataclasses.replace(config.weights, **changes)
    return dataclasses.replace(scenario, config=dataclasses.replace(config, weights=weights))


def run_weighted(case, changes: dict[str, float]):
    """One run of a table case with these weight changes (as ``measure.run_case``)."""
    scenario = with_weights(scenario_for(case.scenario, case.horizon), changes)
    bases = case.choice().build(case.horizon)
    if case.model == "full":
        from sim.runs.full import simulate_full  # MuJoCo and the robot model: only here

        return simulate_full(scenario, bases, case.family)
    return simulate_lipm(scenario, bases, case.family)


def run_set(name: str, model: str, progress=None) -> list[dict]:
    """One row per table case under weight set ``name``."""
    changes = WEIGHT_SETS[name]
    tables = FULL_TABLES if model == "full" else None
    rows = []
    for case in table_cases(model, tables):
        result = run_weighted(case, changes)
        summary = summarise(result)
        error = summary["velocity_error_pct"][AXIS[case.scenario]]
        row = {
            "weights": name,
            "changes": changes,
            "model": model,
            "table": case.table,
            "scenario": case.scenario,
            "basis": case.family,
            "velocity_error_pct": error,
            "infeasible": summary["mpc"]["infeasible"],
            "solves": summary["mpc"]["solves"],
            "fell": bool(result.fell),
        }
        if model == "full":
            from sim.runs.full import walking_metrics

            row["max_tilt_deg"] = walking_metrics(result.trajectory)["max_tilt_deg"]
        rows.append(row)
        if progress:
            progress(f"{name} table {case.table} {case.family}: {error}")
    return rows


def spreads(rows: list[dict]) -> list[dict]:
    """Per (weight set, table): the bases' errors and their spread [points]."""
    out = []
    keys = list(dict.fromkeys((r["weights"], r["table"]) for r in rows))  # in run order
    for name, table in keys:
        group = {r["basis"]: r for r in rows if (r["weights"], r["table"]) == (name, table)}
        errors = [group[b]["velocity_error_pct"] for b in BASES if b in group]
        finite = [e for e in errors if e is not None]
        out.append(
            {
                "weights": name,
                "table": table,
                "scenario": next(iter(group.values()))["scenario"],
                "errors_pct": {b: group[b]["velocity_error_pct"] for b in group},
                "spread_points": float(np.ptp(finite)) if finite else None,
                "infeasible": sum(group[b]["infeasible"] for b in group),
                "fell": [b for b in group if group[b]["fell"]],
                "max_tilt_deg": max((group[b].get("max_tilt_deg") or 0.0) for b in group)
                if any("max_tilt_deg" in g for g in group.values())
                else None,
            }
        )
    return out


def markdown(summary: list[dict]) -> str:
    """The spreads as a markdown table."""
    lines = [
        "| weights | table | scenario | pulse | haar | laguerre | spread [points] "
        "| infeasible | fell | max tilt [°] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        e = s["errors_pct"]

        def fmt(b, e=e):
            return "—" if e.get(b) is None else f"{e[b]:+.2f}"

        tilt = "—" if s["max_tilt_deg"] is None else f"{s['max_tilt_deg']:.1f}"
        spread = "—" if s["spread_points"] is None else f"{s['spread_points']:.2f}"
        lines.append(
            f"| {s['weights']} | {s['table']} | {s['scenario']} | {fmt('pulse')} | "
            f"{fmt('haar')} | {fmt('laguerre')} | {spread} | {s['infeasible']} | "
            f"{', '.join(s['fell']) or 'none'} | {tilt} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m sim bench-accuracy``."""
    parser = argparse.ArgumentParser(prog="python -m sim bench-accuracy", description=__doc__)
    parser.add_argument("--model", default="lipm", choices=("lipm", "full"))
    parser.add_argument(
        "--weights",
        default="default,herdt,cop1",
        help=f"comma-separated weight sets, of {','.join(WEIGHT_SETS)}",
    )
    parser.add_argument("--json", type=Path, default=None, help="write the rows here")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.weights.split(",") if n.strip()]
    unknown = [n for n in names if n not in WEIGHT_SETS]
    if unknown:
        parser.error(f"unknown weight set(s) {unknown}; choose from {', '.join(WEIGHT_SETS)}")
    rows = []
    for name in names:
        rows += run_set(name, args.model, progress=lambda line: print(line, file=sys.stderr))
    summary = spreads(rows)
    print(markdown(summary))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "spreads": summary}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
