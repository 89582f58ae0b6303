"""Time series of a run, and its static facts as text.

The 1 kHz trajectory goes on ``sim_time``, the MPC solves on ``mpc_time``, the scenario
and the bases into text documents. An entity holds the series plotted together, one
Scalars column each (float64, so a series reads back bit-exact), sent in one
``send_columns`` call. Arrays the trajectory lacks (the robot's
in LIPM mode) are skipped.
"""

import re

import numpy as np
import rerun as rr

from sim.recording import geometry
from sim.recording import paths as p
from sim.runs.results import RunResult, heading_velocity, summarise

#: Trajectory keys logged elsewhere or not as series.
HANDLED = {
    "t", "com", "com_ref", "com_vel", "zmp", "zmp_ref", "waist_yaw", "contact",
    "base_pos", "base_quat", "left_sole", "right_sole", "footsteps", "footstep_side",
    "q", "link_poses", "link_names",
}  # fmt: skip
FORCE_KEY = re.compile(r"(force|wrench)", re.IGNORECASE)
#: Wider arrays (joint vectors, say) are not plotted as separate series.
MAX_COLUMNS = 12
# colours shared by the plots and the 3D scene (the feet are blue and red: scene.SIDE_RGB)
MEASURED_RGB = (255, 140, 0)
REFERENCE_RGB = (0, 120, 255)
ZMP_RGB = (200, 0, 200)
ZMP_REF_RGB = (40, 170, 80)
#: Velocity components: (measured, command) shades of one hue each.
VELOCITY_RGB = {
    "forward": ((230, 120, 0), (255, 200, 120)),
    "lateral": ((0, 150, 150), (120, 220, 210)),
    "yaw_rate": ((150, 60, 200), (205, 160, 240)),
}
AXES = ("x", "y")


def sim_times(t_s: np.ndarray) -> rr.TimeColumn:
    """The ``sim_time`` column for times ``t_s`` [s]."""
    return rr.TimeColumn(p.SIM_TIME, duration=np.asarray(t_s, dtype=float))


def period_s(result: RunResult) -> float:
    """The MPC sampling period T [s]."""
    config = getattr(result.scenario, "config", None)
    return 0.1 if config is None else float(config.period_s)


def solve_times(result: RunResult) -> list[rr.TimeColumn]:
    """The index columns of the run's solves: t = k T [s] on ``mpc_time`` and ``sim_time``.

    Both, so the per-solve entities show on either timeline (the layout opens on
    ``sim_time``).
    """
    t_s = np.array([plan.k for plan in result.plans], dtype=float) * period_s(result)
    return [rr.TimeColumn(p.MPC_TIME, duration=t_s), sim_times(t_s)]


def _scalars(rec, entity: str, index, columns: dict[str, np.ndarray], colours=None) -> None:
    """One entity, one series per named column, in one send_columns call.

    ``index`` is one ``rr.TimeColumn`` or a list of them (one row each).
    """
    names = list(columns)
    values = np.column_stack([np.asarray(v, dtype=float) for v in columns.values()])
    indexes = index if isinstance(index, list) else [index]
    rec.log(entity, rr.SeriesLines(names=names, colors=colours), static=True)
    rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values))


