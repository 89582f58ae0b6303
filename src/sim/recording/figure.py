"""The README's picture: footholds, CoM and ZMP of a run, and Talos mid-stride.

``python -m sim figure [SCENARIO] [--out FILE.png] [--at SECONDS]`` runs the scenario on
the full model (pulse basis, the scenario's horizon) and draws one PNG of three panels:

1. the top view: the footholds (left blue, right red), the CoM measured and planned, and
   the ZMP measured from the sole F/T sensors;
2. x(t): the CoM and the ZMP, measured and planned;
3. Talos at one instant (by default 2.75 s, single support on the left foot): its visual
   meshes placed by the run's ``link_poses``, shaded by a fixed light (Lambert), over the
   footholds, with the CoM's ground projection and the ZMP at that instant.

Needs matplotlib (the ``plots`` extra); it is imported only when drawing.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from sim.errors import BadInput, exit_code
from sim.maths import rotation_matrix
from sim.planner.steps import LEFT, RIGHT
from sim.recording import geometry
from sim.recording.outputs import output_dir

#: The PNG written without ``--out``, under the working directory's ``recordings/``: the
#: scenario's name (``forward.png``, from the repository's root, is the README's picture).
DEFAULT_NAME = "{scenario}.png"
#: The instant the robot is drawn at by default: mid single support on the left foot [s].
DEFAULT_INSTANT_S = 2.75
#: Faces of the robot drawn at most (Talos shows about 78k of its 159k to a camera).
MAX_FACES = 100_000
#: Foothold colours by side (sim.planner.steps).
SIDE_COLOURS = {LEFT: "tab:blue", RIGHT: "tab:red"}

#: The robot panel's camera [deg] and light (towards the light, world frame).
ELEVATION_DEG, AZIMUTH_DEG = 12.0, -55.0
LIGHT = np.array([0.3, -0.6, 0.75]) / np.linalg.norm([0.3, -0.6, 0.75])
AMBIENT, DIFFUSE = 0.45, 0.65


def _pyplot():
    """matplotlib.pyplot on the Agg backend, or a clear error if matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:
        raise BadInput("drawing the figure needs matplotlib: pip install 'sim[plots]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def tick_at(trajectory: dict, instant_s: float) -> int:
    """Index of the logged tick nearest ``instant_s`` [s]."""
    t = trajectory["t"]
    if len(t) == 0 or not t[0] - 1e-3 <= instant_s <= t[-1] + 1e-3:
        span = f"{t[0]:g}-{t[-1]:g} s" if len(t) else "nothing logged"
        raise BadInput(f"the robot is drawn at {instant_s:g} s, outside the run ({span})")
    return int(np.argmin(np.abs(t - instant_s)))


def placed_meshes(meshes: dict, trajectory: dict, tick: int) -> dict[str, tuple]:
    """Each body's mesh in the world at ``tick``.

    Args:
        meshes: body name -> :class:`sim.world.meshes.BodyMesh` (body frame).
        trajectory: holds ``link_poses`` (n, L, 7: x y z qw qx qy qz) and ``link_names``.
        tick: the row of ``link_poses``.

    Returns:
        body name -> (vertices (V, 3) [m], normals (V, 3)), world frame.
    """
    names = [str(n) for n in trajectory["link_names"]]
    poses = trajectory["link_poses"][tick]
    placed = {}
    for name, mesh in meshes.items():
        pose = poses[names.index(name)]
        rotation = rotation_matrix(pose[3:])
        placed[name] = (mesh.vertices @ rotation.T + pose[:3], mesh.normals @ rotation.T)
    return placed


def shaded_faces(
    meshes: dict, placed: dict, towards_camera: np.ndarray, max_faces: int = MAX_FACES
) -> tuple[np.ndarray, np.ndarray]:
    """The robot's triangles facing the camera, shaded by :data:`LIGHT` (Lambert).

    Back faces are dropped; past ``max_faces`` the smallest faces go (they cover the
    fewest pixels). Each face's outward normal is its edge cross product, turned to agree
    with its vertices' normals.

    Returns:
        (F, 3, 3) triangle corners [m] and (F, 3) RGB in [0, 1].
    """
    corners, colours, normals = [], [], []
    for name, mesh in meshes.items():
        vertices, vertex_normals = placed[name]
        tri = vertices[mesh.triangles]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        outward = np.einsum("fj,fj->f", normal, vertex_normals[mesh.triangles].sum(axis=1))
        normal *= np.where(outward < 0.0, -1.0, 1.0)[:, None]
        corners.append(tri)
        normals.append(normal)
        colours.append(mesh.colors[mesh.triangles[:, 0]] / 255.0)
    corners, normals, colours = map(np.concatenate, (corners, normals, colours))
    area2 = np.linalg.norm(normals, axis=1)
    keep = np.flatnonzero(normals @ towards_camera > 0.0)
    if len(keep) > max_faces:
        keep = keep[np.argpartition(area2[keep], -max_faces)[-max_faces:]]
    unit = normals[keep] / np.maximum(area2[keep], 1e-18)[:, None]
    light = AMBIENT + DIFFUSE * np.clip(unit @ LIGHT, 0.0, None)
    return corners[keep], np.clip(colours[keep] * light[:, None], 0.0, 1.0)


def _foothold_outlines(trajectory: dict, scenario) -> list[tuple[np.ndarray, str]]:
    """(5, 2) closed outline and colour of every landed foothold."""
    polygon = scenario.config.polygon
    steps = trajectory["footsteps"]  # rows (t, x, y, yaw)
    half = (polygon.sole_length_m / 2, polygon.sole_width_m / 2)
    outlines = geometry.rectangles(steps[:, 1:3], steps[:, 3], half)[:, :, :2]
    sides = trajectory["footstep_side"]
    return [(o, SIDE_COLOURS[int(side)]) for o, side in zip(outlines, sides, strict=True)]


def draw_top_view(ax, result, tick: int | None = None) -> None:
    """Footholds, CoM measured and planned, measured ZMP, in the ground plane.

    A dot marks the CoM at ``tick``, the robot panel's instant, if given.
    """
    traj = result.trajectory
    for corners, colour in _foothold_outlines(traj, result.scenario):
        ax.plot(corners[:, 0], corners[:, 1], color=colour, lw=1.0)
    ax.plot(
        traj["zmp"][:, 0],
        traj["zmp"][:, 1],
        lw=0.6,
        color="tab:purple",
        alpha=0.6,
        label="ZMP measured (sole F/T)",
    )
    ax.plot(traj["com"][:, 0], traj["com"][:, 1], lw=1.6, color="k", label="CoM measured")
    ax.plot(
        traj["com_ref"][:, 0],
        traj["com_ref"][:, 1],
        "--",
        lw=1.0,
        color="tab:orange",
        label="CoM planned (MPC)",
    )
    if tick is not None:
        ax.plot(*traj["com"][tick, :2], "o", color="k", ms=5, mec="w", zorder=5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(
        f"Talos, {result.scenario.name}, in MuJoCo: top view (footholds: left blue, right red)",
        fontsize=9,
    )


def draw_x_of_t(ax, result, tick: int | None = None) -> None:
    """CoM and ZMP x against time, measured and planned; a line at ``tick`` if given."""
    traj = result.trajectory
    t = traj["t"]
    if tick is not None:
        ax.axvline(t[tick], color="0.6", lw=0.8, label="robot drawn")
    ax.plot(t, traj["com"][:, 0], lw=1.6, color="k", label="CoM x measured")
    ax.plot(t, traj["com_ref"][:, 0], "--", lw=1.2, color="tab:orange", label="CoM x planned")
    ax.plot(t, traj["zmp"][:, 0], lw=0.6, color="tab:purple", alpha=0.6, label="ZMP x measured")
    ax.plot(t, traj["zmp_ref"][:, 0], ":", lw=1.2, color="tab:green", label="ZMP x planned")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("x(t): CoM and ZMP along the walk, measured and planned", fontsize=9)


def draw_robot(ax, result, tick: int, max_faces: int = MAX_FACES) -> None:
    """Talos at ``tick`` on a 3D axis, over the footholds, with its CoM and ZMP."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    traj = result.trajectory
    elevation, azimuth = np.radians([ELEVATION_DEG, AZIMUTH_DEG])
    towards_camera = np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    placed = placed_meshes(result.link_meshes, traj, tick)
    corners, colours = shaded_faces(result.link_meshes, placed, towards_camera, max_faces)

    # the floor first, the robot over it: computed_zorder is off, the robot stands above
    ax.computed_zorder = False
    for outline, colour in _foothold_outlines(traj, result.scenario):
        ax.plot(outline[:, 0], outline[:, 1], 0.0, color=colour, lw=1.0)
    ax.plot(traj["com"][:, 0], traj["com"][:, 1], 0.0, color="k", lw=0.8, alpha=0.5)
    ax.add_collection3d(
        Poly3DCollection(corners, facecolors=colours, edgecolors=colours, linewidths=0.1)
    )
    # the CoM and the ZMP over the robot, as if it were transparent
    com, zmp = traj["com"][tick], traj["zmp"][tick]
    ax.plot([com[0]] * 2, [com[1]] * 2, [0.0, com[2]], "--", color="k", lw=0.8)
    ax.scatter(*com, marker="o", s=30, color="k", edgecolors="w", label="CoM measured")
    ax.scatter(*com[:2], 0.0, marker="x", s=40, color="k", label="CoM on the ground")
    ax.scatter(*zmp, 0.0, marker="o", s=18, color="tab:purple", label="ZMP measured")

    # equal scaling: the box's sides are in proportion to the ranges it shows
    points = corners.reshape(-1, 3)
    low = np.minimum(points.min(axis=0), [com[0], com[1], 0.0]) - [0.25, 0.05, 0.0]
    high = np.maximum(points.max(axis=0), [com[0], com[1], 0.0]) + [0.25, 0.05, 0.02]
    low[2] = 0.0
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_zlim(low[2], high[2])
    ax.set_box_aspect(high - low)
    ax.view_init(elev=ELEVATION_DEG, azim=AZIMUTH_DEG)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.set_zlabel("z [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper left")
    support = {(True, False): "left foot", (False, True): "right foot"}.get(
        tuple(bool(c) for c in traj["contact"][tick]), "both feet"
    )
    ax.set_title(f"t = {traj['t'][tick]:.2f} s, on the {support}", fontsize=9)


def draw_figure(result, path: str | Path, instant_s: float = DEFAULT_INSTANT_S) -> Path:
    """Draw the three panels of ``result`` (a full-model run) into the PNG ``path``."""
    if not result.link_meshes or "link_poses" not in result.trajectory:
        raise BadInput("the figure draws the robot: it needs a full-model run with link poses")
    plt = _pyplot()
    fig = plt.figure(figsize=(13.0, 6.4))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.45), hspace=0.35, wspace=0.08)
    tick = tick_at(result.trajectory, instant_s)
    draw_robot(fig.add_subplot(grid[:, 0], projection="3d"), result, tick)
    draw_top_view(fig.add_subplot(grid[0, 1]), result, tick)
    draw_x_of_t(fig.add_subplot(grid[1, 1]), result, tick)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def run(scenario_name: str):
    """Run ``scenario_name`` on the full model with the pulse basis; the RunResult."""
    from sim import scenario as scenarios
    from sim.planner.basis_choice import BasisChoice
    from sim.runs.full import simulate_full

    scenario = scenarios.load(scenario_name)
    basis = BasisChoice("pulse")
    return simulate_full(scenario, basis.build(scenario.config.horizon), basis.label)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 drawn, 1 the run failed, 2 bad input)."""
    parser = argparse.ArgumentParser(
        prog="python -m sim figure", description="Draw the README's picture of a run."
    )
    parser.add_argument("scenario", nargs="?", default="forward", help="name or .toml path")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="the PNG to write (default ./recordings/<scenario>.png)",
    )
    parser.add_argument(
        "--at", type=float, default=DEFAULT_INSTANT_S, help="when the robot is drawn [s]"
    )
    args = parser.parse_args(argv)

    def draw() -> int:
        _pyplot()  # fail before simulating
        start = time.perf_counter()
        result = run(args.scenario)
        if result.end != "completed":
            print(f"warning: the run ended: {result.end}", file=sys.stderr)
        name = DEFAULT_NAME.format(scenario=result.scenario.name)
        out = args.out if args.out is not None else output_dir() / name
        path = draw_figure(result, out, args.at)
        print(f"wrote {path} ({time.perf_counter() - start:.1f} s)")
        return 0

    return exit_code(draw)


if __name__ == "__main__":
    sys.exit(main())
