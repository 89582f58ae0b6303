"""A sweep's results as a markdown summary and a plot of the swept fields.

Both are made from the results file alone, so they can be remade at any time (also from
a sweep still running, or one that was interrupted).
"""

import itertools
from pathlib import Path

from sim.sweep.spec import Sweep

#: Columns plotted when the sweep file's [plot] names none.
DEFAULT_PLOT_Y = ("velocity_error_abs_pct", "worst_zmp_margin_m", "mpc.solve_ms.median")
#: Columns of the markdown table besides the swept fields and the end.
TABLE_COLUMNS = (
    "velocity_error_abs_pct",
    "worst_zmp_margin_m",
    "max_tilt_deg",
    "mpc.solve_ms.median",
    "run_wall_s",
)


def sweep_rows(sweep: Sweep, rows: list[dict]) -> list[dict]:
    """The rows of this sweep's runs, in the sweep's order (other rows left out)."""
    from sim.sweep.keys import run_key

    order = {run_key(run): i for i, run in enumerate(sweep.runs)}
    mine = {str(r["key"]): r for r in rows if str(r["key"]) in order}
    return sorted(mine.values(), key=lambda r: order[str(r["key"])])


def _fmt(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.3g}"
    return str(value)


def markdown(sweep: Sweep, rows: list[dict], plot_name: str | None = None) -> str:
    """The summary: counts by end, then one table row a run."""
    ends: dict[str, int] = {}
    for row in rows:
        end = str(row["end"]).split(":")[0]
        ends[end] = ends.get(end, 0) + 1
    counts = ", ".join(f"{n} {end}" for end, n in sorted(ends.items()))
    lines = [
        f"# Sweep `{sweep.name}`",
        "",
        sweep.description,
        "",
        f"{len(rows)} of {len(sweep.runs)} runs have a row: {counts or 'none'}.",
        "",
    ]
    if plot_name:
        lines += [f"![{sweep.name}: the outputs against the swept fields]({plot_name})", ""]
    header = [*sweep.varied, "end", *TABLE_COLUMNS]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = [_fmt(row.get(name)) for name in header]
        if row.get("error"):
            cells[len(sweep.varied)] += f" ({str(row['error']).replace('|', '/')})"
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _numeric(values) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def plot_axes(sweep: Sweep, rows: list[dict]) -> tuple[str | None, list[str]]:
    """The field on the x axis and the fields that make the series."""
    x = sweep.plot.x
    if x is None:
        x = next(
            (f for f in sweep.varied if _numeric([r.get(f) for r in rows])),
            sweep.varied[0] if sweep.varied else None,
        )
    return x, [f for f in sweep.varied if f != x]


def plot(sweep: Sweep, rows: list[dict], path: str | Path) -> Path | None:
    """One panel an output against the x field, one line a combination of the others.

    Runs that did not complete are drawn as crosses. Returns None (and draws nothing)
    when there are no rows or matplotlib is not installed.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    x, series = plot_axes(sweep, rows)
    if not rows or x is None:
        return None
    outputs = list(sweep.plot.y or DEFAULT_PLOT_Y)
    fig, axes = plt.subplots(1, len(outputs), figsize=(4.2 * len(outputs), 3.4), squeeze=False)
    groups = sorted({tuple(str(r.get(f)) for f in series) for r in rows})
    labels = [r.get(x) for r in rows]
    categorical = not _numeric(labels)
    # categories in the sweep's order (rows come in it), not alphabetical
    ticks = list(dict.fromkeys(str(v) for v in labels)) if categorical else None
    for ax, output in zip(axes[0], outputs, strict=True):
        for group, colour in zip(groups, itertools.cycle(plt.rcParams["axes.prop_cycle"])):
            members = [r for r in rows if tuple(str(r.get(f)) for f in series) == group]
            members.sort(key=lambda r: ticks.index(str(r.get(x))) if categorical else r.get(x))
            xs = [ticks.index(str(r.get(x))) if categorical else r.get(x) for r in members]
            ys = [r.get(output) for r in members]
            ys = [float(y) if isinstance(y, int | float) else float("nan") for y in ys]
            label = ", ".join(f"{f}={v}" for f, v in zip(series, group, strict=True)) or None
            style = "o" if categorical else "o-"  # no line between categories
            ax.plot(xs, ys, style, color=colour["color"], label=label)
            bad = [
                (a, b) for a, b, r in zip(xs, ys, members, strict=True) if r["end"] != "completed"
            ]
            if bad:
                ax.plot(*zip(*bad, strict=True), "x", color="red", markersize=10)
        if categorical:
            ax.set_xticks(range(len(ticks)), ticks, rotation=35, ha="right", fontsize=7)
        ax.set_xlabel(x)
        ax.set_title(output, fontsize=9)
        ax.grid(alpha=0.3)
    if any(len(group) for group in groups):
        axes[0][0].legend(fontsize=7)
    fig.suptitle(f"sweep {sweep.name} (red x: did not complete)", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write(sweep: Sweep, rows: list[dict], results_path: Path) -> tuple[Path, Path | None]:
    """Write ``<results>.md`` and ``<results>.png`` beside the results file; their paths."""
    rows = sweep_rows(sweep, rows)
    png = plot(sweep, rows, results_path.with_suffix(".png"))
    md = results_path.with_suffix(".md")
    md.write_text(markdown(sweep, rows, png.name if png else None))
    return md, png