def log_trajectory_series(rec: rr.RecordingStream, result: RunResult) -> None:
    """Log the per-tick series of the trajectory on sim_time.

    CoM / ZMP reference vs measured, velocity command vs measured, waist yaw, contacts,
    base height and tilt, and any force or other per-tick array the trajectory has.
    """
    traj = result.trajectory
    sim = sim_times(traj["t"])
    for key, root in (("com", p.COM_SERIES), ("zmp", p.ZMP_SERIES)):
        present = [
            (which, key + suffix) for which, suffix in (("measured", ""), ("reference", "_ref"))
        ]
        present = [(which, k) for which, k in present if k in traj]
        if not present:
            continue
        rgb = {"com": (MEASURED_RGB, REFERENCE_RGB), "zmp": (ZMP_RGB, ZMP_REF_RGB)}[key]
        colours = [rgb[0] if which == "measured" else rgb[1] for which, _ in present]
        for a, axis in enumerate(AXES):
            columns = {f"{key} {axis} {which} [m]": traj[k][:, a] for which, k in present}
            _scalars(rec, f"{root}/{axis}", sim, columns, colours)
    _log_velocity(rec, result, sim)
    yaw = _yaw(traj)
    if yaw is not None:
        _scalars(rec, p.WAIST_YAW, sim, {"waist yaw [rad]": yaw})
    if "contact" in traj:
        contact = traj["contact"]
        _scalars(
            rec,
            p.CONTACT,
            sim,
            {"left foot [1 down]": contact[:, 0], "right foot [1 down]": contact[:, 1]},
        )
    if "base_pos" in traj:
        _scalars(rec, p.BASE_HEIGHT, sim, {"base height [m]": traj["base_pos"][:, 2]})
    if "base_quat" in traj:
        tilt = np.degrees(geometry.tilt_rad(traj["base_quat"]))
        _scalars(rec, p.BASE_TILT, sim, {"base tilt [deg]": tilt})
    _log_other_arrays(rec, traj, sim)


def _yaw(traj: dict) -> np.ndarray | None:
    if "waist_yaw" in traj:
        return traj["waist_yaw"]
    if "base_quat" in traj:
        return geometry.yaw_rad(traj["base_quat"])
    return None


def _log_velocity(rec, result: RunResult, sim) -> None:
    """Velocity command vs measured, in the heading frame (results.heading_velocity)."""
    traj = result.trajectory
    yaw = _yaw(traj)
    if yaw is None or "com" not in traj or len(traj["t"]) < 2:
        return
    measured = heading_velocity({**traj, "waist_yaw": yaw})
    command_at = getattr(result.scenario, "command_at", None)
    command = None if command_at is None else np.asarray(command_at(traj["t"]), dtype=float)
    for i, name in enumerate(("forward", "lateral", "yaw_rate")):
        unit = "rad/s" if name == "yaw_rate" else "m/s"
        columns = {f"{name} measured [{unit}]": measured[:, i]}
        if command is not None:
            columns[f"{name} command [{unit}]"] = command[:, i]
        _scalars(rec, f"{p.VELOCITY}/{name}", sim, columns, VELOCITY_RGB[name][: len(columns)])


#: Units of the per-tick arrays plotted under plots/forces and plots/other.
UNITS = {
    "force": "N", "wrench": "N", "zmp_margin": "m", "dcm_error": "m", "com_offset": "m",
    "foot_tilt": "rad", "foot_height": "m", "com_estimate": "m", "com_vel": "m/s",
    "zmp_desired": "m", "sole_ref": "m", "contact_ref": "1 planned down",
    "waist_yaw_ref": "rad", "sole_quat": "quaternion",
}  # fmt: skip
XYZ = ("x", "y", "z")


def series_names(key: str, n_columns: int) -> list[str]:
    """Readable names with units of an array's columns: ``left force z [N]``.

    Three columns are x, y, z; two of a ``left``/``right`` pair are left, right;
    otherwise the column index.
    """
    unit = next((u for part, u in UNITS.items() if part in key), None)
    suffix = f" [{unit}]" if unit else ""
    label = key.replace("_", " ")
    if n_columns == 1:
        return [label + suffix]
    if n_columns <= 3:
        parts = XYZ if key != "contact_ref" else ("left", "right")
        return [f"{label} {parts[c]}{suffix}" for c in range(n_columns)]
    return [f"{label} {c}{suffix}" for c in range(n_columns)]


def _log_other_arrays(rec, traj: dict, sim) -> None:
    """Per-tick numeric arrays not handled above, one entity per key.

    Forces and wrenches go under plots/forces, the rest under plots/other; one series
    per column.
    """
    n = len(traj["t"])
    for key, values in traj.items():
        values = np.asarray(values)
        if (
            key in HANDLED
            or values.ndim == 0
            or values.shape[0] != n
            or values.dtype.kind not in "biuf"
        ):
            continue
        flat = values.reshape(n, -1)
        if flat.shape[1] > MAX_COLUMNS:
            continue
        root = p.FORCES if FORCE_KEY.search(key) else p.OTHER
        names = series_names(key, flat.shape[1])
        _scalars(
            rec,
            f"{root}/{rr.escape_entity_path_part(key)}",
            sim,
            dict(zip(names, flat.T, strict=True)),
        )


