"""The blueprint a recording opens on.

The 3D world beside the CoM/ZMP plots and the MPC solve times; the other series in tabs
below the plots.
"""

import rerun.blueprint as rrb

from sim.recording import paths as p


def blueprint() -> rrb.Blueprint:
    """The default layout of a run's recording."""
    world = rrb.Spatial3DView(origin=p.WORLD, name="world (z up, m)")
    plots = rrb.Vertical(
        rrb.TimeSeriesView(
            origin=p.PLOTS,
            contents=[f"+ /{p.COM_SERIES}/x/**", f"+ /{p.ZMP_SERIES}/x/**"],
            name="x: CoM and ZMP [m]",
        ),
        rrb.TimeSeriesView(
            origin=p.PLOTS,
            contents=[f"+ /{p.COM_SERIES}/y/**", f"+ /{p.ZMP_SERIES}/y/**"],
            name="y: CoM and ZMP [m]",
        ),
        rrb.TimeSeriesView(origin=p.SOLVE_MS, name="MPC solve [ms]"),
        rrb.Tabs(
            rrb.TimeSeriesView(origin=p.VELOCITY, name="velocity: command vs measured"),
            rrb.TimeSeriesView(
                origin=p.PLOTS,
                contents=[f"+ /{p.WAIST_YAW}", f"+ /{p.CONTACT}/**"],
                name="waist yaw, contacts",
            ),
            rrb.TimeSeriesView(
                origin=p.PLOTS,
                contents=["+ /plots/base/**", f"+ /{p.FORCES}/**"],
                name="base, forces",
            ),
            rrb.TimeSeriesView(
                origin=p.MPC,
                contents=[f"+ /{p.ITERATIONS}", f"+ /{p.QP_SIZE}", f"+ /{p.FEASIBLE}"],
                name="MPC iterations, QP size, feasible",
            ),
            rrb.TextLogView(origin=p.STATUS, name="MPC status"),
            rrb.TextDocumentView(contents=[f"+ /{p.RUN_INFO}", f"+ /{p.BASES}"], name="run"),
        ),
        row_shares=[2, 2, 1.5, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(world, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline=p.SIM_TIME),
        collapse_panels=True,
    )
