"""The blueprint a recording opens on, and the one of a live stream.

The 3D world framing the whole walk above a top view of the ground (footholds, support
polygon, CoM projection and ZMP, no meshes in the way), and the plots: CoM/ZMP x and y,
the MPC solve times, the other series in tabs. It opens on ``sim_time`` with the time
panel collapsed; the per-solve entities are on that timeline too (at t = k T).

The plots' y ranges come from the data (:func:`value_range`) with room for the legend
above the curves, so a legend does not cover them and one outlier (a 4 ms solve among
0.3 ms ones) does not flatten the rest: the solve-time plot is clipped at five times
the median solve and says so in its title.
"""

import inspect

import numpy as np
import rerun.blueprint as rrb

from sim.recording import paths as p

#: The eye's offset from the point it looks at, and that point's height [m]:
#: ahead and to the right of a robot walking along +x, a little above it.
EYE_OFFSET_M = (1.6, -2.6, 0.7)
LOOK_HEIGHT_M = 0.8
#: The top view's eye above the point it looks at [m] (a little behind, for perspective).
TOP_EYE_OFFSET_M = (0.0, -0.05, 1.8)
#: Legends in the top left corner, above the curves (the ranges leave room there).
LEGEND = rrb.PlotLegend(corner=rrb.components.Corner2D.LeftTop)
#: Share of a plot's height kept free above the data, for the legend.
LEGEND_ROOM = 0.45
#: The solve-time plot is clipped at this many times the median solve, if a solve is above.
CLIP_TIMES_MEDIAN = 5.0


def value_range(*arrays, room: float = LEGEND_ROOM, floor: float | None = None):
    """(lo, hi) covering the finite values of ``arrays``, with ``room`` of it free on top.

    Returns None when there is nothing finite. A constant series gets a small span, so
    the axis shows more than one tick.
    """
    present = [np.ravel(np.asarray(a, dtype=float)) for a in arrays if np.size(a)]
    values = np.concatenate(present) if present else np.zeros(0)
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    lo, hi = float(values.min()), float(values.max())
    if floor is not None:
        lo = min(lo, floor)
    span = max(hi - lo, 1e-3, 0.05 * max(abs(lo), abs(hi)))
    lo -= 0.05 * span
    return (lo, lo + span * 1.05 / (1.0 - room))


def _plot(name: str, *entities: str, origin: str = p.PLOTS, y_range=None) -> rrb.TimeSeriesView:
    """A time series view of ``entities`` (each with its children), y over ``y_range``."""
    contents = [f"+ /{e}/**" for e in entities] if entities else "$origin/**"
    axis = None if y_range is None else rrb.ScalarAxis(range=y_range, zoom_lock=False)
    return rrb.TimeSeriesView(
        origin=origin, contents=contents, name=name, plot_legend=LEGEND, axis_y=axis
    )


def world_view(
    start_xy: tuple[float, float] = (0.0, 0.0), track: str | None = None, scale: float = 1.0
):
    """The 3D world, looking at ``start_xy`` [m] from :data:`EYE_OFFSET_M` times ``scale``.

    With ``track`` the eye follows that entity (``tracking_entity``). The layouts do not
    ask for it: in rerun 0.41 and 0.46's web viewer it puts the eye on the entity, a
    close-up of the pelvis (seen in headless Chromium), so :func:`for_trajectory` frames
    the whole walk instead.
    """
    x, y = start_xy
    controls = _orbit((x, y, LOOK_HEIGHT_M), EYE_OFFSET_M, scale, (0.0, 0.0, 1.0), track)
    return rrb.Spatial3DView(origin=p.WORLD, name="world (z up, m)", eye_controls=controls)


def _orbit(target, offset_m, scale: float, up, track: str | None):
    """An orbital eye looking at ``target`` from ``target + scale * offset_m``."""
    eye = tuple(a + scale * b for a, b in zip(target, offset_m, strict=True))
    return rrb.EyeControls3D(
        kind=rrb.components.Eye3DKind.Orbital,
        position=eye,
        look_target=target,
        eye_up=up,
        tracking_entity=track,
    )


