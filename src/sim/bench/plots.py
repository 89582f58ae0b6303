"""Figures of the benchmark (needs matplotlib, the ``plots`` extra).

- ``solve_times.png``: pooled per-solve proxsuite times per basis, one panel per table
  (box: quartiles, whiskers: 10th-90th percentile); the dot is the cycle median. The
  position panels share one scale; inputs are in the labels.
- ``trajectories_table<k>.png``: CoM and ZMP paths and the footsteps per basis, as the
  paper's Figures 10-13 (docs/model.md): forward, forward with the y jerk on the basis,
  sidewalk, turn; left feet blue, right red; below, the CoM along the walk against time
  and each basis's CoM minus the pulse basis's.
- ``scaling.png``: solve and cycle medians against the horizon, the pulse / basis
  ratio of the cycle marked at each N_p.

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


#: Colours of the feet, as in the recording: left blue, right red.
SIDE_COLOURS = ("tab:blue", "tab:red")
#: The axis a table's scenario walks along, for its x(t) / y(t) panel.
MAIN_AXIS = {"forward": 0, "sidewalk": 1, "turn": 0}
#: CoM paths closer than this to the pulse basis's are the same path (rounding) [mm].
SAME_PATH_MM = 1e-6


def _inputs(pool: Pool, axes: tuple[str, ...]) -> int:
    bases = (
        pool.first.bases if pool.first is not None else pool.case.choice().build(pool.case.horizon)
    )
    return int(sum(getattr(bases, a).n_inputs for a in axes))


def _position_axes(pool: Pool) -> tuple[str, ...]:
    """The position QP's channels on the basis, whose inputs the tables count."""
    return tuple(a for a in pool.case.axes if a in ("x", "y")) or ("x",)


def solve_times(pools: list[Pool], path: Path) -> None:
    """Box plots of the pooled solve times, per table and basis.

    The position QP's panels share one y scale, so the tables compare at a glance; the
    orientation QP (Table 4) has its own, being ten times smaller. Each basis is labelled
    with its number of inputs.
    """
    plt = _pyplot()
    panels = [(t, "position") for t in TABLES] + [("4", "orientation")]
    panels = [(t, c) for t, c in panels if any(p.case.table == t and p.repeats for p in pools)]
    n_position = sum(c == "position" for _, c in panels)
    widths = [1.0] * len(panels)
    fig, axes = plt.subplots(
        1, len(panels), figsize=(3.0 * len(panels), 3.8), gridspec_kw={"width_ratios": widths}
    )
    axes = np.atleast_1d(axes)
    position_top = 0.0
    for ax, (table, controller) in zip(axes, panels, strict=True):
        selected = [p for p in pools if p.case.table == table and p.repeats]
        if controller == "orientation":
            data = [np.asarray(p.yaw_resolve_ms) for p in selected]
            dots = [np.median(p.yaw_resolve_ms) for p in selected]
            axes_used = ("yaw",)
            dot_label = "proxsuite median"
        else:
            data = [np.asarray(p.solve_ms) for p in selected]
            dots = [np.median(p.cycle_ms) for p in selected]
            axes_used = None
            dot_label = "build + solve median"
        labels = [
            f"{p.case.family}\n{_inputs(p, axes_used or _position_axes(p))} inputs"
            for p in selected
        ]
        ax.boxplot(data, tick_labels=labels, whis=(10, 90), showfliers=False)
        marker = "D" if controller == "orientation" else "o"
        ax.plot(range(1, len(dots) + 1), dots, marker, color="k", label=dot_label)
        top = max([float(np.percentile(d, 90)) for d in data if d.size] + list(dots))
        ax.set_title(f"Table {table}, {controller} QP", fontsize=9)
        ax.tick_params(axis="x", labelsize=8)
        ax.set_ylim(0, 1.1 * top)
        if controller == "position":
            position_top = max(position_top, top)
        ax.grid(axis="y", alpha=0.3)
    for ax, (_, controller) in zip(axes, panels, strict=True):
        if controller == "position":
            ax.set_ylim(0, 1.1 * position_top)  # one scale: the tables compare
    axes[0].set_ylabel("time per solve [ms]")
    if n_position < len(panels):
        axes[n_position].set_ylabel("time per solve [ms] (own scale)")
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], ls="", marker="o", color="k", label="position: build + solve median"),
        Line2D([], [], ls="", marker="D", color="k", label="orientation: proxsuite median"),
    ]
    fig.legend(handles=handles, loc="upper right", fontsize=8, ncol=2, frameon=False)
    fig.suptitle(
        "proxsuite time per solve (box: quartiles, whiskers: 10th-90th percentile)",
        fontsize=10,
        x=0.02,
        ha="left",
    )
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _feet(ax, trajectory: dict, length_m: float, width_m: float) -> None:
    """The landed footsteps, left blue and right red."""
    from matplotlib.patches import Rectangle

    sides = trajectory.get("footstep_side")
    for i, (_, x, y, yaw) in enumerate(trajectory["footsteps"]):
        c, s = np.cos(yaw), np.sin(yaw)
        corner = np.array([x, y]) - np.array([[c, -s], [s, c]]) @ [length_m / 2, width_m / 2]
        colour = "0.4" if sides is None else SIDE_COLOURS[int(sides[i])]
        ax.add_patch(
            Rectangle(
                corner, length_m, width_m, angle=np.degrees(yaw), fill=False, lw=0.8, color=colour
            )
        )


