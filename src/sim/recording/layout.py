"""The blueprint a recording opens on, and the one of a live stream.

The 3D world following the robot above a top view of the ground (footholds, support
polygon, CoM projection and ZMP, no meshes in the way), and the plots: CoM/ZMP x and y,
the MPC solve times, the other series in tabs. It opens paused at the start of
``sim_time`` with the time panel collapsed; the per-solve entities are on that timeline
too (at t = k T).

The plots' y ranges come from the data (:func:`value_range`) with room for the legend
above the curves, so a legend does not cover them and one outlier (a 4 ms solve among
0.3 ms ones) does not flatten the rest: the solve-time plot is clipped at five times
the median solve and says so in its title.
"""

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.archetypes import TimePanelBlueprint

from sim.recording import follow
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


def world_view(start_xy: tuple[float, float] = (0.0, 0.0), follow_walk: bool = True):
    """The 3D world from :data:`EYE_OFFSET_M`, following the walk or looking at ``start_xy``.

    Following, the view renders in the frame that moves with the walk
    (:mod:`sim.recording.follow`), its eye fixed in that frame, so the robot stays in view
    from the start to the end; else the eye looks at ``start_xy`` [m] from the world.
    """
    controls = _orbit(_target(start_xy, LOOK_HEIGHT_M, follow_walk), EYE_OFFSET_M, (0.0, 0.0, 1.0))
    return rrb.Spatial3DView(
        origin=p.WORLD,
        name="world (z up, m)",
        eye_controls=controls,
        spatial_information=_frame(follow_walk),
    )


def _target(start_xy, height_m: float, follow_walk: bool) -> tuple[float, float, float]:
    """Where an eye looks: above the follow frame's origin, or above ``start_xy``."""
    x, y = (0.0, 0.0) if follow_walk else start_xy
    return (x, y, height_m)


def _frame(follow_walk: bool):
    """The spatial information that renders a view in the follow frame, or None."""
    return rrb.SpatialInformation(target_frame=follow.TARGET_FRAME) if follow_walk else None


def _orbit(target, offset_m, up):
    """An orbital eye looking at ``target`` from ``target + offset_m``."""
    eye = tuple(a + b for a, b in zip(target, offset_m, strict=True))
    return rrb.EyeControls3D(
        kind=rrb.components.Eye3DKind.Orbital, position=eye, look_target=target, eye_up=up
    )


def ground_view(start_xy: tuple[float, float] = (0.0, 0.0), follow_walk: bool = True):
    """The ground seen from above without the robot's meshes: feet, polygon, CoM, ZMP."""
    controls = _orbit(_target(start_xy, 0.0, follow_walk), TOP_EYE_OFFSET_M, (0.0, 1.0, 0.0))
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
        spatial_information=_frame(follow_walk),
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
    ranges: dict | None = None,
    solve_ms=None,
    follow_walk: bool = True,
    start_xy: tuple[float, float] = (0.0, 0.0),
) -> rrb.Blueprint:
    """The default layout of a run's recording.

    Args:
        ranges: plot name -> y range, from :func:`ranges_of`; missing ones autoscale.
        solve_ms: the solves' cycle times [ms], for the clipped solve-time plot.
        follow_walk: the 3D views follow the walk (the recording logs the follow frame);
            else they look at ``start_xy``.
        start_xy: where a view that does not follow looks, in the world [m].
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
        world_view(start_xy, follow_walk),
        ground_view(start_xy, follow_walk),
        row_shares=[3, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(world, plots, column_shares=[3, 2]),
        _time_panel(),
        collapse_panels=True,
    )


def live() -> rrb.Blueprint:
    """The layout of a live stream: the 3D views following the walk, CoM/ZMP, solve times."""
    plots = rrb.Vertical(
        _plot("x: CoM and ZMP [m]", f"{p.COM_SERIES}/x", f"{p.ZMP_SERIES}/x"),
        _plot("y: CoM and ZMP [m]", f"{p.COM_SERIES}/y", f"{p.ZMP_SERIES}/y"),
        _plot("MPC solve [ms] (live)", origin=p.SOLVE_MS),
    )
    world = rrb.Vertical(world_view(), ground_view(), row_shares=[3, 2])
    return rrb.Blueprint(
        rrb.Horizontal(world, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline=p.SIM_TIME, state=rrb.components.PanelState.Collapsed),
        collapse_panels=True,
    )


class _PausedTimePanel(rrb.TimePanel):
    """A time panel that also asks the viewer to start paused.

    rerun 0.46's SDK has no ``play_state`` argument, though its viewer reads the
    component; it is logged in the same chunk as the panel's own. With a loop mode set,
    a paused viewer puts the time cursor at the start of the data rather than its end.
    """

    def _log_to_stream(self, stream) -> None:
        panel = TimePanelBlueprint(
            state=self.state,
            timeline=self.timeline,
            playback_speed=self.playback_speed,
            fps=self.fps,
            loop_mode=self.loop_mode,
            time_selection=self.time_selection,
        )
        paused = rrb.components.PlayStateBatch(rrb.components.PlayState.Paused).described(
            rr.ComponentDescriptor(
                "TimePanelBlueprint:play_state",
                component_type="rerun.blueprint.components.PlayState",
            )
        )
        stream.log(self.blueprint_path(), panel, [paused])


def _time_panel() -> rrb.TimePanel:
    """The time panel on simulated time, collapsed, paused at the start, looping on play."""
    return _PausedTimePanel(
        timeline=p.SIM_TIME,
        state=rrb.components.PanelState.Collapsed,
        loop_mode=rrb.components.LoopMode.All,
    )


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


def for_trajectory(traj: dict, solve_ms=None) -> rrb.Blueprint:
    """The layout for a run: the 3D views following its walk, the plots scaled to its data.

    A trajectory without a base or CoM path (nothing to follow) gets eyes on the origin.
    """
    moving = any(key in traj and len(traj[key]) for key in ("base_pos", "com"))
    return blueprint(ranges_of(traj), solve_ms, follow_walk=moving)