def ground_view(
    start_xy: tuple[float, float] = (0.0, 0.0), track: str | None = None, scale: float = 1.0
):
    """The ground seen from above without the robot's meshes: feet, polygon, CoM, ZMP."""
    x, y = start_xy
    controls = _orbit((x, y, 0.0), TOP_EYE_OFFSET_M, scale, (0.0, 1.0, 0.0), track)
    contents = [
        f"+ /{p.WORLD}/**",
        f"- /{p.LINKS}/**",
        f"- /{p.SKELETON}",
        f"- /{p.COM_LINE}",
        f"- /{p.COM}",
        f"- /{p.COM_REF}",
        f"- /{p.PLAN}/**",
    ]
    return rrb.Spatial3DView(
        origin=p.WORLD,
        contents=contents,
        name="ground from above: feet, support polygon, CoM on the ground, ZMP",
        eye_controls=controls,
    )


def _solve_title_and_range(solve_ms):
    """The solve-time plot's title and y range: clipped at a high percentile if need be."""
    if solve_ms is None or not np.size(solve_ms):
        return "MPC solve [ms]", None
    solve_ms = np.asarray(solve_ms, dtype=float)
    top = float(solve_ms.max())
    clip = CLIP_TIMES_MEDIAN * float(np.median(solve_ms))
    if top <= clip:
        return "MPC solve [ms]", value_range(solve_ms, floor=0.0)
    return (
        f"MPC solve [ms], clipped at {clip:.2f} ms (max {top:.2f} ms)",
        value_range(np.clip(solve_ms, 0.0, clip), floor=0.0),
    )


