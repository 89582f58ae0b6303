"""Figures of the benchmark (needs matplotlib, the ``plots`` extra).

- ``solve_times.png``: pooled per-solve proxsuite times per basis, one panel per table
  (box: quartiles, whiskers: 10th-90th percentile); the dot is the cycle median.
- ``trajectories_table<k>.png``: CoM and ZMP paths and the footsteps per basis, as the
  paper's Figures 10-13 (docs/model.md): forward, forward with the y jerk on the basis,
  sidewalk, turn.
- ``scaling.png``: solve and cycle medians against the horizon.

The full model's figures get the prefix ``full_`` (``full_solve_times.png`` ...), so
they can sit beside the LIPM's.
"""

from pathlib import Path

import numpy as np

from sim.bench.cases import BASES, TABLES
from sim.bench.measure import Pool

COLOURS = {"pulse": "tab:blue", "haar": "tab:orange", "laguerre": "tab:green"}


def available() -> bool:
    """Matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def solve_times(pools: list[Pool], path: Path) -> None:
    """Box plots of the pooled solve times, per table and basis."""
    plt = _pyplot()
    panels = [(t, "position") for t in TABLES] + [("4", "orientation")]
    panels = [(t, c) for t, c in panels if any(p.case.table == t and p.repeats for p in pools)]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.6), sharey=False)
    axes = np.atleast_1d(axes)
    for ax, (table, controller) in zip(axes, panels, strict=True):
        selected = [p for p in pools if p.case.table == table and p.repeats]
        if controller == "orientation":
            data = [np.asarray(p.yaw_resolve_ms) for p in selected]
            cycles = [np.median(p.yaw_loop_ms) for p in selected]
        else:
            data = [np.asarray(p.solve_ms) for p in selected]
            cycles = [np.median(p.cycle_ms) for p in selected]
        labels = [p.case.family for p in selected]
        ax.boxplot(data, tick_labels=labels, whis=(10, 90), showfliers=False)
        ax.plot(range(1, len(cycles) + 1), cycles, "o", color="k", label="cycle median")
        ax.set_title(f"Table {table} {controller}", fontsize=9)
        ax.set_ylabel("ms")
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=7)
    fig.suptitle("proxsuite time per solve (box), build + solve median (dot)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _feet(ax, trajectory: dict, length_m: float, width_m: float) -> None:
    from matplotlib.patches import Rectangle

    for _, x, y, yaw in trajectory["footsteps"]:
        c, s = np.cos(yaw), np.sin(yaw)
        corner = np.array([x, y]) - np.array([[c, -s], [s, c]]) @ [length_m / 2, width_m / 2]
        ax.add_patch(
            Rectangle(
                corner, length_m, width_m, angle=np.degrees(yaw), fill=False, lw=0.8, color="0.4"
            )
        )


def trajectories(pools: list[Pool], table: str, path: Path) -> None:
    """CoM / ZMP / footsteps in the ground plane, one panel per basis."""
    plt = _pyplot()
    selected = [p for p in pools if p.case.table == table and p.first is not None]
    if not selected:
        return
    fig, axes = plt.subplots(1, len(selected), figsize=(4.2 * len(selected), 4.2))
    axes = np.atleast_1d(axes)
    for ax, pool in zip(axes, selected, strict=True):
        traj = pool.first.trajectory
        polygon = pool.first.scenario.config.polygon
        _feet(ax, traj, polygon.sole_length_m, polygon.sole_width_m)
        ax.plot(traj["zmp"][:, 0], traj["zmp"][:, 1], lw=0.8, color="tab:red", label="ZMP")
        ax.plot(
            traj["com"][:, 0],
            traj["com"][:, 1],
            lw=1.5,
            color=COLOURS[pool.case.family],
            label="CoM",
        )
        error = pool.summary["velocity_error_pct"]
        shown = ", ".join(
            f"{n} {e:+.1f} %"
            for n, e in zip(("v_x", "v_y", "ω"), error, strict=True)
            if e is not None
        )
        failed = sum(not f for f in pool.feasible[: len(pool.first.plans)])
        ax.set_title(
            f"{pool.case.family}: {shown}" + (f", {failed} failed" if failed else ""), fontsize=9
        )
        ax.set_xlabel("x [m]")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].set_ylabel("y [m]")
    axes[0].legend(fontsize=7)
    scenario, _, title = TABLES[table]
    model = "Talos in MuJoCo" if selected[0].case.model == "full" else "LIPM"
    fig.suptitle(f"Table {table}: {title} ({scenario}, {model})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def scaling(rows: list[dict], path: Path) -> None:
    """Solve and cycle medians against N_p, per basis."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for basis in BASES:
        selected = sorted((r for r in rows if r["basis"] == basis), key=lambda r: r["horizon"])
        n = [r["horizon"] for r in selected]
        colour = COLOURS[basis]
        ax.plot(
            n, [r["cycle_ms_median"] for r in selected], "-o", color=colour, label=f"{basis} cycle"
        )
        ax.plot(
            n, [r["solve_ms_median"] for r in selected], "--s", color=colour, label=f"{basis} solve"
        )
        for r in selected:
            if r["infeasible"]:
                ax.annotate(
                    f"{r['infeasible']} failed", (r["horizon"], r["cycle_ms_median"]), fontsize=7
                )
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("horizon N_p (T = 0.1 s)")
    ax.set_ylabel("median ms per MPC cycle")
    ax.legend(fontsize=7)
    ax.set_title("Scaling: forward, basis on x and y", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(pools: list[Pool], rows: list[dict], directory: Path, prefix: str = "") -> list[Path]:
    """Every figure into ``directory``, each name prefixed by ``prefix``; returns the files."""
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    table_pools = [p for p in pools if p.case.table != "scaling"]
    if any(p.repeats for p in table_pools):
        solve_times(table_pools, directory / f"{prefix}solve_times.png")
        written.append(directory / f"{prefix}solve_times.png")
    for table in TABLES:
        path = directory / f"{prefix}trajectories_table{table}.png"
        if any(p.case.table == table and p.first is not None for p in pools):
            trajectories(pools, table, path)
            written.append(path)
    scaling_rows = [r for r in rows if r["table"] == "scaling"]
    if scaling_rows:
        scaling(scaling_rows, directory / f"{prefix}scaling.png")
        written.append(directory / f"{prefix}scaling.png")
    return written
