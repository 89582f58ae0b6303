"""The blueprint a recording opens on.

The 3D world, framed on where the robot starts, beside the CoM/ZMP plots and the
MPC solve times; the other series in tabs below the plots. It opens on ``sim_time``,
paused; the per-solve entities are on that timeline too (at t = k T).
"""

import inspect

import rerun.blueprint as rrb

from sim.recording import paths as p

#: The eye's offset from the point it looks at, and that point's height [m]:
#: ahead and to the right of a robot walking along +x, a little above it.
EYE_OFFSET_M = (1.6, -2.6, 0.7)
LOOK_HEIGHT_M = 0.8
#: Legends in the top left corner: the walks start standing still, so it is empty there.
LEGEND = rrb.PlotLegend(corner=rrb.components.Corner2D.LeftTop)


def _plot(name: str, *entities: str, origin: str = p.PLOTS) -> rrb.TimeSeriesView:
    """A time series view of ``entities`` (each with its children)."""
    contents = [f"+ /{e}/**" for e in entities] if entities else "$origin/**"
    return rrb.TimeSeriesView(origin=origin, contents=contents, name=name, plot_legend=LEGEND)


def world_view(start_xy: tuple[float, float] = (0.0, 0.0), track: str | None = None):
    """The 3D world, looking at ``start_xy`` [m] and following the entity ``track``, if given.

    The default layout follows nothing: in the 0.41 web viewer, ``tracking_entity`` puts
    the eye on the tracked entity (a close-up of the feet) instead of keeping its offset.
    """
    x, y = start_xy
    target = (x, y, LOOK_HEIGHT_M)
    eye = tuple(a + b for a, b in zip(target, EYE_OFFSET_M, strict=True))
    controls = rrb.EyeControls3D(
        kind=rrb.components.Eye3DKind.Orbital,
        position=eye,
        look_target=target,
        eye_up=(0.0, 0.0, 1.0),
        tracking_entity=track,
    )
    return rrb.Spatial3DView(origin=p.WORLD, name="world (z up, m)", eye_controls=controls)


def blueprint(
    start_xy: tuple[float, float] = (0.0, 0.0), track: str | None = None
) -> rrb.Blueprint:
    """The default layout of a run's recording.

    Args:
        start_xy: where the run starts, in the world [m]: the 3D view opens on it.
        track: an entity for the 3D view to follow (see :func:`world_view`).
    """
    velocity = f"{p.VELOCITY}/"
    plots = rrb.Vertical(
        _plot("x: CoM and ZMP [m]", f"{p.COM_SERIES}/x", f"{p.ZMP_SERIES}/x"),
        _plot("y: CoM and ZMP [m]", f"{p.COM_SERIES}/y", f"{p.ZMP_SERIES}/y"),
        _plot("MPC solve [ms]", origin=p.SOLVE_MS),
        rrb.Tabs(
            _plot("velocity [m/s]", velocity + "forward", velocity + "lateral"),
            _plot("yaw rate [rad/s]", velocity + "yaw_rate"),
            _plot("ZMP margin, DCM error [m]", p.ZMP_MARGIN, p.DCM_ERROR),
            _plot("waist yaw [rad]", p.WAIST_YAW),
            _plot("contacts", p.CONTACT),
            _plot("base height [m]", p.BASE_HEIGHT),
            _plot("base tilt [deg]", p.BASE_TILT),
            _plot("forces [N]", p.FORCES),
            _plot("MPC iterations, QP size, feasible", p.ITERATIONS, p.QP_SIZE, p.FEASIBLE),
            rrb.TextLogView(origin=p.STATUS, name="MPC status"),
            rrb.TextDocumentView(origin=p.RUN_INFO, name="run"),
            rrb.TextDocumentView(origin=p.BASES, name="bases"),
        ),
        row_shares=[2, 2, 1.5, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(world_view(start_xy, track), plots, column_shares=[3, 2]),
        _time_panel(),
        collapse_panels=True,
    )


def _time_panel() -> rrb.TimePanel:
    """The time panel on simulated time, paused at the start where rerun lets us say so."""
    options = {"timeline": p.SIM_TIME}
    # rerun 0.46 dropped TimePanel's play_state
    if "play_state" in inspect.signature(rrb.TimePanel.__init__).parameters:
        options["play_state"] = rrb.components.PlayState.Paused
    return rrb.TimePanel(**options)


def for_trajectory(traj: dict) -> rrb.Blueprint:
    """The layout for a run's trajectory: the 3D view on its base (or CoM) at the start."""
    key = "base_pos" if "base_pos" in traj else "com"
    start = traj[key][0, :2] if key in traj and len(traj[key]) else (0.0, 0.0)
    return blueprint((float(start[0]), float(start[1])))