def blueprint(
    start_xy: tuple[float, float] = (0.0, 0.0),
    track: str | None = None,
    ranges: dict | None = None,
    solve_ms=None,
    scale: float = 1.0,
) -> rrb.Blueprint:
    """The default layout of a run's recording.

    Args:
        start_xy: where the run starts, in the world [m]: the 3D views open on it.
        track: an entity for the 3D views to follow, or None for a fixed eye (see
            :func:`world_view`).
        scale: the eyes' distance, times their default offsets (1: one step's frame).
        ranges: plot name -> y range, from :func:`ranges_of`; missing ones autoscale.
        solve_ms: the solves' cycle times [ms], for the clipped solve-time plot.
    """
    ranges = ranges or {}
    velocity = f"{p.VELOCITY}/"
    solve_title, solve_range = _solve_title_and_range(solve_ms)
    plots = rrb.Vertical(
        _plot(
            "x: CoM and ZMP [m]", f"{p.COM_SERIES}/x", f"{p.ZMP_SERIES}/x", y_range=ranges.get("x")
        ),
        _plot(
            "y: CoM and ZMP [m]", f"{p.COM_SERIES}/y", f"{p.ZMP_SERIES}/y", y_range=ranges.get("y")
        ),
        _plot(solve_title, origin=p.SOLVE_MS, y_range=solve_range),
        rrb.Tabs(
            rrb.TextDocumentView(origin=p.HEADLINE, name="headline"),
            _plot("velocity [m/s]", velocity + "forward", velocity + "lateral"),
            _plot("yaw rate [rad/s]", velocity + "yaw_rate"),
            _plot("ZMP margin [m]", p.ZMP_MARGIN, y_range=ranges.get("zmp_margin")),
            _plot("DCM error [m]", p.DCM_ERROR),
            _plot("waist yaw [rad]", p.WAIST_YAW, y_range=ranges.get("waist_yaw")),
            _plot("contacts [1 down]", p.CONTACT, y_range=(-0.1, 1.8)),
            _plot("base height [m]", p.BASE_HEIGHT),
            _plot("base tilt [deg]", p.BASE_TILT),
            _plot("forces [N]", p.FORCES),
            _plot("MPC iterations [count]", p.ITERATIONS),
            _plot("QP size [rows, variables]", p.QP_SIZE),
            _plot("MPC feasible [1 yes]", p.FEASIBLE, y_range=(-0.1, 1.8)),
            rrb.TextLogView(origin=p.STATUS, name="MPC status"),
            rrb.TextDocumentView(origin=p.RUN_INFO, name="run"),
            rrb.TextDocumentView(origin=p.BASES, name="bases"),
        ),
        row_shares=[2, 2, 1.5, 2.5],
    )
    world = rrb.Vertical(
        world_view(start_xy, track, scale),
        ground_view(start_xy, track, scale),
        row_shares=[3, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(world, plots, column_shares=[3, 2]),
        _time_panel(),
        collapse_panels=True,
    )


def live(start_xy: tuple[float, float] = (0.0, 0.0)) -> rrb.Blueprint:
    """The layout of a live stream: the 3D views over the start, CoM/ZMP, solve times.

    The eyes stand back (the walk's length is not known yet): twice the default distance.
    """
    plots = rrb.Vertical(
        _plot("x: CoM and ZMP [m]", f"{p.COM_SERIES}/x", f"{p.ZMP_SERIES}/x"),
        _plot("y: CoM and ZMP [m]", f"{p.COM_SERIES}/y", f"{p.ZMP_SERIES}/y"),
        _plot("MPC solve [ms] (live)", origin=p.SOLVE_MS),
    )
    world = rrb.Vertical(
        world_view(start_xy, scale=2.0), ground_view(start_xy, scale=1.5), row_shares=[3, 2]
    )
    return rrb.Blueprint(
        rrb.Horizontal(world, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline=p.SIM_TIME, state=rrb.components.PanelState.Collapsed),
        collapse_panels=True,
    )


def _time_panel() -> rrb.TimePanel:
    """The time panel on simulated time, collapsed, paused at the start where rerun allows.

    rerun 0.46 has no ``play_state`` (the viewer opens a file at its last frame and
    paused); a loop over the whole run (``loop_mode``) is what it offers instead.
    """
    options = {
        "timeline": p.SIM_TIME,
        "state": rrb.components.PanelState.Collapsed,
        "loop_mode": rrb.components.LoopMode.All,
    }
    if "play_state" in inspect.signature(rrb.TimePanel.__init__).parameters:
        options["play_state"] = rrb.components.PlayState.Paused
    return rrb.TimePanel(**options)


def ranges_of(traj: dict) -> dict:
    """The plots' y ranges for a run's trajectory (see :func:`value_range`)."""
    ranges = {}
    for a, axis in enumerate("xy"):
        keys = [k for k in ("com", "com_ref", "zmp", "zmp_ref") if k in traj and len(traj[k])]
        if keys:
            ranges[axis] = value_range(*(traj[k][:, a] for k in keys))
    if "zmp_margin" in traj:
        ranges["zmp_margin"] = value_range(traj["zmp_margin"])
    if "waist_yaw" in traj and len(traj["waist_yaw"]):
        ranges["waist_yaw"] = value_range(traj["waist_yaw"])
    return {k: v for k, v in ranges.items() if v is not None}


#: The path length [m] one default eye distance frames; longer walks move the eye back.
FRAMED_PATH_M = 1.0


def for_trajectory(traj: dict, solve_ms=None) -> rrb.Blueprint:
    """The layout for a run: the 3D views framing the walk of its base (or CoM), scaled plots.

    The eyes look at the middle of the path, from far enough to see all of it: the robot
    stays in view from the start to the end without following it.
    """
    key = "base_pos" if "base_pos" in traj else "com"
    path = traj[key][:, :2] if key in traj and len(traj[key]) else np.zeros((1, 2))
    lo, hi = path.min(axis=0), path.max(axis=0)
    middle = (lo + hi) / 2.0
    scale = max(1.0, float(np.hypot(*(hi - lo))) / FRAMED_PATH_M)
    return blueprint(
        (float(middle[0]), float(middle[1])), None, ranges_of(traj), solve_ms, scale=scale
    )
