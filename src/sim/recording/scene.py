"""The 3D world of a run.

CoM and ZMP (measured and reference, each with a trail of its last TRAIL_S), the support
polygon, the landed footsteps, each MPC solve's planned footholds and CoM/ZMP, the floor,
and the robot (skeleton, base, soles, link frames and their visual meshes) when the run
has it. The moving drawings are logged at SCENE_PERIOD_S; the meshes once, static, under
the link entities whose transforms move them.

Every function logs whole columns with ``send_columns``: one call per entity, never one
per tick. Styles (colours, radii) are logged once, static.
"""

import numpy as np
import rerun as rr

from sim.recording import follow, geometry, skeleton
from sim.recording import paths as p
from sim.recording.series import (
    MEASURED_RGB,
    REFERENCE_RGB,
    ZMP_REF_RGB,
    ZMP_RGB,
    period_s,
    sim_times,
    solve_times,
)
from sim.runs.results import RunResult

#: Period of the moving 3D drawings (points, frames) [s]; the plots keep every tick.
#: 100 Hz is smooth in the viewer and writes a tenth of the 1 kHz rows.
SCENE_PERIOD_S = 0.01
NOT_PER_TICK = {"footsteps", "footstep_side", "link_names"}
SIDE_RGB = ((60, 110, 220), (220, 90, 60))  # left, right
POLYGON_RGB = (250, 200, 0)
PLAN_RGB = (170, 80, 220)
FLOOR_RGBA = (200, 200, 200, 255)
FLOOR_MARGIN_M = 0.5
SKELETON_RGB = ((60, 110, 220), (220, 90, 60), (90, 90, 90))  # left, right, centre
SKELETON_RADIUS_M = 0.02
LINK_AXIS_M = 0.03
BASE_AXIS_M = 0.2
#: Length of the CoM and ZMP trails [s], and the time between their points [s].
TRAIL_S = 1.0
TRAIL_STEP_S = 0.02