def _error_text(pool: Pool) -> str:
    error = pool.summary["velocity_error_pct"]
    shown = ", ".join(
        f"{n} {e:+.1f} %" for n, e in zip(("v_x", "v_y", "ω"), error, strict=True) if e is not None
    )
    failed = sum(not f for f in pool.feasible[: len(pool.first.plans)])
    return shown + (f", {failed} failed" if failed else "")


def trajectories(pools: list[Pool], table: str, path: Path) -> None:
    """Per basis, the ground plane (shared scales); below, the walk's axis over time.

    Top: CoM, ZMP and the footsteps (left blue, right red), one panel per basis, all on
    the same axes. Bottom left: the CoM along the axis the scenario walks (x for forward
    and turn, y for sidewalk) against time, every basis; bottom right: each basis's CoM
    minus the pulse basis's [mm], where the bases differ when the paths look alike.
    """
    plt = _pyplot()
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    selected = [p for p in pools if p.case.table == table and p.first is not None]
    if not selected:
        return
    n = len(selected)
    width_in = 4.0 * max(n, 2)
    steps = np.vstack([p.first.trajectory["footsteps"][:, 1:3] for p in selected])
    span = np.ptp(steps, axis=0) + 0.35 if len(steps) else np.array([1.0, 1.0])
    top_in = float(np.clip(width_in / n * span[1] / span[0], 1.6, 4.5))  # equal axes
    fig = plt.figure(figsize=(width_in, top_in + 4.0))
    grid = fig.add_gridspec(2, 2 * n, height_ratios=[top_in, 3.2])
    top = [fig.add_subplot(grid[0, 2 * i : 2 * i + 2]) for i in range(n)]
    for ax in top[1:]:
        ax.sharex(top[0])
        ax.sharey(top[0])
    for ax, pool in zip(top, selected, strict=True):
        traj = pool.first.trajectory
        polygon = pool.first.scenario.config.polygon
        _feet(ax, traj, polygon.sole_length_m, polygon.sole_width_m)
        ax.plot(traj["zmp"][:, 0], traj["zmp"][:, 1], lw=0.7, color="tab:purple", label="ZMP")
        ax.plot(
            traj["com"][:, 0], traj["com"][:, 1], lw=1.6, color=COLOURS[pool.case.family],
            label="CoM",
        )  # fmt: skip
        inputs = _inputs(pool, _position_axes(pool))
        ax.set_title(f"{pool.case.family} ({inputs} inputs): {_error_text(pool)}", fontsize=8)
        ax.set_xlabel("x [m]")
        ax.set_aspect("equal", adjustable="box")
        ax.xaxis.set_major_locator(MaxNLocator(3 if span[0] < 0.5 else 6))
        ax.grid(alpha=0.3)
    top[0].set_ylabel("y [m]")
    handles = [
        Line2D([], [], color="k", lw=1.6, label="CoM (colour: basis)"),
        Line2D([], [], color="tab:purple", lw=0.7, label="ZMP"),
        Line2D([], [], color=SIDE_COLOURS[0], lw=0.8, label="left foot"),
        Line2D([], [], color=SIDE_COLOURS[1], lw=0.8, label="right foot"),
    ]
    fig.legend(handles=handles, fontsize=7, loc="upper right", ncol=4, frameon=False)
    scenario, _, title = TABLES[table]
    a = MAIN_AXIS.get(scenario, 0)
    name = "xy"[a]
    along = fig.add_subplot(grid[1, :n])
    diff = fig.add_subplot(grid[1, n:])
    pulse = next((p for p in selected if p.case.family == "pulse"), None)
    largest_mm = 0.0
    for pool in selected:
        traj = pool.first.trajectory
        colour = COLOURS[pool.case.family]
        along.plot(traj["t"], traj["com"][:, a], lw=1.3, color=colour, label=pool.case.family)
        if pulse is not None and pool is not pulse:
            ref = pulse.first.trajectory
            m = min(len(ref["t"]), len(traj["t"]))
            delta_mm = (traj["com"][:m, :2] - ref["com"][:m, :2]) * 1e3
            largest_mm = max(largest_mm, float(np.abs(delta_mm).max()) if m else 0.0)
            diff.plot(
                traj["t"][:m],
                delta_mm[:, a],
                lw=1.2,
                color=colour,
                label=f"{pool.case.family} {name}",
            )
            other = 1 - a
            diff.plot(
                traj["t"][:m], delta_mm[:, other], lw=0.9, ls="--", color=colour,
                label=f"{pool.case.family} {'xy'[other]}",
            )  # fmt: skip
    along.set_xlabel("t [s]")
    along.set_ylabel(f"CoM {name} [m]")
    along.set_title(f"CoM {name}(t), every basis", fontsize=9)
    along.grid(alpha=0.3)
    along.legend(fontsize=7, loc="best")
    diff.set_xlabel("t [s]")
    diff.set_ylabel("CoM minus pulse's [mm]")
    diff.set_title("where the bases differ: CoM minus the pulse basis's", fontsize=9)
    zero = diff.axhline(0.0, color="0.5", lw=0.6)
    diff.grid(alpha=0.3)
    if largest_mm < SAME_PATH_MM:  # rounding, not a difference: say so, do not plot noise
        for line in [line for line in diff.lines if line is not zero]:
            line.remove()
        diff.set_ylim(-1.0, 1.0)
        diff.text(
            0.5, 0.7, f"every basis within {SAME_PATH_MM:g} mm of the pulse basis's CoM",
            transform=diff.transAxes, ha="center", va="center", fontsize=9,
        )  # fmt: skip
    elif len(diff.lines) > 1:
        diff.legend(fontsize=7, loc="best", ncol=2)
    model = "Talos in MuJoCo" if selected[0].case.model == "full" else "LIPM"
    fig.suptitle(f"Table {table}: {title} ({scenario}, {model})", fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def scaling(rows: list[dict], path: Path) -> None:
    """Solve and cycle medians against N_p, per basis; pulse / basis ratios marked."""
    plt = _pyplot()
    from matplotlib.ticker import FuncFormatter, LogLocator

    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    pulse = {r["horizon"]: r for r in rows if r["basis"] == "pulse"}
    horizons = sorted({r["horizon"] for r in rows})
    for basis in BASES:
        selected = sorted((r for r in rows if r["basis"] == basis), key=lambda r: r["horizon"])
        if not selected:
            continue
        n = [r["horizon"] for r in selected]
        colour = COLOURS[basis]
        inputs = "/".join(str(r["inputs"]) for r in selected)
        ax.plot(
            n, [r["cycle_ms_median"] for r in selected], "-o", color=colour,
            label=f"{basis} cycle ({inputs} inputs)",
        )  # fmt: skip
        ax.plot(
            n, [r["solve_ms_median"] for r in selected], "--s", color=colour, alpha=0.7,
            label=f"{basis} solve",
        )  # fmt: skip
        for r in selected:
            if r["infeasible"]:
                ax.annotate(
                    f"{r['infeasible']} failed", (r["horizon"], r["cycle_ms_median"]),
                    fontsize=7, color=colour, xytext=(4, -10), textcoords="offset points",
                )  # fmt: skip
            base = pulse.get(r["horizon"])
            if basis != "pulse" and base is not None and r["cycle_ms_median"] > 0:
                ratio = base["cycle_ms_median"] / r["cycle_ms_median"]
                ax.annotate(
                    f"{ratio:.1f}x", (r["horizon"], r["cycle_ms_median"]), fontsize=7,
                    color=colour, xytext=(5, 3), textcoords="offset points",
                )  # fmt: skip
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(horizons)
    ax.set_xticklabels([str(h) for h in horizons])
    ax.xaxis.set_minor_locator(LogLocator(base=2, subs=()))
    ax.set_xlim(horizons[0] / 1.15, horizons[-1] * 1.3)  # room for the ratio labels
    ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_minor_locator(LogLocator(base=10, subs=()))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_xlabel("horizon N_p [samples of T = 0.1 s]")
    ax.set_ylabel("median time per MPC cycle [ms]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.set_title(
        "Scaling: forward, basis on x and y; labels: pulse cycle / basis cycle", fontsize=9
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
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