def log_solves(rec: rr.RecordingStream, result: RunResult) -> None:
    """Per MPC solve (mpc_time and sim_time): times, iterations, QP sizes, feasibility, status."""
    stats = [plan.stats for plan in result.plans]
    if not stats:
        return
    mpc = solve_times(result)
    for entity, fields in p.MPC_SERIES.items():
        columns = {label: [getattr(s, name) for s in stats] for name, label in fields}
        _scalars(rec, entity, mpc, columns)
    _scalars(rec, p.FEASIBLE, mpc, {"feasible [1 yes, 0 no]": [float(s.feasible) for s in stats]})
    rec.send_columns(
        p.STATUS,
        indexes=mpc,
        columns=rr.TextLog.columns(
            text=[f"k={plan.k}: {plan.stats.status}" for plan in result.plans],
            level=["INFO" if s.feasible else "WARN" for s in stats],
        ),
    )


def log_run_info(rec: rr.RecordingStream, result: RunResult) -> None:
    """Static text: the run (scenario, model, end) and the bases on each input channel."""
    scenario = result.scenario
    name = getattr(scenario, "name", str(scenario))
    lines = [
        f"# {name} [{result.model}, {result.basis}]",
        "",
        f"- end: {result.end}",
        f"- simulated: {result.sim_time_s:.3f} s, wall time {result.wall_time_s:.3f} s",
    ]
    description = getattr(scenario, "description", "")
    if description:
        lines.append(f"- {description}")
    rec.log(p.RUN_INFO, rr.TextDocument("\n".join(lines), media_type="text/markdown"), static=True)
    rec.log(
        p.HEADLINE,
        rr.TextDocument("\n".join(headline_lines(result)), media_type="text/markdown"),
        static=True,
    )
    bases = result.bases
    if bases is not None:
        rows = [
            f"- {axis}: {b.name} ({b.n_inputs} of {b.horizon})"
            for axis, b in (("x", bases.x), ("y", bases.y), ("yaw", bases.yaw))
        ]
        text = "# bases (inputs of N_c)\n\n" + "\n".join(rows)
        rec.log(p.BASES, rr.TextDocument(text, media_type="text/markdown"), static=True)


def headline_lines(result: RunResult) -> list[str]:
    """The numbers the command line prints about a run, as markdown lines.

    Velocity error, tilt, ZMP margin, stance slip, how it ended; those the run lacks (the
    LIPM has no robot) are left out.
    """
    summary = summarise(result)
    name = getattr(result.scenario, "name", str(result.scenario))
    lines = [f"# {name}: {summary['end']} after {summary['sim_time_s']:.2f} s", ""]
    errors = summary.get("velocity_error_pct") or ()
    labels = ("v_x", "v_y", "yaw rate")
    shown = [f"{lab} {e:+.1f} %" for lab, e in zip(labels, errors, strict=False) if e is not None]
    if shown:
        lo, hi = summary["velocity_window_s"]
        lines.append(f"- velocity error ({lo:g}-{hi:g} s): " + ", ".join(shown))
    if summary.get("max_tilt_deg") is not None:
        lines.append(f"- max base tilt: {summary['max_tilt_deg']:.1f} deg")
    margin = summary.get("worst_zmp_margin_m", summary.get("zmp_margin_m"))
    if margin is not None:
        lines.append(f"- worst ZMP margin inside the support polygon: {margin * 1e3:+.1f} mm")
    if summary.get("max_stance_slip_m") is not None:
        lines.append(f"- max stance-foot slip: {summary['max_stance_slip_m'] * 1e3:.1f} mm")
    mpc = summary.get("mpc", {})
    if mpc.get("solves"):
        solve = mpc["solve_ms"]
        lines.append(
            f"- MPC: {mpc['solves']} solves, {mpc['infeasible']} infeasible, cycle "
            f"{solve['median']:.2f} ms median, {solve['p90']:.2f} ms p90"
        )
    return lines