def log_scene(rec: rr.RecordingStream, result: RunResult) -> None:
    """Log the 3D world of ``result`` onto ``rec``."""
    traj = decimated(result.trajectory, SCENE_PERIOD_S)
    sim = sim_times(traj["t"])
    rec.log(p.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_floor(rec, traj)
    ground = geometry.GROUND_LIFT_M
    log_point_styles(rec)
    for key, point, trail, z in (
        ("com", p.COM, p.COM_TRAIL, None),
        ("com_ref", p.COM_REF, p.COM_REF_TRAIL, None),
        ("zmp", p.ZMP, p.ZMP_TRAIL, ground),
        ("zmp_ref", p.ZMP_REF, p.ZMP_REF_TRAIL, ground),
    ):
        if key in traj:
            xyz = _xyz(traj[key], z)
            send_points(rec, sim, point, xyz)
            rgb, radius = POINT_STYLES[point]
            rec.log(
                trail, rr.LineStrips3D.from_fields(colors=[rgb], radii=[radius / 4.0]), static=True
            )
            rec.send_columns(
                trail, indexes=[sim], columns=rr.LineStrips3D.columns(strips=trails(xyz))
            )
    if "com" in traj and traj["com"].shape[1] == 3:
        send_com_markers(rec, sim, traj["com"])
    _log_support_polygon(rec, result)
    _log_footsteps(rec, result)
    _log_plans(rec, result)
    _log_robot(rec, traj, sim)
    log_link_meshes(rec, traj, result.link_meshes)
    key = "base_pos" if "base_pos" in traj else "com"
    if key in traj and len(traj[key]):
        times = np.asarray(traj["t"], dtype=float)
        dt_s = float(np.median(np.diff(times))) if len(times) > 1 else SCENE_PERIOD_S
        follow.send(rec, sim, follow.centred_average(traj[key], dt_s))


def decimated(traj: dict, period_s: float) -> dict:
    """The per-tick arrays of ``traj`` every ``period_s`` (others unchanged)."""
    t = traj["t"]
    if len(t) < 2 or t[1] - t[0] >= period_s:
        return traj
    stride = max(1, int(round(period_s / (t[1] - t[0]))))
    n = len(t)
    per_tick = {k for k, v in traj.items() if getattr(v, "ndim", 0) and len(v) == n} - NOT_PER_TICK
    return {k: v[::stride] if k in per_tick else v for k, v in traj.items()}


def _xyz(values: np.ndarray, z: float | None) -> np.ndarray:
    if values.shape[1] == 3 and z is None:
        return values
    return np.column_stack([values[:, :2], np.full(len(values), 0.0 if z is None else z)])


#: Colour and radius [m] of the moving points: big enough to see beside the robot's meshes.
POINT_STYLES = {
    p.COM: (MEASURED_RGB, 0.03),
    p.COM_REF: (REFERENCE_RGB, 0.022),
    p.ZMP: (ZMP_RGB, 0.022),
    p.ZMP_REF: (ZMP_REF_RGB, 0.016),
    p.COM_GROUND: (MEASURED_RGB, 0.03),
}
SOLE_STYLES = {p.SOLES["left"]: (SIDE_RGB[0], 0.015), p.SOLES["right"]: (SIDE_RGB[1], 0.015)}
#: The CoM's vertical line, from its ground projection up to it [m].
COM_LINE_RADIUS_M = 0.006


def log_point_styles(rec, styles: dict = POINT_STYLES) -> None:
    """The static styles of the moving points and of the CoM's vertical line."""
    for entity, (rgb, radius) in styles.items():
        rec.log(entity, rr.Points3D.from_fields(colors=[rgb], radii=[radius]), static=True)
    rec.log(
        p.COM_LINE,
        rr.LineStrips3D.from_fields(colors=[MEASURED_RGB], radii=[COM_LINE_RADIUS_M]),
        static=True,
    )


def send_points(rec, sim, entity: str, xyz: np.ndarray) -> None:
    """One moving point per row of ``xyz``, at the times of ``sim``."""
    rec.send_columns(entity, indexes=[sim], columns=rr.Points3D.columns(positions=xyz[:, :3]))


def send_com_markers(rec, sim, com: np.ndarray) -> None:
    """Where the CoM can be seen: its ground projection and a vertical line up to it.

    The CoM itself is inside the pelvis, hidden by the meshes; the projection lies on the
    floor between the feet and the line shows its height.
    """
    ground = np.column_stack([com[:, :2], np.full(len(com), geometry.GROUND_LIFT_M)])
    send_points(rec, sim, p.COM_GROUND, ground)
    strips = np.stack([ground, com[:, :3]], axis=1)
    rec.send_columns(p.COM_LINE, indexes=[sim], columns=rr.LineStrips3D.columns(strips=strips))


def trails(xyz: np.ndarray, dt_s: float = SCENE_PERIOD_S) -> np.ndarray:
    """Per row, the last TRAIL_S of ``xyz`` every TRAIL_STEP_S, ending at the row.

    Args:
        xyz: (n, 3) positions every ``dt_s`` [m].
        dt_s: their period [s].

    Returns:
        (n, m, 3) strips; the first rows repeat the first point where there is no past.
    """
    stride = max(1, int(round(TRAIL_STEP_S / dt_s)))
    steps = int(round(TRAIL_S / dt_s)) // stride
    back = np.arange(-steps * stride, 1, stride)
    return xyz[np.clip(np.arange(len(xyz))[:, None] + back, 0, None)]


def _log_floor(rec, traj: dict) -> None:
    xy = [traj[key][:, :2] for key in ("com", "zmp", "base_pos") if key in traj]
    if "footsteps" in traj and len(traj["footsteps"]):
        xy.append(traj["footsteps"][:, 1:3])
    xy = np.vstack(xy) if xy else np.zeros((1, 2))
    lo, hi = xy.min(axis=0) - FLOOR_MARGIN_M, xy.max(axis=0) + FLOOR_MARGIN_M
    rec.log(
        p.FLOOR,
        rr.Boxes3D(
            centers=[[*(lo + hi) / 2.0, -0.005]],
            half_sizes=[[*(hi - lo) / 2.0, 0.005]],
            colors=[FLOOR_RGBA],
            fill_mode="solid",
        ),
        static=True,
    )


def _polygon(result: RunResult):
    config = getattr(result.scenario, "config", None)
    return None if config is None else config.polygon


def _footstep_sides(result: RunResult) -> np.ndarray | None:
    """Side (0 left, 1 right) of every landed footstep, from the trajectory or schedule."""
    traj = result.trajectory
    steps = traj.get("footsteps")
    if steps is None:
        return None
    if "footstep_side" in traj:
        return np.asarray(traj["footstep_side"])
    schedule = result.schedule
    if schedule is not None and len(schedule.sides) >= len(steps):
        return np.asarray(schedule.sides[: len(steps)])
    return None


def _contacts(result: RunResult) -> np.ndarray | None:
    traj = result.trajectory
    if "contact" in traj:
        return np.asarray(traj["contact"], dtype=bool)
    if result.schedule is not None:
        return np.array([result.schedule.in_contact(t) for t in traj["t"]], dtype=bool)
    return None


def _log_support_polygon(rec, result: RunResult) -> None:
    """The CoP region over the feet in contact, logged when it changes (sim_time)."""
    traj = result.trajectory
    polygon, sides, contact = _polygon(result), _footstep_sides(result), _contacts(result)
    if polygon is None or sides is None or contact is None:
        return
    steps, t = traj["footsteps"], traj["t"]
    feet = geometry.feet_over_time(t, steps, sides)
    on = contact & (feet >= 0)
    rows = geometry.change_points(np.column_stack([on, np.where(on, feet, -1)]))
    strips, lengths = [], []
    for row in rows:
        down = feet[row][on[row]]
        if down.size:
            strips.append(geometry.support_polygon(steps[down][:, 1:4], polygon.half_extents_m))
        lengths.append(int(down.size > 0))
    rec.log(
        p.SUPPORT_POLYGON,
        rr.LineStrips3D.from_fields(colors=[POLYGON_RGB], radii=[0.004]),
        static=True,
    )
    if strips:
        rec.send_columns(
            p.SUPPORT_POLYGON,
            indexes=[sim_times(t[rows])],
            columns=rr.LineStrips3D.columns(strips=strips).partition(lengths),
        )


def _sole_half_extents(result: RunResult) -> tuple[float, float]:
    polygon = _polygon(result)
    if polygon is None:
        return (0.104, 0.062)
    return (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0)


def _log_footsteps(rec, result: RunResult) -> None:
    """Landed footsteps as sole rectangles, all those landed so far (sim_time)."""
    traj = result.trajectory
    steps, sides = traj.get("footsteps"), _footstep_sides(result)
    if steps is None or len(steps) == 0:
        return
    order = np.argsort(steps[:, 0], kind="stable")
    steps = steps[order]
    colours = (
        None if sides is None else np.array(SIDE_RGB, dtype=np.uint8)[np.asarray(sides)[order]]
    )
    outlines = geometry.rectangles(steps[:, 1:3], steps[:, 3], _sole_half_extents(result))
    land_times, first = np.unique(steps[:, 0], return_index=True)
    landed_by = np.append(first[1:], len(steps))  # row j: steps[:landed_by[j]] are down
    take = np.concatenate([np.arange(n) for n in landed_by])
    columns = {"strips": outlines[take]}  # a (k, 5, 3) array converts in one go, a list per strip
    if colours is not None:
        columns["colors"] = colours[take]
    rec.log(p.FOOTSTEPS, rr.LineStrips3D.from_fields(radii=[0.003]), static=True)
    rec.send_columns(
        p.FOOTSTEPS,
        indexes=[sim_times(land_times)],
        columns=rr.LineStrips3D.columns(**columns).partition(landed_by),
    )


def _log_plans(rec, result: RunResult) -> None:
    """Per MPC solve (mpc_time, sim_time): footholds landing within the horizon, CoM, ZMP."""
    plans, schedule = result.plans, result.schedule
    if not plans:
        return
    mpc = solve_times(result)
    config = getattr(result.scenario, "config", None)
    height = config.com_height_m if config is not None else float(result.trajectory["com"][0, 2])
    com = np.stack([plan.com[:, 0, :] for plan in plans])  # (n_solves, N_p, 2)
    com = np.concatenate([com, np.full((*com.shape[:2], 1), height)], axis=2)
    zmp = np.stack([plan.zmp for plan in plans])
    zmp = np.concatenate([zmp, np.full((*zmp.shape[:2], 1), geometry.GROUND_LIFT_M)], axis=2)
    for entity, strips, rgb in ((p.PLAN_COM, com, REFERENCE_RGB), (p.PLAN_ZMP, zmp, ZMP_REF_RGB)):
        rec.log(entity, rr.LineStrips3D.from_fields(colors=[rgb], radii=[0.003]), static=True)
        rec.send_columns(entity, indexes=mpc, columns=rr.LineStrips3D.columns(strips=strips))
    if schedule is None:
        return
    period = period_s(result)
    horizon_s = period * plans[0].com.shape[0]
    land = schedule.land_times_s
    held, sides, lengths = [], [], []
    for plan in plans:
        t_k = plan.k * period
        ahead = np.flatnonzero((land > t_k + 1e-9) & (land <= t_k + horizon_s + 1e-9))
        # a schedule that grew during the run (recovery or online walks): what it planned
        ahead = ahead[ahead < len(plan.footholds)]
        held.append(plan.footholds[ahead])
        sides.append(schedule.sides[ahead])
        lengths.append(len(ahead))
    rec.log(p.PLAN_FOOTHOLDS, rr.LineStrips3D.from_fields(radii=[0.002]), static=True)
    held = np.concatenate(held)
    if len(held):
        outlines = geometry.rectangles(held[:, :2], held[:, 2], _sole_half_extents(result))
        colours = np.array(SIDE_RGB, dtype=np.uint8)[np.concatenate(sides)]
        columns = rr.LineStrips3D.columns(strips=outlines, colors=colours)
        rec.send_columns(p.PLAN_FOOTHOLDS, indexes=mpc, columns=columns.partition(lengths))


def _log_robot(rec, traj: dict, sim) -> None:
    """Skeleton, base frame, soles and links, for the arrays the trajectory has."""
    if "base_pos" in traj and "base_quat" in traj:
        rec.log(p.BASE, rr.TransformAxes3D(BASE_AXIS_M), static=True)
        rec.send_columns(
            p.BASE,
            indexes=[sim],
            columns=rr.Transform3D.columns(
                translation=traj["base_pos"], quaternion=geometry.xyzw(traj["base_quat"])
            ),
        )
    for side, entity in p.SOLES.items():
        key = f"{side}_sole"
        if key in traj and traj[key].ndim == 2 and traj[key].shape[1] >= 3:
            rgb, radius = SOLE_STYLES[entity]
            rec.log(entity, rr.Points3D.from_fields(colors=[rgb], radii=[radius]), static=True)
            send_points(rec, sim, entity, traj[key])
    _log_links(rec, traj, sim)
    _log_skeleton(rec, traj, sim)


def _log_skeleton(rec, traj: dict, sim) -> None:
    """The kinematic chains through the link origins (:mod:`sim.recording.skeleton`)."""
    poses, names = traj.get("link_poses"), traj.get("link_names")
    if poses is None or names is None or poses.ndim != 3 or len(names) != poses.shape[1]:
        return
    chains = skeleton.chains(names)
    if not chains:
        return
    index = skeleton.padded(chains)
    sides = [skeleton.side_of(chain, names) for chain in chains]
    colours = [SKELETON_RGB[2 if side is None else side] for side in sides]
    rec.log(
        p.SKELETON,
        rr.LineStrips3D.from_fields(colors=colours, radii=[SKELETON_RADIUS_M]),
        static=True,
    )
    strips = skeleton.strips(np.ascontiguousarray(poses[:, :, :3]), index)
    rec.send_columns(
        p.SKELETON,
        indexes=[sim],
        columns=rr.LineStrips3D.columns(strips=strips).partition([len(chains)] * len(poses)),
    )


def _log_links(rec, traj: dict, sim) -> None:
    """``link_poses`` (n, L, 7: x y z qw qx qy qz) or (n, L, 3), names in ``link_names``."""
    poses = traj.get("link_poses")
    if poses is None or poses.ndim != 3 or poses.shape[2] not in (3, 7):
        return
    names = traj.get("link_names")
    if names is None or len(names) != poses.shape[1]:
        names = [f"link_{i}" for i in range(poses.shape[1])]
    for i, name in enumerate(names):
        entity = link_entity(name)
        if poses.shape[2] == 7:
            rec.log(entity, rr.TransformAxes3D(LINK_AXIS_M), static=True)
            columns = rr.Transform3D.columns(
                translation=poses[:, i, :3], quaternion=geometry.xyzw(poses[:, i, 3:7])
            )
        else:
            columns = rr.Points3D.columns(positions=poses[:, i, :])
        rec.send_columns(entity, indexes=[sim], columns=columns)


def link_entity(name: str) -> str:
    """The entity of the link (MuJoCo body) ``name``."""
    return f"{p.LINKS}/{rr.escape_entity_path_part(str(name))}"


def log_link_meshes(rec, traj: dict, meshes: dict | None) -> None:
    """Each link's visual mesh, static, in its frame: the link's transforms move it.

    Only links with a logged pose (``link_poses`` of 7 columns) get their mesh.
    """
    poses, names = traj.get("link_poses"), traj.get("link_names")
    if not meshes or poses is None or names is None or poses.ndim != 3 or poses.shape[2] != 7:
        return
    for name in (str(n) for n in names):
        mesh = meshes.get(name)
        if mesh is None:
            continue
        rec.log(
            f"{link_entity(name)}/{p.LINK_MESH}",
            rr.Mesh3D(
                vertex_positions=mesh.vertices.astype(np.float32),
                triangle_indices=mesh.triangles,
                vertex_normals=mesh.normals,
                vertex_colors=mesh.colors,
            ),
            static=True,
        )
